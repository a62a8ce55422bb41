//! The statue scene shared by the `statue` and `compare` examples: stairs, a torus
//! knot, stacked spheres and a noise-displaced sphere on a floor, all generated.

use bevy::{
    asset::RenderAssetUsages,
    mesh::{Indices, PrimitiveTopology},
    prelude::*,
};
use bevy_npr_ssao::prelude::*;

/// The statue's colour (the floor's differs).
pub const STONE: Color = Color::srgb(0.85, 0.82, 0.75);

/// The statue's torus knot: rings of 24 sides (48 triangles a ring) along its length.
pub const KNOT_SEGMENTS: u32 = 256;

/// The statue on its floor, and the sun; cameras are up to the example. The knot has
/// `knot_segments` rings: [`KNOT_SEGMENTS`] for the statue, more for a heavier model
/// of the same shape.
pub fn spawn_statue(world: &mut World, standard_material: bool, knot_segments: u32) {
    let mut meshes = world.resource_mut::<Assets<Mesh>>();
    let floor = meshes.add(Plane3d::default().mesh().size(30.0, 30.0));
    let step = meshes.add(Cuboid::new(1.0, 1.0, 1.0));
    let knot = meshes.add(torus_knot(2, 3, 0.9, 0.28, knot_segments, 24));
    let sphere = meshes.add(Sphere::new(1.0).mesh().ico(4).unwrap());
    let bumpy = meshes.add(displaced_sphere(1.0, 5));
    let stone = Surface::new(world, STONE, standard_material);
    let ground = Surface::new(world, Color::srgb(0.55, 0.6, 0.5), standard_material);

    ground.spawn(world, floor, Transform::default());
    // A plinth of stairs: each step narrower and higher.
    for i in 0..5 {
        let width = 3.0 - 0.45 * i as f32;
        stone.spawn(
            world,
            step.clone(),
            Transform::from_xyz(0.0, 0.15 + 0.3 * i as f32, 0.0)
                .with_scale(Vec3::new(width, 0.3, width)),
        );
    }
    let top = 1.5;
    stone.spawn(
        world,
        knot,
        Transform::from_xyz(0.0, top + 1.3, 0.0).with_rotation(Quat::from_rotation_x(0.4)),
    );
    // Stacked spheres beside the plinth.
    let mut y = 0.0;
    for radius in [0.7, 0.5, 0.35, 0.25] {
        y += radius;
        stone.spawn(
            world,
            sphere.clone(),
            Transform::from_xyz(-2.6, y, 1.0).with_scale(Vec3::splat(radius)),
        );
        y += radius * 0.85;
    }
    stone.spawn(
        world,
        bumpy,
        Transform::from_xyz(2.4, 0.8, 1.2).with_scale(Vec3::splat(0.8)),
    );

    world.spawn((
        DirectionalLight {
            illuminance: 5_000.0,
            shadow_maps_enabled: true,
            ..default()
        },
        Transform::from_xyz(3.0, 8.0, 5.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
}

/// The statue's material: toon-shaded, or Bevy's standard PBR for comparison.
pub enum Surface {
    Toon(MeshMaterial3d<ToonMaterial>),
    Standard(MeshMaterial3d<StandardMaterial>),
}

impl Surface {
    fn new(world: &mut World, colour: Color, standard: bool) -> Self {
        let base = StandardMaterial {
            base_color: colour,
            perceptual_roughness: 0.9,
            ..default()
        };
        if standard {
            Surface::Standard(MeshMaterial3d(
                world.resource_mut::<Assets<StandardMaterial>>().add(base),
            ))
        } else {
            Surface::Toon(MeshMaterial3d(
                world
                    .resource_mut::<Assets<ToonMaterial>>()
                    .add(ToonMaterial {
                        base,
                        extension: ToonShading::default(),
                    }),
            ))
        }
    }

    fn spawn(&self, world: &mut World, mesh: Handle<Mesh>, transform: Transform) {
        let mut entity = world.spawn((Mesh3d(mesh), transform));
        match self {
            Surface::Toon(material) => entity.insert(material.clone()),
            Surface::Standard(material) => entity.insert(material.clone()),
        };
    }
}

/// A tube of radius `tube` around the (p, q) torus knot of size `scale`.
fn torus_knot(p: u32, q: u32, scale: f32, tube: f32, segments: u32, sides: u32) -> Mesh {
    let curve = |t: f32| {
        let r = 2.0 + (q as f32 * t).cos();
        Vec3::new(
            r * (p as f32 * t).cos(),
            -(q as f32 * t).sin(),
            r * (p as f32 * t).sin(),
        ) * scale
            * 0.5
    };
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    for i in 0..=segments {
        let t = i as f32 / segments as f32 * core::f32::consts::TAU;
        let center = curve(t);
        let tangent = (curve(t + 1e-3) - curve(t - 1e-3)).normalize();
        let side = tangent.cross(center.normalize()).normalize();
        let up = side.cross(tangent);
        for j in 0..=sides {
            let a = j as f32 / sides as f32 * core::f32::consts::TAU;
            let normal = side * a.cos() + up * a.sin();
            positions.push(center + normal * tube);
            normals.push(normal);
        }
    }
    let ring = sides + 1;
    let mut indices = Vec::new();
    for i in 0..segments {
        for j in 0..sides {
            let (a, b) = (i * ring + j, (i + 1) * ring + j);
            indices.extend([a, b, a + 1, a + 1, b, b + 1]);
        }
    }
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, positions)
    .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, normals)
    .with_inserted_indices(Indices::U32(indices))
}

/// An icosphere pushed in and out along its normals by a sum of sines: deep pits.
fn displaced_sphere(radius: f32, subdivisions: u32) -> Mesh {
    let mut mesh = Sphere::new(radius).mesh().ico(subdivisions).unwrap();
    if let Some(bevy::mesh::VertexAttributeValues::Float32x3(positions)) =
        mesh.attribute_mut(Mesh::ATTRIBUTE_POSITION)
    {
        for p in positions.iter_mut() {
            let v = Vec3::from(*p).normalize();
            let bump = (v.x * 9.0).sin() * (v.y * 7.0).cos() * (v.z * 8.0).sin();
            *p = (v * radius * (1.0 + 0.18 * bump)).into();
        }
    }
    mesh.compute_smooth_normals();
    mesh
}
