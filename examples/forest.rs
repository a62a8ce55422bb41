//! The demo: a procedurally generated forest, toon-shaded, with SSAO, outlines and
//! shadows, and everything moving: trees sway in the wind, deer walk between them,
//! leaves fall, a ball rolls, and the sun crosses the sky.
//!
//! ```sh
//! cargo run --example forest                       # in a window
//! cargo run --example forest -- --screenshot forest.png --frames 60
//! cargo run --example forest -- --bench 30 --size 1024x1024
//! ```
//!
//! The camera accumulates its AO over frames ([`TemporalAo`]): `Ssao::high()`'s
//! horizon slices turn every frame and are averaged through the motion vectors, so
//! the walking deer and the orbiting camera leave no trail (`--no-temporal` to
//! compare).

#[path = "common/mod.rs"]
mod common;

use bevy::{light::CascadeShadowConfigBuilder, prelude::*};
use bevy_npr_ssao::prelude::*;
use clap::Parser;
use common::{CameraTarget, SceneClock, SceneOptions};

/// The demo: a procedural forest, toon-shaded, with SSAO, outlines and shadows.
#[derive(Parser, Debug)]
struct Args {
    #[command(flatten)]
    scene: SceneOptions,
    /// Turn SSAO, outlines and shadows off, to measure what they cost.
    #[arg(long)]
    effects_off: bool,
    /// No shadow maps (SSAO and outlines stay): to see what the shadows draw.
    #[arg(long)]
    no_shadows: bool,
    /// No SSAO or outlines (shadows stay): what the NPR stages add to a shadowed frame.
    #[arg(long, conflicts_with = "effects_off")]
    npr_off: bool,
    /// Keep the camera still while the scene animates.
    #[arg(long)]
    still_camera: bool,
    /// No temporal accumulation of the AO (each frame's AO alone instead of the last 8
    /// frames', turned and averaged).
    #[arg(long)]
    no_temporal: bool,
    /// Lines keep their width at any distance (no `WidthFalloff`).
    #[arg(long)]
    no_falloff: bool,
}

fn main() {
    let args = Args::parse();
    common::run(
        "forest",
        &args.scene,
        |world, target| build_forest(world, &args, target),
        (sway, walk, fall, roll, move_sun, orbit),
    );
}

/// Half the side of the forest floor, in metres.
const EXTENT: f32 = 40.0;

/// A small deterministic random generator: the forest is the same on every run.
struct Random(u64);

impl Random {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next()
    }
}

/// Height of the rolling ground.
fn ground_height(x: f32, z: f32) -> f32 {
    0.6 * (x * 0.13).sin() * (z * 0.11).cos() + 0.3 * (x * 0.31 + z * 0.17).sin()
}

#[derive(Component)]
struct Sway {
    phase: f32,
    base: Quat,
}

#[derive(Component)]
struct Walker {
    centre: Vec2,
    radius: f32,
    speed: f32,
    phase: f32,
}

#[derive(Component)]
struct Leaf {
    start: Vec3,
    speed: f32,
    phase: f32,
}

#[derive(Component)]
struct RollingBall;

#[derive(Component)]
struct Sun;

#[derive(Component)]
struct OrbitCamera;

struct Palette {
    bark: MeshMaterial3d<ToonMaterial>,
    pine: MeshMaterial3d<ToonMaterial>,
    leaves: [MeshMaterial3d<ToonMaterial>; 3],
    rock: MeshMaterial3d<ToonMaterial>,
    deer: MeshMaterial3d<ToonMaterial>,
}

fn toon(world: &mut World, colour: Color) -> MeshMaterial3d<ToonMaterial> {
    MeshMaterial3d(
        world
            .resource_mut::<Assets<ToonMaterial>>()
            .add(ToonMaterial {
                base: StandardMaterial {
                    base_color: colour,
                    perceptual_roughness: 1.0,
                    ..default()
                },
                extension: ToonShading {
                    bands: 3,
                    shadow_color: Color::srgb(0.16, 0.17, 0.26),
                    ..default()
                },
            }),
    )
}

