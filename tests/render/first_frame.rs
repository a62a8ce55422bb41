//! Right from the first frame: after a change that resizes the AO textures (Ssao
//! inserted, a camera spawned, the resolution switched, the target resized) or switches
//! the outline passes or how the AO meets toon bands, the very next frame equals the
//! settled one. Pipelines are compiled beforehand, so that what
//! is measured is the change itself, not shader compilation.

use bevy::{
    asset::RenderAssetUsages,
    camera::RenderTarget,
    prelude::*,
    render::render_resource::{TextureFormat, TextureUsages},
};
use bevy_npr_ssao::{
    headless::{Frame, HeadlessRenderer},
    prelude::*,
};

use crate::common::*;

const SIZE: UVec2 = UVec2::new(96, 80);

fn view() -> View {
    View::new(Vec3::new(2.2, 1.8, 2.2), Vec3::new(0.0, 0.3, 0.0))
}

fn assert_first_equals_settled(name: &str, first: &Frame, settled: &Frame) {
    let difference = max_difference(first, settled);
    println!("{name}: first frame differs from the settled one by {difference}/255");
    first
        .save_png(out_path(&format!("first_frame_{name}")))
        .unwrap();
    assert!(
        difference <= 1,
        "{name}: the first frame differs from the settled one by {difference}/255"
    );
}

/// A renderer with the plugin and the box scene; the camera is the caller's.
fn scene() -> HeadlessRenderer {
    let mut renderer = renderer(SIZE);
    renderer.app_mut().add_plugins(NprPlugin);
    spawn_box_on_plane(renderer.app_mut().world_mut(), 1.0, true);
    renderer
}

fn spawn_camera(renderer: &mut HeadlessRenderer, extra: impl Bundle) -> Entity {
    let target = renderer.target();
    renderer
        .app_mut()
        .world_mut()
        .spawn((
            Camera3d::default(),
            RenderTarget::Image(target.into()),
            view().transform(),
            view().projection(),
            extra,
        ))
        .id()
}

/// Inserts `bundle` on the camera `camera` (the change whose first frame is measured).
fn insert_on(renderer: &mut HeadlessRenderer, camera: Entity, bundle: impl Bundle) {
    renderer
        .app_mut()
        .world_mut()
        .entity_mut(camera)
        .insert(bundle);
}

fn settled(renderer: &mut HeadlessRenderer) -> Frame {
    renderer.render().unwrap_or_else(|e| panic!("{e}"))
}

