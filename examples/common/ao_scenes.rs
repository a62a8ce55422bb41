//! Scenes for measuring AO accuracy: the statue, a box-and-stairs room, a dense
//! cluster of thin branches, smooth curved bodies resting on a floor, fractal rocks
//! (fine detail, 220k triangles) and a wide open field with small objects far away.
//! Plain white `StandardMaterial`: AO does not look at it.

use bevy::{camera::RenderTarget, prelude::*, render::view::Msaa};

use super::statue_scene::{KNOT_SEGMENTS, spawn_statue};

/// One test scene: what to spawn and where the camera looks from.
#[derive(Clone, Copy)]
pub struct AoScene {
    /// Short name, used in file names and tables.
    pub name: &'static str,
    /// Spawns the geometry (no camera).
    pub spawn: fn(&mut World),
    /// Camera position.
    pub eye: Vec3,
    /// Point the camera looks at.
    pub look_at: Vec3,
}

impl AoScene {
    /// The camera's transform.
    pub fn camera_transform(&self) -> Transform {
        Transform::from_translation(self.eye).looking_at(self.look_at, Vec3::Y)
    }

    /// Spawns the geometry and a camera rendering into `target` (no AO component yet);
    /// returns the camera.
    pub fn spawn_with_camera(&self, world: &mut World, target: Handle<Image>) -> Entity {
        (self.spawn)(world);
        world
            .spawn((
                Camera3d::default(),
                RenderTarget::Image(target.into()),
                self.camera_transform(),
                Msaa::Off,
            ))
            .id()
    }
}

/// Every scene, in the order the sweep runs them.
pub const SCENES: [AoScene; 6] = [
    AoScene {
        name: "statue",
        spawn: |world| spawn_statue(world, true, KNOT_SEGMENTS),
        eye: Vec3::new(5.5, 4.5, 7.5),
        look_at: Vec3::new(0.0, 1.6, 0.0),
    },
    AoScene {
        name: "room",
        spawn: spawn_room,
        eye: Vec3::new(3.2, 2.6, 3.6),
        look_at: Vec3::new(-0.6, 0.6, -0.8),
    },
    AoScene {
        name: "branches",
        spawn: spawn_branches,
        eye: Vec3::new(3.0, 2.2, 3.4),
        look_at: Vec3::new(0.0, 1.0, 0.0),
    },
    AoScene {
        name: "pebbles",
        spawn: spawn_pebbles,
        eye: Vec3::new(1.7, 1.5, 2.4),
        look_at: Vec3::new(0.15, 0.2, 0.0),
    },
    AoScene {
        name: "rocks",
        spawn: spawn_rocks,
        eye: Vec3::new(1.9, 1.6, 2.6),
        look_at: Vec3::new(0.0, 0.35, 0.0),
    },
    AoScene {
        name: "field",
        spawn: spawn_field,
        eye: Vec3::new(0.0, 1.7, 6.0),
        look_at: Vec3::new(0.0, 0.0, -30.0),
    },
];

/// Scenes made for one artifact each (issue 23), not in the sweep's six: `contact`
/// (a sphere and a capsule resting on a floor: the contact line), `slab` (a thin slab
/// standing in front of a wall: the seam beside a silhouette) and `box` (a box on a
/// floor seen at a low angle: the contact shadow's edge at half resolution).
pub const ARTIFACT_SCENES: [AoScene; 3] = [
    AoScene {
        name: "contact",
        spawn: spawn_contact,
        eye: Vec3::new(0.4, 1.1, 2.6),
        look_at: Vec3::new(0.4, 0.25, 0.0),
    },
    AoScene {
        name: "slab",
        spawn: spawn_slab,
        eye: Vec3::new(1.2, 1.0, 2.4),
        look_at: Vec3::new(0.0, 0.6, -0.4),
    },
    AoScene {
        name: "box",
        spawn: spawn_box,
        eye: Vec3::new(1.2, 0.5, 1.6),
        look_at: Vec3::new(0.0, 0.15, 0.0),
    },
];