fn build_forest(world: &mut World, args: &Args, target: CameraTarget) {
    let mut random = Random(7);
    let palette = Palette {
        bark: toon(world, Color::srgb(0.42, 0.29, 0.2)),
        pine: toon(world, Color::srgb(0.16, 0.42, 0.25)),
        leaves: [
            toon(world, Color::srgb(0.35, 0.6, 0.2)),
            toon(world, Color::srgb(0.55, 0.65, 0.18)),
            toon(world, Color::srgb(0.85, 0.55, 0.15)),
        ],
        rock: toon(world, Color::srgb(0.55, 0.55, 0.58)),
        deer: toon(world, Color::srgb(0.7, 0.45, 0.25)),
    };
    let ground_material = toon(world, Color::srgb(0.45, 0.62, 0.32));

    let mut meshes = world.resource_mut::<Assets<Mesh>>();
    let ground = meshes.add(ground_mesh(96));
    let trunk = meshes.add(Cylinder::new(1.0, 1.0).mesh().resolution(12));
    let cone = meshes.add(Cone::new(1.0, 1.0).mesh().resolution(20));
    let clump = meshes.add(Sphere::new(1.0).mesh().ico(3).unwrap());
    let rock = meshes.add(Sphere::new(1.0).mesh().ico(2).unwrap());
    let cube = meshes.add(Cuboid::from_length(1.0));
    let leaf = meshes.add(Rectangle::new(0.12, 0.08));
    let ball = meshes.add(Sphere::new(0.8).mesh().ico(3).unwrap());

    world.spawn((Mesh3d(ground), ground_material));

    // Trees on a jittered grid, leaving a clearing in the middle.
    let step = 3.4;
    let mut trees = 0;
    let mut z = -EXTENT + 2.0;
    while z < EXTENT - 2.0 {
        let mut x = -EXTENT + 2.0;
        while x < EXTENT - 2.0 {
            let (px, pz) = (x + random.range(-1.2, 1.2), z + random.range(-1.2, 1.2));
            if px.hypot(pz) > 7.0 && random.next() < 0.8 {
                let at = Vec3::new(px, ground_height(px, pz), pz);
                spawn_tree(world, &mut random, at, &palette, [&trunk, &cone, &clump]);
                trees += 1;
            }
            x += step;
        }
        z += step;
    }
    // Rocks.
    for _ in 0..160 {
        let (px, pz) = (random.range(-EXTENT, EXTENT), random.range(-EXTENT, EXTENT));
        let size = random.range(0.2, 0.9);
        world.spawn((
            Mesh3d(rock.clone()),
            palette.rock.clone(),
            Transform::from_xyz(px, ground_height(px, pz), pz)
                .with_scale(Vec3::new(size * 1.3, size * 0.7, size))
                .with_rotation(Quat::from_rotation_y(random.range(0.0, 6.0))),
        ));
    }
    // Deer walking in circles through the trees.
    for i in 0..10 {
        let centre = Vec2::new(random.range(-15.0, 15.0), random.range(-15.0, 15.0));
        let root = world
            .spawn((
                Transform::default(),
                Visibility::default(),
                Walker {
                    centre,
                    radius: random.range(4.0, 9.0),
                    speed: random.range(0.15, 0.3) * if i % 2 == 0 { 1.0 } else { -1.0 },
                    phase: random.range(0.0, 6.3),
                },
            ))
            .id();
        let parts = [
            (Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.5, 0.5, 1.3)),
            (Vec3::new(0.0, 1.55, 0.75), Vec3::new(0.3, 0.35, 0.45)),
            (Vec3::new(0.18, 0.45, 0.5), Vec3::new(0.12, 0.9, 0.12)),
            (Vec3::new(-0.18, 0.45, 0.5), Vec3::new(0.12, 0.9, 0.12)),
            (Vec3::new(0.18, 0.45, -0.5), Vec3::new(0.12, 0.9, 0.12)),
            (Vec3::new(-0.18, 0.45, -0.5), Vec3::new(0.12, 0.9, 0.12)),
        ];
        for (offset, scale) in parts {
            world.spawn((
                Mesh3d(cube.clone()),
                palette.deer.clone(),
                Transform::from_translation(offset).with_scale(scale),
                ChildOf(root),
            ));
        }
    }
    // Falling leaves over the clearing.
    for i in 0..240 {
        let start = Vec3::new(
            random.range(-9.0, 9.0),
            random.range(2.0, 9.0),
            random.range(-9.0, 9.0),
        );
        world.spawn((
            Mesh3d(leaf.clone()),
            palette.leaves[i % 3].clone(),
            Transform::from_translation(start),
            Leaf {
                start,
                speed: random.range(0.4, 0.9),
                phase: random.range(0.0, 6.3),
            },
        ));
    }
    world.spawn((
        Mesh3d(ball),
        palette.rock.clone(),
        Transform::from_xyz(0.0, 0.8, 0.0),
        RollingBall,
    ));

    world.spawn((
        DirectionalLight {
            illuminance: 6_000.0,
            shadow_maps_enabled: !args.effects_off && !args.no_shadows,
            ..default()
        },
        CascadeShadowConfigBuilder {
            maximum_distance: 70.0,
            first_cascade_far_bound: 12.0,
            ..default()
        }
        .build(),
        ToonLight::default(),
        Transform::default(),
        Sun,
    ));
    let mut camera = world.spawn((
        Camera3d::default(),
        Name::new("forest camera"),
        Camera {
            clear_color: ClearColorConfig::Custom(Color::srgb(0.62, 0.78, 0.92)),
            ..default()
        },
        Transform::from_xyz(24.0, 14.0, 24.0).looking_at(Vec3::new(0.0, 2.0, 0.0), Vec3::Y),
        target.bundle(),
    ));
    if !args.still_camera {
        camera.insert(OrbitCamera);
    }
    if !args.effects_off && !args.npr_off {
        camera.insert((
            Ssao {
                radius: 0.8,
                // Branches and leaves are thin: counted as solid they would shade the
                // ground under every tree as if under a roof.
                thickness: 0.5,
                ..Ssao::high()
            },
            Outlines {
                // The camera is 35 m from the middle: lines beyond 25 m thin out, so
                // the far trees are not drawn as clumps of lines.
                width_falloff: (!args.no_falloff).then_some(WidthFalloff {
                    full_width_distance: 25.0,
                    min_width: 0.75,
                }),
                ..default()
            },
        ));
        if !args.no_temporal {
            camera.insert(TemporalAo::default());
        }
    }
    let mut objects = 0;
    let mut triangles = 0;
    let mut drawn = world.query::<&Mesh3d>();
    let meshes = world.resource::<Assets<Mesh>>();
    for mesh in drawn.iter(world) {
        objects += 1;
        triangles += meshes
            .get(&mesh.0)
            .and_then(|m| m.indices())
            .map_or(0, |i| i.len() / 3);
    }
    println!("forest: {trees} trees, {objects} drawn objects, {triangles} triangles");
}

