//! Received shadows with `ToonShadowFilter::Hard`: the toon material's own one-read
//! lookups (`src/toon/hard_shadows.wgsl`) against Bevy's, which the same material makes
//! with `ToonShadowFilter::Camera` on a camera whose filter is `Hardware2x2`.

use bevy::{
    camera::Hdr,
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

/// The kinds of light, each casting shadows in the scene.
#[derive(Clone, Copy, Debug)]
enum LightKind {
    Sun,
    Point,
    Spot,
}

/// A long two-band floor with pillars under a sun, a point light and a spot light,
/// every one casting shadows; returns the material every surface shares. The sun's
/// four cascades end 7, 9.5, 12.9 and 18 m from the camera and overlap by 40 %: a row
/// of pillars from 7 to 21 m away lays shadows across each overlap and past the last
/// cascade, where there is none.
fn spawn_scene(world: &mut World) -> Handle<ToonMaterial> {
    let material = toon(world, Color::WHITE, black_floor(2));
    let mut meshes = world.resource_mut::<Assets<Mesh>>();
    let floor = meshes.add(Plane3d::default().mesh().size(40.0, 40.0));
    let pillar = meshes.add(Cuboid::new(0.4, 2.0, 0.4));
    world.spawn((Mesh3d(floor), material.clone()));
    let row = (0..10).map(|i| (0.6, 1.5 - 1.5 * i as f32));
    for (x, z) in [(-3.0, -1.0), (3.0, -1.0)].into_iter().chain(row) {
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
            first_cascade_far_bound: 7.0,
            maximum_distance: 18.0,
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

/// How many pixels two float frames differ in (any channel, by any amount).
fn differing_pixels(a: &Frame, b: &Frame) -> usize {
    let (a, b) = (a.floats.as_ref().unwrap(), b.floats.as_ref().unwrap());
    a.iter().zip(b).filter(|(p, q)| p != q).count()
}

fn render(renderer: &mut HeadlessRenderer) -> Frame {
    renderer
        .render()
        .unwrap_or_else(|e| panic!("headless render failed: {e}"))
}

fn set_filter(
    renderer: &mut HeadlessRenderer,
    material: &Handle<ToonMaterial>,
    filter: ToonShadowFilter,
) {
    let world = renderer.app_mut().world_mut();
    let mut materials = world.resource_mut::<Assets<ToonMaterial>>();
    materials.get_mut(material).unwrap().extension.shadow_filter = filter;
}

fn set_camera_filter(renderer: &mut HeadlessRenderer, method: ShadowFilteringMethod) {
    let world = renderer.app_mut().world_mut();
    for mut filter in world.query::<&mut ShadowFilteringMethod>().iter_mut(world) {
        *filter = method;
    }
}

/// Every pixel of the hard lookups is Bevy's with its `Hardware2x2` filter, in floats
/// (an HDR camera on a float target): the sun's cascades, their blends and the floor
/// past the last one, the point light's cube map and the spot light's map. Each light's
/// shadow is in the frame (turning its shadow maps off changes pixels), and the two
/// frames come from different lookups: under a `Gaussian` camera the `Camera` material
/// changes and the `Hard` one does not.
#[test]
fn hard_shadows_are_bevys_hardware_filter() {
    let _gpu = gpu_lock();
    let mut renderer = renderer(SIZE).with_float_target();
    let mut material = None;
    spawn_view(
        &mut renderer,
        true,
        View::new(Vec3::new(0.0, 4.0, 8.0), Vec3::new(0.0, 0.0, -6.0)),
        |world| material = Some(spawn_scene(world)),
        |camera| {
            test_camera(camera);
            camera.insert((Hdr, ShadowFilteringMethod::Hardware2x2));
        },
    );
    let material = material.unwrap();
    let hard = render(&mut renderer);
    hard.save_png(out_path("shadows_hard")).unwrap();
    set_filter(&mut renderer, &material, ToonShadowFilter::Camera);
    let bevy = render(&mut renderer);
    bevy.save_png(out_path("shadows_bevy_hardware")).unwrap();
    let pixels = differing_pixels(&hard, &bevy);
    assert_eq!(
        pixels, 0,
        "hard lookups against Bevy's: {pixels} pixels differ"
    );

    // The witness: Bevy's lookups follow the camera's filter, the hard ones do not.
    set_camera_filter(&mut renderer, ShadowFilteringMethod::Gaussian);
    let gaussian = render(&mut renderer);
    let softened = differing_pixels(&hard, &gaussian);
    assert!(
        softened > 100,
        "a Gaussian camera changed {softened} pixels of Bevy's lookups"
    );
    set_filter(&mut renderer, &material, ToonShadowFilter::Hard);
    let pixels = differing_pixels(&hard, &render(&mut renderer));
    assert_eq!(
        pixels, 0,
        "hard lookups under a Gaussian camera: {pixels} pixels differ"
    );

    for light in [LightKind::Sun, LightKind::Point, LightKind::Spot] {
        set_shadows(&mut renderer, light, false);
        let unshadowed = render(&mut renderer);
        set_shadows(&mut renderer, light, true);
        let pixels = differing_pixels(&hard, &unshadowed);
        println!("{light:?}'s shadow covers {pixels} pixels");
        assert!(
            pixels > 150,
            "{light:?}'s shadow is not in the frame: {pixels} pixels change without it"
        );
    }
}

fn set_shadows(renderer: &mut HeadlessRenderer, light: LightKind, on: bool) {
    let world = renderer.app_mut().world_mut();
    match light {
        LightKind::Sun => world
            .query::<&mut DirectionalLight>()
            .iter_mut(world)
            .for_each(|mut l| l.shadow_maps_enabled = on),
        LightKind::Point => world
            .query::<&mut PointLight>()
            .iter_mut(world)
            .for_each(|mut l| l.shadow_maps_enabled = on),
        LightKind::Spot => world
            .query::<&mut SpotLight>()
            .iter_mut(world)
            .for_each(|mut l| l.shadow_maps_enabled = on),
    }
}
