//! A game's own light on toon materials: Bevy's `AmbientLight` and an
//! `EnvironmentMapLight` in the shade (`ToonAmbient::Scene`), unlit materials as
//! StandardMaterial draws them, and toon bands under a deferred default renderer
//! (with and without screen-space reflections).

use bevy::{
    camera::Exposure,
    core_pipeline::prepass::{DeferredPrepass, DepthPrepass},
    pbr::{DefaultOpaqueRendererMethod, ScreenSpaceReflections},
    prelude::*,
};
use bevy_npr_ssao::{headless::Frame, prelude::*};

use crate::common::*;
use crate::toon::{SIZE, is_background, levels, test_camera, toon};

/// The base colour of the test sphere: grey, so that doubled light stays below 1.
const GREY: f32 = 0.5;

/// A grey toon sphere seen head on, lit from its left (-x) by a directional light, so
/// its right half is in the shade; `camera_extra` adds ambient light, an environment
/// map or a renderer.
fn shaded_sphere(shading: ToonShading, camera_extra: impl FnOnce(&mut EntityWorldMut)) -> Frame {
    let view = View::new(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO);
    render_scene(
        SIZE,
        view,
        true,
        move |world| {
            let sphere = world
                .resource_mut::<Assets<Mesh>>()
                .add(Sphere::new(1.2).mesh().ico(5).unwrap());
            let material = toon(world, Color::linear_rgb(GREY, GREY, GREY), shading);
            world.spawn((Mesh3d(sphere), material));
            world.spawn((
                DirectionalLight {
                    illuminance: 2_000.0,
                    ..default()
                },
                Transform::from_xyz(-1.0, 0.0, 0.0).looking_at(Vec3::ZERO, Vec3::Y),
            ));
        },
        move |camera| {
            test_camera(camera);
            camera_extra(camera);
        },
    )
}

/// Mean linear colour of the shade: a window on the sphere's right, where the surface
/// faces away from the light.
fn shade(frame: &Frame) -> Vec3 {
    let view = View::new(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO);
    let pixel = view.project(Vec3::new(0.75, 0.0, 0.9), frame.size);
    mean_rgb(frame, pixel, 3)
}

fn ambient(brightness: f32) -> AmbientLight {
    AmbientLight {
        color: Color::WHITE,
        brightness,
        ..default()
    }
}

fn scene_shading(ambient: ToonAmbient) -> ToonShading {
    ToonShading {
        ambient,
        ..default()
    }
}

/// The shade is the base colour times the camera's ambient light times its exposure
/// (what StandardMaterial's diffuse ambient is, for a rough surface): doubling the
/// brightness doubles it. With the default `Fixed` ambient it stays `shadow_color`.
#[test]
fn ambient_light_lights_the_shade_in_scene_mode_only() {
    const BRIGHTNESS: f32 = 300.0;
    let exposure = Exposure::default().exposure();
    for mode in [ToonAmbient::Scene, ToonAmbient::Fixed] {
        let [single, double] = [1.0, 2.0].map(|factor| {
            shade(&shaded_sphere(scene_shading(mode), |camera| {
                camera.insert(ambient(factor * BRIGHTNESS));
            }))
        });
        let ratio = double.x / single.x;
        println!("{mode:?}: shade {single} -> {double} ({ratio:.3}x)");
        match mode {
            ToonAmbient::Scene => {
                // The 8-bit sRGB read-back is within half a byte: about 1 % at 0.1.
                assert!((ratio - 2.0).abs() < 0.04, "doubled ambient: {ratio:.3}x");
                let expected = GREY * BRIGHTNESS * exposure;
                assert!(
                    (single.x - expected).abs() < 0.04 * expected,
                    "shade {} where base x brightness x exposure is {expected}",
                    single.x
                );
            }
            _ => {
                assert!(
                    (ratio - 1.0).abs() < 0.01,
                    "fixed ambient moved: {ratio:.3}x"
                );
                let expected = GREY * ToonShading::default().shadow_color.to_linear().red;
                assert!(
                    (single.x - expected).abs() < 0.04 * expected,
                    "shade {} where base x shadow_color is {expected}",
                    single.x
                );
            }
        }
    }
}