/// One tree of three kinds: pine (trunk and stacked cones), oak (trunk, branches and
/// leaf clumps) or birch (a slim trunk and two tall clumps). Its parts are children
/// of a root that sways.
fn spawn_tree(
    world: &mut World,
    random: &mut Random,
    at: Vec3,
    palette: &Palette,
    [trunk, cone, clump]: [&Handle<Mesh>; 3],
) {
    let scale = random.range(0.8, 1.4);
    let root = world
        .spawn((
            Transform::from_translation(at).with_scale(Vec3::splat(scale)),
            Visibility::default(),
            Sway {
                phase: random.range(0.0, 6.3),
                base: Quat::IDENTITY,
            },
        ))
        .id();
    let part = |world: &mut World,
                mesh: &Handle<Mesh>,
                material: &MeshMaterial3d<ToonMaterial>,
                transform: Transform| {
        world.spawn((
            Mesh3d(mesh.clone()),
            material.clone(),
            transform,
            ChildOf(root),
        ));
    };
    match (random.next() * 3.0) as u32 {
        0 => {
            part(
                world,
                trunk,
                &palette.bark,
                Transform::from_xyz(0.0, 1.0, 0.0).with_scale(Vec3::new(0.25, 2.0, 0.25)),
            );
            for (i, (y, r)) in [(2.0, 1.8), (3.2, 1.4), (4.3, 1.0)].into_iter().enumerate() {
                part(
                    world,
                    cone,
                    &palette.pine,
                    Transform::from_xyz(0.0, y, 0.0).with_scale(Vec3::new(
                        r,
                        1.9 - 0.2 * i as f32,
                        r,
                    )),
                );
            }
        }
        1 => {
            part(
                world,
                trunk,
                &palette.bark,
                Transform::from_xyz(0.0, 1.3, 0.0).with_scale(Vec3::new(0.35, 2.6, 0.35)),
            );
            for k in 0..3 {
                let angle = k as f32 * 2.1 + random.range(0.0, 0.5);
                let direction = Vec3::new(angle.cos(), 1.0, angle.sin()).normalize();
                part(
                    world,
                    trunk,
                    &palette.bark,
                    Transform::from_translation(Vec3::new(0.0, 2.3, 0.0) + direction * 0.8)
                        .with_rotation(Quat::from_rotation_arc(Vec3::Y, direction))
                        .with_scale(Vec3::new(0.12, 1.6, 0.12)),
                );
                part(
                    world,
                    clump,
                    &palette.leaves[k % 2],
                    Transform::from_translation(Vec3::new(0.0, 2.6, 0.0) + direction * 1.8)
                        .with_scale(Vec3::splat(random.range(0.9, 1.3))),
                );
            }
            part(
                world,
                clump,
                &palette.leaves[0],
                Transform::from_xyz(0.0, 3.8, 0.0).with_scale(Vec3::splat(1.5)),
            );
        }
        _ => {
            part(
                world,
                trunk,
                &palette.bark,
                Transform::from_xyz(0.0, 1.8, 0.0).with_scale(Vec3::new(0.16, 3.6, 0.16)),
            );
            part(
                world,
                clump,
                &palette.leaves[1],
                Transform::from_xyz(0.0, 3.4, 0.0).with_scale(Vec3::new(0.9, 1.6, 0.9)),
            );
            part(
                world,
                clump,
                &palette.leaves[2],
                Transform::from_xyz(0.2, 4.6, 0.1).with_scale(Vec3::new(0.7, 1.2, 0.7)),
            );
        }
    }
}

