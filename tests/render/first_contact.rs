//! First-contact mistakes: each gets one clear message that names us, and a frame
//! still renders wherever a sane default exists.

use bevy::{
    asset::RenderAssetUsages,
    camera::RenderTarget,
    pbr::ScreenSpaceAmbientOcclusion,
    prelude::*,
    render::render_resource::{TextureFormat, TextureUsages},
};
use bevy_npr_ssao::{headless::Frame, prelude::*};

use crate::common::*;

const SIZE: UVec2 = UVec2::new(96, 96);

fn corner_view() -> View {
    View::new(Vec3::new(2.2, 1.8, 2.2), Vec3::new(0.0, 0.3, 0.0))
}

/// The darkest AO value in the inner corner at the foot of the box's +x face.
fn corner_ao(frame: &Frame) -> f32 {
    let corner = corner_view().project(Vec3::new(0.53, 0.0, 0.0), SIZE);
    window(frame, corner, 1).into_iter().fold(1.0, f32::min)
}

fn count(warnings: &[String], needle: &str) -> usize {
    warnings.iter().filter(|w| w.contains(needle)).count()
}

#[test]
#[should_panic(expected = "add NprPlugin after DefaultPlugins")]
fn npr_plugin_before_default_plugins_says_which_order() {
    App::new()
        .add_plugins(NprPlugin)
        .add_plugins(DefaultPlugins);
}

/// Renders the box scene with `setup` applied to the app and `camera_extra` to the
/// camera; returns the frame and the warnings logged meanwhile.
fn render_with(
    setup: impl FnOnce(&mut App),
    camera_extra: impl FnOnce(&mut EntityWorldMut),
) -> (Frame, Vec<String>) {
    let _gpu = gpu_lock();
    let _ = take_warnings();
    let mut renderer = renderer(SIZE);
    setup(renderer.app_mut());
    let target = renderer.target();
    let world = renderer.app_mut().world_mut();
    spawn_box_on_plane(world, 1.0, true);
    let view = corner_view();
    let mut camera = world.spawn((
        Camera3d::default(),
        RenderTarget::Image(target.into()),
        view.transform(),
        view.projection(),
    ));
    camera_extra(&mut camera);
    let frame = renderer
        .render()
        .unwrap_or_else(|e| panic!("headless render failed: {e}"));
    (frame, take_warnings())
}

#[test]
fn npr_plugin_twice_warns_once_and_renders() {
    let (frame, warnings) = render_with(
        |app| {
            app.add_plugins(NprPlugin).add_plugins(NprPlugin);
        },
        |camera| {
            camera.insert((Ssao::high(), NprDebugView::BlurredAo));
        },
    );
    assert_eq!(
        count(&warnings, "NprPlugin was added twice"),
        1,
        "{warnings:#?}"
    );
    assert!(corner_ao(&frame) < 0.7, "AO still renders");
}

#[cfg(feature = "inspector")]
#[test]
fn inspector_without_npr_plugin_warns() {
    let _gpu = gpu_lock();
    let _ = take_warnings();
    let mut renderer = renderer(SIZE);
    renderer
        .app_mut()
        .add_plugins(bevy_npr_ssao::inspector::NprInspectorPlugin);
    // The panel's timings change every frame: settle, do not wait for a still image.
    renderer.settle().unwrap_or_else(|e| panic!("{e}"));
    let warnings = take_warnings();
    assert_eq!(
        count(&warnings, "NprInspectorPlugin without NprPlugin"),
        1,
        "{warnings:#?}"
    );
}

#[test]
fn bevy_ssao_beside_ours_is_removed_with_one_warning() {
    let (ours, _) = render_with(
        |app| {
            app.add_plugins(NprPlugin);
        },
        |camera| {
            camera.insert((Ssao::high(), NprDebugView::BlurredAo, Msaa::Off));
        },
    );
    let (both, warnings) = render_with(
        |app| {
            app.add_plugins(NprPlugin);
        },
        |camera| {
            camera.insert((
                Ssao::high(),
                ScreenSpaceAmbientOcclusion::default(),
                NprDebugView::BlurredAo,
                Msaa::Off,
            ));
        },
    );
    assert_eq!(
        count(
            &warnings,
            "has both Bevy's ScreenSpaceAmbientOcclusion and Ssao"
        ),
        1,
        "{warnings:#?}"
    );
    assert_eq!(both, ours, "ours alone is applied");
}

#[test]
fn an_inactive_camera_runs_nothing_and_says_nothing() {
    let (frame, warnings) = render_with(
        |app| {
            app.add_plugins(NprPlugin)
                .insert_resource(ClearColor(Color::srgb(1.0, 0.0, 1.0)));
        },
        |camera| {
            camera.insert((
                Camera {
                    is_active: false,
                    ..default()
                },
                Ssao::high(),
                Outlines::default(),
            ));
        },
    );
    assert!(warnings.is_empty(), "{warnings:#?}");
    // Nothing drew into the target: it keeps the image's initial contents.
    let first = frame.pixel(0, 0);
    assert!(
        frame.rgba.chunks_exact(4).all(|p| p == first),
        "an inactive camera drew something"
    );
}

#[test]
fn ssao_on_an_image_without_texture_binding_renders() {
    let _gpu = gpu_lock();
    let _ = take_warnings();
    let mut renderer = renderer(SIZE);
    renderer.app_mut().add_plugins(NprPlugin);
    // A render target a user might make: drawable and copyable, not sampleable.
    let mut image = Image::new_target_texture(SIZE.x, SIZE.y, TextureFormat::Rgba8UnormSrgb, None);
    image.texture_descriptor.usage = TextureUsages::RENDER_ATTACHMENT | TextureUsages::COPY_SRC;
    image.asset_usage = RenderAssetUsages::RENDER_WORLD;
    let target = renderer
        .app_mut()
        .world_mut()
        .resource_mut::<Assets<Image>>()
        .add(image);
    let world = renderer.app_mut().world_mut();
    spawn_box_on_plane(world, 1.0, true);
    let view = corner_view();
    world.spawn((
        Camera3d::default(),
        RenderTarget::Image(target.into()),
        view.transform(),
        view.projection(),
        Ssao::high(),
        Outlines::default(),
    ));
    // The harness captures its own target; this one is only rendered.
    renderer.settle().unwrap_or_else(|e| panic!("{e}"));
    for _ in 0..5 {
        renderer.update().unwrap_or_else(|e| panic!("{e}"));
    }
    let warnings = take_warnings();
    assert!(
        !warnings.iter().any(|w| w.contains("Validation Error")),
        "{warnings:#?}"
    );
}
