//! Received shadows with `ToonShadowFilter::Hard`: the toon material's own one-read
//! lookups (`src/toon/hard_shadows.wgsl`) against Bevy's, which the same material makes
//! with `ToonShadowFilter::Camera` on a camera whose filter is `Hardware2x2`.

use bevy::{
    light::{CascadeShadowConfigBuilder, ShadowFilteringMethod},
    prelude::*,
};
use bevy_npr_ssao::{
    headless::{Frame, HeadlessRenderer},
    prelude::*,
};

use crate::common::*;
use crate::toon::{black_floor, test_camera, toon};

const SIZE: UVec2 = UVec2::new(192, 128);

/// Which light's shadow maps a frame leaves off.
#[derive(Clone, Copy, Debug)]
enum Unshadowed {
    Sun,
    Point,
    Spot,
}

/// A long two-band floor with pillars under a sun (four cascades that overlap by 40 %,
/// the nearest 3 m deep, so the camera sees three of their overlaps), a point light and
/// a spot light, every one casting shadows; returns the material every surface shares.
fn spawn_scene(world: &mut World) -> Handle<ToonMaterial> {
    let material = toon(world, Color::WHITE, black_floor(2));
    let mut meshes = world.resource_mut::<Assets<Mesh>>();
    let floor = meshes.add(Plane3d::default().mesh().size(40.0, 40.0));
    let pillar = meshes.add(Cuboid::new(0.5, 2.0, 0.5));
    world.spawn((Mesh3d(floor), material.clone()));
    let pillars = [
        (-3.0, -1.0),
        (3.0, -1.0),
        (0.0, 1.0),
        (0.0, -3.0),
        (0.5, -7.0),
        (-0.5, -12.0),
    ];
    for (x, z) in pillars {
        world.spawn((
            Mesh3d(pillar.clone()),
            material.clone(),
            Transform::from_xyz(x, 1.0, z),
        ));
    }
    world.spawn((
        DirectionalLight {
            illuminance: 1_000.0,
            shadow_maps_enabled: true,
            ..default()
        },
        CascadeShadowConfigBuilder {
            num_cascades: 4,
            minimum_distance: 0.1,
            first_cascade_far_bound: 3.0,
            maximum_distance: 30.0,
            overlap_proportion: 0.4,
        }
        .build(),
        Transform::from_xyz(3.0, 3.5, 0.5).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    world.spawn((
        PointLight {
            intensity: 60_000.0,
            range: 5.0,
            shadow_maps_enabled: true,
            ..default()
        },
        Transform::from_xyz(-3.6, 2.5, 0.2),
    ));
    world.spawn((
        SpotLight {
            intensity: 150_000.0,
            range: 8.0,
            outer_angle: 0.8,
            shadow_maps_enabled: true,
            ..default()
        },
        Transform::from_xyz(3.8, 4.0, 1.5).looking_at(Vec3::new(3.0, 0.0, -3.0), Vec3::Y),
    ));
    material.0
}

/// How many pixels two frames differ in, and by how much at most (any channel).
fn difference(a: &Frame, b: &Frame) -> (usize, u8) {
    let mut pixels = 0;
    let mut worst = 0;
    for (p, q) in a.rgba.chunks_exact(4).zip(b.rgba.chunks_exact(4)) {
        let most = p.iter().zip(q).map(|(x, y)| x.abs_diff(*y)).max().unwrap();
        pixels += usize::from(most > 0);
        worst = worst.max(most);
    }
    (pixels, worst)
}

/// Every pixel of the hard lookups is Bevy's with its `Hardware2x2` filter: the sun's
/// cascades and their blend, the point light's cube map and the spot light's map. And
/// each light's shadow is in the frame: turning its shadow maps off changes pixels.
#[test]
fn hard_shadows_are_bevys_hardware_filter() {
    let _gpu = gpu_lock();
    let mut renderer = renderer(SIZE);
    let mut material = None;
    spawn_view(
        &mut renderer,
        true,
        View::new(Vec3::new(0.0, 4.0, 8.0), Vec3::new(0.0, 0.0, -6.0)),
        |world| material = Some(spawn_scene(world)),
        |camera| {
            test_camera(camera);
            camera.insert(ShadowFilteringMethod::Hardware2x2);
        },
    );
    let material = material.unwrap();
    let render = |renderer: &mut HeadlessRenderer| {
        renderer
            .render()
            .unwrap_or_else(|e| panic!("headless render failed: {e}"))
    };
    let hard = render(&mut renderer);
    hard.save_png(out_path("shadows_hard")).unwrap();
    let world = renderer.app_mut().world_mut();
    let mut materials = world.resource_mut::<Assets<ToonMaterial>>();
    materials
        .get_mut(&material)
        .unwrap()
        .extension
        .shadow_filter = ToonShadowFilter::Camera;
    let bevy = render(&mut renderer);
    bevy.save_png(out_path("shadows_bevy_hardware")).unwrap();
    let (pixels, worst) = difference(&hard, &bevy);
    assert_eq!(
        pixels, 0,
        "hard lookups against Bevy's: {pixels} pixels differ, by up to {worst}"
    );

    let world = renderer.app_mut().world_mut();
    let mut materials = world.resource_mut::<Assets<ToonMaterial>>();
    materials
        .get_mut(&material)
        .unwrap()
        .extension
        .shadow_filter = ToonShadowFilter::Hard;
    for light in [Unshadowed::Sun, Unshadowed::Point, Unshadowed::Spot] {
        let world = renderer.app_mut().world_mut();
        set_shadows(world, light, false);
        let unshadowed = render(&mut renderer);
        let world = renderer.app_mut().world_mut();
        set_shadows(world, light, true);
        let (pixels, _) = difference(&hard, &unshadowed);
        println!("{light:?}'s shadow covers {pixels} pixels");
        assert!(
            pixels > 150,
            "{light:?}'s shadow is not in the frame: {pixels} pixels change without it"
        );
    }
}

fn set_shadows(world: &mut World, light: Unshadowed, on: bool) {
    match light {
        Unshadowed::Sun => {
            for mut sun in world.query::<&mut DirectionalLight>().iter_mut(world) {
                sun.shadow_maps_enabled = on;
            }
        }
        Unshadowed::Point => {
            for mut point in world.query::<&mut PointLight>().iter_mut(world) {
                point.shadow_maps_enabled = on;
            }
        }
        Unshadowed::Spot => {
            for mut spot in world.query::<&mut SpotLight>().iter_mut(world) {
                spot.shadow_maps_enabled = on;
            }
        }
    }
}