/// The ground: a grid of `cells` x `cells` quads following `ground_height`.
fn ground_mesh(cells: u32) -> Mesh {
    let mut mesh = Plane3d::default()
        .mesh()
        .size(2.0 * EXTENT, 2.0 * EXTENT)
        .subdivisions(cells)
        .build();
    if let Some(bevy::mesh::VertexAttributeValues::Float32x3(positions)) =
        mesh.attribute_mut(Mesh::ATTRIBUTE_POSITION)
    {
        for p in positions.iter_mut() {
            p[1] = ground_height(p[0], p[2]);
        }
    }
    mesh.compute_smooth_normals();
    mesh
}

fn sway(clock: Res<SceneClock>, mut trees: Query<(&mut Transform, &Sway)>) {
    let t = clock.seconds;
    for (mut transform, sway) in &mut trees {
        let gust = 0.04 * (t * 1.3 + sway.phase).sin() + 0.015 * (t * 3.1 + 2.0 * sway.phase).sin();
        transform.rotation =
            sway.base * Quat::from_rotation_z(gust) * Quat::from_rotation_x(0.5 * gust);
    }
}

fn walk(clock: Res<SceneClock>, mut walkers: Query<(&mut Transform, &Walker)>) {
    for (mut transform, walker) in &mut walkers {
        let angle = walker.phase + clock.seconds * walker.speed;
        let at = walker.centre + walker.radius * Vec2::new(angle.cos(), angle.sin());
        let heading = Vec2::new(-angle.sin(), angle.cos()) * walker.speed.signum();
        transform.translation = Vec3::new(at.x, ground_height(at.x, at.y), at.y);
        transform.rotation = Quat::from_rotation_y(heading.x.atan2(heading.y));
    }
}

fn fall(clock: Res<SceneClock>, mut leaves: Query<(&mut Transform, &Leaf)>) {
    for (mut transform, leaf) in &mut leaves {
        let fallen = (clock.seconds * leaf.speed + leaf.phase) % leaf.start.y.max(0.1);
        let drift = 0.6 * (clock.seconds * 1.7 + leaf.phase).sin();
        transform.translation = leaf.start + Vec3::new(drift, -fallen, 0.3 * drift);
        transform.rotation = Quat::from_euler(
            EulerRot::XYZ,
            clock.seconds * 2.0 + leaf.phase,
            leaf.phase,
            0.7 * drift,
        );
    }
}

fn roll(clock: Res<SceneClock>, mut balls: Query<&mut Transform, With<RollingBall>>) {
    for mut transform in &mut balls {
        let x = 5.0 * (clock.seconds * 0.25).sin();
        transform.translation = Vec3::new(x, 0.8 + ground_height(x, 0.0), 0.0);
        // Rolling without slipping: angle = distance / radius.
        transform.rotation = Quat::from_rotation_z(-x / 0.8);
    }
}

fn move_sun(clock: Res<SceneClock>, mut sun: Query<&mut Transform, With<Sun>>) {
    for mut transform in &mut sun {
        // A slow day: the sun swings from morning to evening and back.
        let day = 0.8 * (clock.seconds * 0.05).sin();
        let towards = Vec3::new(day.sin(), 0.75 + 0.2 * day.cos(), 0.5).normalize();
        *transform = Transform::from_translation(towards).looking_at(Vec3::ZERO, Vec3::Y);
    }
}

fn orbit(clock: Res<SceneClock>, mut cameras: Query<&mut Transform, With<OrbitCamera>>) {
    for mut transform in &mut cameras {
        let angle = 0.8 + clock.seconds * 0.03;
        let eye = Vec3::new(21.0 * angle.cos(), 19.0, 21.0 * angle.sin());
        *transform = Transform::from_translation(eye).looking_at(Vec3::new(0.0, 0.0, 0.0), Vec3::Y);
    }
}