fn first(renderer: &mut HeadlessRenderer) -> Frame {
    renderer.capture().unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn ssao_inserted_on_a_live_camera() {
    let _gpu = gpu_lock();
    let mut renderer = scene();
    let camera = spawn_camera(&mut renderer, (Ssao::high(), NprDebugView::RawAo));
    settled(&mut renderer);
    renderer
        .app_mut()
        .world_mut()
        .entity_mut(camera)
        .remove::<Ssao>();
    settled(&mut renderer);
    insert_on(&mut renderer, camera, Ssao::high());
    let first = first(&mut renderer);
    assert_first_equals_settled("inserted", &first, &settled(&mut renderer));
}

#[test]
fn camera_with_ssao_spawned_in_a_running_app() {
    let _gpu = gpu_lock();
    let mut renderer = scene();
    let warm = spawn_camera(&mut renderer, (Ssao::high(), NprDebugView::RawAo));
    settled(&mut renderer);
    renderer.app_mut().world_mut().despawn(warm);
    settled(&mut renderer);
    spawn_camera(&mut renderer, (Ssao::high(), NprDebugView::RawAo));
    let first = first(&mut renderer);
    assert_first_equals_settled("spawned", &first, &settled(&mut renderer));
}

#[test]
fn resolution_switched_both_ways() {
    let _gpu = gpu_lock();
    let mut renderer = scene();
    let half = Ssao::medium();
    let full = Ssao {
        resolution: AoResolution::Full,
        ..half
    };
    let camera = spawn_camera(&mut renderer, (half, NprDebugView::BlurredAo));
    settled(&mut renderer);
    for (name, ssao) in [("full", full), ("half", half), ("full_again", full)] {
        insert_on(&mut renderer, camera, ssao);
        let first = first(&mut renderer);
        assert_first_equals_settled(name, &first, &settled(&mut renderer));
    }
}

/// `Ssao::apply` switched between its modes and back: the camera sees only toon meshes,
/// so they apply its AO in every mode, and the use texel says the new mode in the frame
/// of the switch. (The material AO texture allocated and dropped, with every toon
/// material rebinding: `ao_apply::material_ao_reallocation_rebinds_toon_materials_without_asset_events`.)
#[test]
fn ao_apply_switched_both_ways() {
    let _gpu = gpu_lock();
    let mut renderer = toon_scene(SIZE);
    let multiply = Ssao::high();
    let ambient = Ssao {
        apply: AoApply::AmbientOnly,
        ..multiply
    };
    let bands = Ssao {
        apply: AoApply::BandShift,
        ..multiply
    };
    let camera = spawn_camera(&mut renderer, multiply);
    settled(&mut renderer);
    // Compile every mode's pipelines first.
    for ssao in [ambient, bands, multiply] {
        insert_on(&mut renderer, camera, ssao);
        settled(&mut renderer);
    }
    let mut frames = Vec::new();
    for (name, ssao) in [
        ("ambient_only", ambient),
        ("band_shift", bands),
        ("multiply", multiply),
        ("ambient_only_again", ambient),
    ] {
        insert_on(&mut renderer, camera, ssao);
        let first = first(&mut renderer);
        let settled = settled(&mut renderer);
        assert_first_equals_settled(name, &first, &settled);
        // And what it settles on is what an app started in that mode draws (a toon
        // material that kept its old bind group or pipeline would settle elsewhere).
        let mut fresh = toon_scene(SIZE);
        spawn_camera(&mut fresh, ssao);
        let fresh = self::settled(&mut fresh);
        let difference = max_difference(&settled, &fresh);
        assert!(
            difference <= 1,
            "{name}: the switched camera settles {difference}/255 away from a fresh one"
        );
        frames.push(settled);
    }
    // The modes differ (the test would not see a mode that did nothing).
    assert!(max_difference(&frames[0], &frames[2]) > 4);
    assert!(max_difference(&frames[1], &frames[2]) > 4);
}

/// A renderer with the plugin and a toon box on a toon floor under a shadow-casting
/// sun; the camera is the caller's.
fn toon_scene(size: UVec2) -> HeadlessRenderer {
    let mut renderer = renderer(size);
    renderer.app_mut().add_plugins(NprPlugin);
    let world = renderer.app_mut().world_mut();
    crate::toon::spawn_toon_box_on_floor(world, ToonShading::default());
    world.spawn((
        DirectionalLight {
            shadow_maps_enabled: true,
            ..default()
        },
        Transform::from_xyz(2.0, 2.0, -1.5).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    renderer
}

/// Bevy itself takes one frame to notice that an image target changed size (its camera
/// learns the new size from the asset event a frame later), with or without our
/// components: `target_resized_plain` measures that. What is ours to get right is to
/// add no frame of our own: from the frame Bevy draws at the new size, ours is right.
#[test]
fn target_resized() {
    resize_case(Resized::Ssao);
}

#[test]
fn target_resized_plain() {
    resize_case(Resized::Plain);
}

/// The material AO texture grows with the target (grows only: the smaller size reuses
/// it) and every toon material rebinds to the new one in the frame Bevy draws at the
/// new size.
#[test]
fn target_resized_with_toon_materials_applying_the_ao() {
    resize_case(Resized::ToonAmbientOnly);
}

#[derive(Clone, Copy, PartialEq)]
enum Resized {
    Plain,
    Ssao,
    ToonAmbientOnly,
}

fn resize_case(case: Resized) {
    let _gpu = gpu_lock();
    let mut renderer = if case == Resized::ToonAmbientOnly {
        toon_scene(SIZE)
    } else {
        scene()
    };
    let image = |size: UVec2| {
        let mut image =
            Image::new_target_texture(size.x, size.y, TextureFormat::Rgba8UnormSrgb, None);
        image.texture_descriptor.usage |= TextureUsages::COPY_SRC;
        image.asset_usage = RenderAssetUsages::RENDER_WORLD;
        image
    };
    let target = renderer.target();
    let camera = spawn_camera(&mut renderer, ());
    let mut entity = renderer.app_mut().world_mut().entity_mut(camera);
    match case {
        Resized::Plain => {}
        Resized::Ssao => {
            entity.insert((Ssao::high(), NprDebugView::BlurredAo));
        }
        Resized::ToonAmbientOnly => {
            entity.insert(Ssao {
                apply: AoApply::AmbientOnly,
                ..Ssao::high()
            });
        }
    }
    settled(&mut renderer);
    let tag = match case {
        Resized::Plain => "plain",
        Resized::Ssao => "ssao",
        Resized::ToonAmbientOnly => "toon_ambient_only",
    };
    for (name, size) in [("larger", SIZE + UVec2::new(32, 16)), ("smaller", SIZE)] {
        let _ = renderer
            .app_mut()
            .world_mut()
            .resource_mut::<Assets<Image>>()
            .insert(&target, image(size));
        let first = first(&mut renderer);
        let second = self::first(&mut renderer);
        let settled = settled(&mut renderer);
        assert_eq!(second.size, size, "{name}: the capture has the new size");
        println!(
            "{tag} {name}: first frame after the resize differs by {}/255 (Bevy's own lag), \
             the second by {}/255",
            max_difference(&first, &settled),
            max_difference(&second, &settled)
        );
        assert_first_equals_settled(&format!("{tag}_{name}"), &second, &settled);
        if case == Resized::ToonAmbientOnly {
            // What it settles on is what an app started at this size draws (toon
            // materials still bound to the old, smaller texture would not).
            let mut fresh = toon_scene(size);
            spawn_camera(
                &mut fresh,
                Ssao {
                    apply: AoApply::AmbientOnly,
                    ..Ssao::high()
                },
            );
            let difference = max_difference(&settled, &self::settled(&mut fresh));
            assert!(
                difference <= 1,
                "{name}: the resized camera settles {difference}/255 away from a fresh one"
            );
        }
    }
}

#[test]
fn outline_width_switched_between_line_passes() {
    // 2 px lines are drawn straight from the edge flags, 8 px ones through the row
    // distances (a pass and a texture of their own); both pipelines are compiled first.
    let _gpu = gpu_lock();
    let mut renderer = scene();
    let outlines = |width: f32| Outlines {
        silhouette: Some(SilhouetteStyle { width, ..default() }),
        ..default()
    };
    let camera = spawn_camera(&mut renderer, outlines(8.0));
    settled(&mut renderer);
    for (name, width) in [("lines_2", 2.0), ("lines_8", 8.0), ("lines_2_again", 2.0)] {
        insert_on(&mut renderer, camera, outlines(width));
        let first = first(&mut renderer);
        assert_first_equals_settled(name, &first, &settled(&mut renderer));
    }
}