/// The scene named `name`, of the sweep's six or the artifact scenes.
pub fn scene(name: &str) -> Option<AoScene> {
    SCENES
        .into_iter()
        .chain(ARTIFACT_SCENES)
        .find(|s| s.name == name)
}

fn white(world: &mut World) -> MeshMaterial3d<StandardMaterial> {
    MeshMaterial3d(
        world
            .resource_mut::<Assets<StandardMaterial>>()
            .add(StandardMaterial {
                base_color: Color::srgb(0.8, 0.8, 0.8),
                perceptual_roughness: 1.0,
                ..default()
            }),
    )
}

fn spawn_cuboid(
    world: &mut World,
    material: &MeshMaterial3d<StandardMaterial>,
    size: Vec3,
    at: Vec3,
) {
    let mesh = world
        .resource_mut::<Assets<Mesh>>()
        .add(Cuboid::from_size(size));
    world.spawn((
        Mesh3d(mesh),
        material.clone(),
        Transform::from_translation(at),
    ));
}

/// A square floor `side` wide and a sun (AO does not need the light; the scene is
/// also viewable); returns the white material.
fn spawn_floor_and_sun(world: &mut World, side: f32) -> MeshMaterial3d<StandardMaterial> {
    let material = white(world);
    spawn_cuboid(
        world,
        &material,
        Vec3::new(side, 0.1, side),
        Vec3::new(0.0, -0.05, 0.0),
    );
    world.spawn((
        DirectionalLight::default(),
        Transform::from_xyz(2.0, 5.0, 3.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    material
}

/// A corner of a room (floor and two walls) with a box against one wall and a
/// staircase in the corner: inner corners, step noses, a box-floor crease.
pub fn spawn_room(world: &mut World) {
    let material = spawn_floor_and_sun(world, 8.0);
    spawn_cuboid(
        world,
        &material,
        Vec3::new(0.1, 4.0, 8.0),
        Vec3::new(-2.05, 2.0, 0.0),
    );
    spawn_cuboid(
        world,
        &material,
        Vec3::new(8.0, 4.0, 0.1),
        Vec3::new(0.0, 2.0, -2.05),
    );
    spawn_cuboid(
        world,
        &material,
        Vec3::new(0.8, 0.8, 0.8),
        Vec3::new(0.6, 0.4, -1.6),
    );
    // Stairs against the left wall, stepping down into the room.
    for step in 0..6 {
        let height = 0.25 * (6 - step) as f32;
        spawn_cuboid(
            world,
            &material,
            Vec3::new(0.4, height, 1.2),
            Vec3::new(-1.8 + 0.4 * step as f32, height / 2.0, 0.6),
        );
    }
}

/// A dense tangle of thin branches over a floor, like the forest's: thin occluders a
/// screen-space method sees only from one side.
pub fn spawn_branches(world: &mut World) {
    let material = spawn_floor_and_sun(world, 8.0);
    let branch = world
        .resource_mut::<Assets<Mesh>>()
        .add(Cylinder::new(0.04, 1.6).mesh().resolution(10));
    // A deterministic spread of tilted branches (golden-angle spiral).
    for i in 0..90 {
        let t = i as f32 / 90.0;
        let angle = i as f32 * 2.399_963;
        let radius = 1.3 * t.sqrt();
        let position = Vec3::new(
            radius * angle.cos(),
            0.3 + 1.6 * ((i * 37 % 90) as f32 / 90.0),
            radius * angle.sin(),
        );
        let rotation = Quat::from_euler(
            EulerRot::YXZ,
            angle * 1.7,
            0.9 + 0.6 * (angle * 0.7).sin(),
            0.4 * (angle * 1.3).cos(),
        );
        world.spawn((
            Mesh3d(branch.clone()),
            material.clone(),
            Transform::from_translation(position).with_rotation(rotation),
        ));
    }
}

/// Smooth curved bodies resting on the floor: two spheres, a capsule lying on its side
/// and a flat torus. Where a curved body touches the floor the crease closes to zero
/// width, and the floor beyond the body's outline is open: a screen-space method that
/// counts what hides behind the body (in screen space) darkens too far, and one that
/// tolerates the steep depth change along the body's lower edge leaves it white.
pub fn spawn_pebbles(world: &mut World) {
    let material = spawn_floor_and_sun(world, 8.0);
    let mut meshes = world.resource_mut::<Assets<Mesh>>();
    let bodies = [
        (
            meshes.add(Sphere::new(0.6).mesh().ico(5).expect("ico(5) is valid")),
            Transform::from_xyz(-0.2, 0.6, -0.2),
        ),
        (
            meshes.add(Sphere::new(0.3).mesh().ico(4).expect("ico(4) is valid")),
            Transform::from_xyz(0.9, 0.3, 0.6),
        ),
        (
            meshes.add(
                Capsule3d::new(0.22, 0.9)
                    .mesh()
                    .rings(8)
                    .latitudes(32)
                    .longitudes(48),
            ),
            Transform::from_xyz(-0.6, 0.22, 1.1).with_rotation(
                Quat::from_rotation_y(0.4) * Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
            ),
        ),
        (
            meshes.add(
                Torus::new(0.2, 0.45)
                    .mesh()
                    .minor_resolution(24)
                    .major_resolution(64),
            ),
            Transform::from_xyz(1.3, 0.125, -0.9),
        ),
    ];
    for (mesh, transform) in bodies {
        world.spawn((Mesh3d(mesh), material.clone(), transform));
    }
}

/// A finely tessellated sphere and a capsule lying on its side, resting on the floor:
/// the crease closes to zero width along their contact, where the reference is darkest.
pub fn spawn_contact(world: &mut World) {
    let material = spawn_floor_and_sun(world, 8.0);
    let mut meshes = world.resource_mut::<Assets<Mesh>>();
    let sphere = meshes.add(Sphere::new(0.4).mesh().ico(6).expect("ico(6) is valid"));
    let capsule = meshes.add(
        Capsule3d::new(0.2, 0.8)
            .mesh()
            .rings(8)
            .latitudes(48)
            .longitudes(96),
    );
    world.spawn((
        Mesh3d(sphere),
        material.clone(),
        Transform::from_xyz(-0.15, 0.4, 0.0),
    ));
    world.spawn((
        Mesh3d(capsule),
        material,
        Transform::from_xyz(0.9, 0.2, 0.2).with_rotation(
            Quat::from_rotation_y(-0.5) * Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
        ),
    ));
}

/// A thin slab standing on the floor a little in front of a wall: the wall beside the
/// slab's silhouette is occluded by it, though the slab hides what lies between.
pub fn spawn_slab(world: &mut World) {
    let material = spawn_floor_and_sun(world, 8.0);
    spawn_cuboid(
        world,
        &material,
        Vec3::new(8.0, 3.0, 0.1),
        Vec3::new(0.0, 1.5, -0.85),
    );
    spawn_cuboid(
        world,
        &material,
        Vec3::new(0.8, 1.2, 0.04),
        Vec3::new(0.0, 0.6, -0.4),
    );
}

/// A box on the floor seen at a low angle: the floor's depth changes fast from one AO
/// texel to the next, and the contact shadow's edge runs across them diagonally.
pub fn spawn_box(world: &mut World) {
    let material = spawn_floor_and_sun(world, 8.0);
    let mesh = world
        .resource_mut::<Assets<Mesh>>()
        .add(Cuboid::from_size(Vec3::splat(0.6)));
    world.spawn((
        Mesh3d(mesh),
        material,
        Transform::from_xyz(0.0, 0.3, 0.0).with_rotation(Quat::from_rotation_y(0.5)),
    ));
}

/// Height of the rocks' fractal relief at unit direction `p`, in units of the rock's
/// radius: five octaves of sines along fixed directions, each half the last's amplitude
/// and twice its frequency (the finest has a wavelength of about a tenth of the radius).
fn rock_relief(p: Vec3) -> f32 {
    const DIRECTIONS: [Vec3; 3] = [
        Vec3::new(0.8, 0.36, 0.48),
        Vec3::new(-0.28, 0.96, 0.0),
        Vec3::new(0.36, -0.48, 0.8),
    ];
    let mut height = 0.0;
    let (mut amplitude, mut frequency) = (0.09, 4.0);
    for octave in 0..5 {
        for (i, direction) in DIRECTIONS.iter().enumerate() {
            let phase = 1.7 * (octave * 3 + i) as f32;
            height += amplitude / 3.0 * (frequency * p.dot(*direction) + phase).sin();
        }
        amplitude *= 0.5;
        frequency *= 2.0;
    }
    height
}

/// A rock: an icosphere of `subdivisions` displaced by [`rock_relief`], with smooth
/// normals recomputed from the displaced surface.
fn rock_mesh(subdivisions: u32) -> Mesh {
    let mut mesh = Sphere::new(1.0)
        .mesh()
        .ico(subdivisions)
        .expect("fewer than 80 subdivisions");
    if let Some(bevy::mesh::VertexAttributeValues::Float32x3(positions)) =
        mesh.attribute_mut(Mesh::ATTRIBUTE_POSITION)
    {
        for position in positions.iter_mut() {
            let p = Vec3::from(*position).normalize();
            *position = (p * (1.0 + rock_relief(p))).into();
        }
    }
    mesh.compute_smooth_normals();
    mesh
}

/// Three fractal rocks (74k triangles each, 220k in all) half sunk into the floor:
/// relief finer than the AO radius, so every pixel has occluders close by, and the
/// creases between rock and floor are ragged.
pub fn spawn_rocks(world: &mut World) {
    let material = spawn_floor_and_sun(world, 8.0);
    let rock = world.resource_mut::<Assets<Mesh>>().add(rock_mesh(60));
    let placements = [
        (
            Vec3::new(-0.2, 0.25, -0.3),
            Vec3::new(0.75, 0.55, 0.65),
            0.3,
        ),
        (Vec3::new(0.75, 0.12, 0.55), Vec3::new(0.35, 0.3, 0.4), 1.9),
        (Vec3::new(-0.75, 0.08, 0.7), Vec3::new(0.3, 0.2, 0.25), 4.1),
    ];
    for (at, scale, turn) in placements {
        world.spawn((
            Mesh3d(rock.clone()),
            material.clone(),
            Transform::from_translation(at)
                .with_scale(scale)
                .with_rotation(Quat::from_rotation_y(turn)),
        ));
    }
}

/// A wide open field seen from eye height: a 240 m floor, trees (trunk and crown) and
/// boulders scattered from 6 m to 100 m away. Far away an object covers a few pixels and
/// the AO radius less than one: the estimators' screen-space footprint collapses
/// there, and the open floor between the objects must stay white.
pub fn spawn_field(world: &mut World) {
    let material = spawn_floor_and_sun(world, 240.0);
    let mut meshes = world.resource_mut::<Assets<Mesh>>();
    let trunk = meshes.add(Cylinder::new(0.15, 3.0).mesh().resolution(12));
    let crown = meshes.add(Sphere::new(1.2).mesh().ico(3).expect("ico(3) is valid"));
    let boulder = meshes.add(Sphere::new(0.4).mesh().ico(2).expect("ico(2) is valid"));
    // A deterministic scatter (golden-angle spiral) in front of the camera, which
    // stands at z = 6 looking down -z.
    for i in 0..48 {
        let t = (i as f32 + 0.5) / 48.0;
        let distance = 6.0 + 94.0 * t * t;
        let angle = 0.5 * ((i as f32 * 2.399_963).sin());
        let at = Vec3::new(distance * angle.sin(), 0.0, 6.0 - distance * angle.cos());
        // Near the camera only boulders, so that trees do not fill the view.
        if i % 3 == 2 || distance < 16.0 {
            world.spawn((
                Mesh3d(boulder.clone()),
                material.clone(),
                Transform::from_translation(at + Vec3::Y * 0.25),
            ));
        } else {
            world.spawn((
                Mesh3d(trunk.clone()),
                material.clone(),
                Transform::from_translation(at + Vec3::Y * 1.5),
            ));
            world.spawn((
                Mesh3d(crown.clone()),
                material.clone(),
                Transform::from_translation(at + Vec3::Y * 3.6),
            ));
        }
    }
}