/// The app's `GlobalAmbientLight` lights the shade as the camera's own `AmbientLight`
/// does, where the camera has none: doubling it doubles the shade.
#[test]
fn global_ambient_light_lights_the_shade_too() {
    let [single, double] = [300.0, 600.0].map(|brightness| {
        shade(&shaded_sphere(
            scene_shading(ToonAmbient::Scene),
            move |camera| {
                camera.world_scope(|world| {
                    world.insert_resource(GlobalAmbientLight {
                        color: Color::WHITE,
                        brightness,
                        ..default()
                    });
                });
            },
        ))
    });
    let ratio = double.x / single.x;
    println!("global ambient: shade {single} -> {double} ({ratio:.3}x)");
    // As above: half a byte of sRGB read-back.
    assert!(
        (ratio - 2.0).abs() < 0.04,
        "doubled global ambient: {ratio:.3}x"
    );
}

/// A red environment map (and no ambient light) turns the shade red in `Scene` and
/// `SceneBanded` mode; `Fixed` keeps the grey-blue `shadow_color`.
#[test]
fn an_environment_maps_colour_reaches_the_shade() {
    for mode in [
        ToonAmbient::Scene,
        ToonAmbient::SceneBanded,
        ToonAmbient::Fixed,
    ] {
        let frame = shaded_sphere(scene_shading(mode), |camera| {
            let map = camera.world_scope(|world| {
                EnvironmentMapLight::solid_color(
                    &mut world.resource_mut::<Assets<Image>>(),
                    Color::linear_rgb(1.0, 0.1, 0.1),
                )
            });
            camera.insert((
                EnvironmentMapLight {
                    intensity: 300.0,
                    ..map
                },
                ambient(0.0),
            ));
        });
        frame
            .save_png(out_path(&format!("scene_light_environment_{mode:?}")))
            .unwrap();
        let colour = shade(&frame);
        println!("{mode:?}: shade {colour}");
        match mode {
            ToonAmbient::Fixed => assert!(colour.x < colour.z, "shadow_color is bluish"),
            _ => assert!(
                colour.x > 4.0 * colour.y && colour.x > 0.02,
                "the red environment lights the shade: {colour}"
            ),
        }
    }
}

/// An unlit toon material (a converted unlit StandardMaterial, say) draws its base
/// colour as StandardMaterial does: the two renders agree within a byte.
#[test]
fn unlit_toon_material_draws_its_base_colour() {
    let colour = Color::srgb(0.8, 0.3, 0.1);
    let standard = StandardMaterial {
        unlit: true,
        ..StandardMaterial::from_color(colour)
    };
    let [toon_frame, standard_frame] = [true, false].map(|as_toon| {
        let standard = standard.clone();
        render_scene(
            UVec2::new(64, 64),
            View::new(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO),
            true,
            move |world| {
                let cube = world
                    .resource_mut::<Assets<Mesh>>()
                    .add(Cuboid::from_length(1.2));
                world.spawn((
                    DirectionalLight::default(),
                    Transform::from_xyz(1.0, 2.0, 3.0).looking_at(Vec3::ZERO, Vec3::Y),
                ));
                let mut mesh = world.spawn((
                    Mesh3d(cube),
                    Transform::from_rotation(Quat::from_rotation_y(0.6)),
                ));
                if as_toon {
                    let material = mesh.world_scope(|world| {
                        world
                            .resource_mut::<Assets<ToonMaterial>>()
                            .add(ToonMaterial::from_standard(&standard, default()))
                    });
                    mesh.insert(MeshMaterial3d(material));
                } else {
                    let material = mesh.world_scope(|world| {
                        world
                            .resource_mut::<Assets<StandardMaterial>>()
                            .add(standard)
                    });
                    mesh.insert(MeshMaterial3d(material));
                }
            },
            test_camera,
        )
    });
    let difference = max_difference(&toon_frame, &standard_frame);
    let covered = toon_frame
        .rgba
        .chunks_exact(4)
        .filter(|p| !is_background(p))
        .count();
    println!("unlit toon vs standard: {difference}/255 over {covered} pixels");
    assert!(covered > 500, "the cube is drawn ({covered} pixels)");
    assert!(difference <= 1, "unlit toon differs by {difference}/255");
}

/// Under `DefaultOpaqueRendererMethod::deferred()` toon materials are drawn forward,
/// so the sphere keeps its three bands (Bevy's deferred lighting would shade it as
/// PBR: a smooth gradient), with and without screen-space reflections, with one
/// warning. A smooth metallic StandardMaterial floor stays deferred: SSR changes its
/// reflection.
#[test]
fn toon_keeps_its_bands_under_deferred_rendering() {
    let mut floors = Vec::new();
    for ssr in [false, true] {
        let view = View::new(Vec3::new(0.0, 0.3, 4.0), Vec3::ZERO);
        // SSR's noise changes every frame: a fixed number of frames, not a stable image.
        let frame = render_scene_after(
            SIZE,
            view,
            20,
            |world| {
                world.insert_resource(DefaultOpaqueRendererMethod::deferred());
                let sphere = world
                    .resource_mut::<Assets<Mesh>>()
                    .add(Sphere::new(1.0).mesh().ico(5).unwrap());
                // A StandardMaterial sphere that `ToonScene` converts: the copy is set
                // forward as a hand-made toon material is.
                let white = world
                    .resource_mut::<Assets<StandardMaterial>>()
                    .add(StandardMaterial::from_color(Color::WHITE));
                world.spawn((
                    Mesh3d(sphere),
                    MeshMaterial3d(white),
                    ToonScene::new(crate::toon::black_floor(3)),
                ));
                let floor = world
                    .resource_mut::<Assets<Mesh>>()
                    .add(Plane3d::default().mesh().size(6.0, 6.0));
                let mirror =
                    world
                        .resource_mut::<Assets<StandardMaterial>>()
                        .add(StandardMaterial {
                            base_color: Color::srgb(0.2, 0.2, 0.2),
                            metallic: 1.0,
                            // Inside SSR's default roughness range (0.12..0.55).
                            perceptual_roughness: 0.2,
                            ..default()
                        });
                world.spawn((
                    Mesh3d(floor),
                    MeshMaterial3d(mirror),
                    Transform::from_xyz(0.0, -1.0, 0.0),
                ));
                world.spawn((
                    DirectionalLight {
                        illuminance: 2_000.0,
                        ..default()
                    },
                    Transform::from_xyz(-1.0, 1.0, 1.0).looking_at(Vec3::ZERO, Vec3::Y),
                ));
            },
            move |camera| {
                test_camera(camera);
                camera.insert((
                    DepthPrepass,
                    DeferredPrepass,
                    Ssao::high(),
                    Outlines::default(),
                ));
                if ssr {
                    camera.insert(ScreenSpaceReflections::default());
                }
            },
        );
        frame
            .save_png(out_path(&format!("scene_light_deferred_ssr_{ssr}")))
            .unwrap();
        let warnings = take_warnings();
        let drawn_forward = warnings
            .iter()
            .filter(|w| w.contains("ToonMaterial is drawn forward"))
            .count();
        assert_eq!(drawn_forward, 1, "one warning: {warnings:#?}");
        // The sphere's pixels only (the floor shows beside and below it).
        let centre = view.project(Vec3::ZERO, SIZE).as_vec2();
        let top = view.project(Vec3::Y, SIZE).as_vec2();
        let radius = centre.distance(top) - 2.0;
        let mut sphere = frame.clone();
        for y in 0..SIZE.y {
            for x in 0..SIZE.x {
                if Vec2::new(x as f32, y as f32).distance(centre) > radius {
                    let i = 4 * (y * SIZE.x + x) as usize;
                    sphere.rgba[i..i + 4].copy_from_slice(&[255, 0, 255, 255]);
                }
            }
        }
        let found = levels(&sphere, 0..SIZE.x);
        println!("deferred, SSR {ssr}: levels {found:?}");
        assert_eq!(
            found.len(),
            3,
            "three bands under deferred (SSR {ssr}): {found:?}"
        );
        floors.push(frame);
    }
    // Where the sphere is reflected in the floor, SSR changed the picture.
    let view = View::new(Vec3::new(0.0, 0.3, 4.0), Vec3::ZERO);
    let reflection = view.project(Vec3::new(0.0, -1.0, 1.2), SIZE);
    let changed = max_difference_in(&floors[0], &floors[1], reflection.x - 8..reflection.x + 8);
    println!("SSR changed the floor by {changed}/255");
    assert!(
        changed > 8,
        "SSR still reflects in the deferred floor: {changed}/255"
    );
}
