//! The inspector panel builds and draws headless.

use bevy::{camera::RenderTarget, prelude::*};
use bevy_npr_ssao::{inspector::NprInspector, inspector::NprInspectorPlugin, prelude::*};

use crate::common::*;

#[test]
fn inspector_draws_its_panel_headless() {
    let _gpu = gpu_lock();
    let mut renderer = renderer(UVec2::new(320, 240));
    renderer
        .app_mut()
        .add_plugins((NprPlugin, NprInspectorPlugin));
    let target = renderer.target();
    let world = renderer.app_mut().world_mut();
    spawn_box_on_plane(world, 1.0, true);
    world.spawn((
        Camera3d::default(),
        RenderTarget::Image(target.into()),
        Transform::from_xyz(2.2, 1.8, 2.2).looking_at(Vec3::ZERO, Vec3::Y),
        Ssao::high(),
        Outlines::default(),
    ));
    world.spawn((DirectionalLight::default(), ToonLight::default()));
    let frame = renderer.render_after(10).unwrap_or_else(|e| panic!("{e}"));
    frame.save_png(out_path("inspector")).unwrap();
    let world = renderer.app_mut().world_mut();
    let contexts = world.query::<&bevy_egui::EguiContext>().iter(world).count();
    assert_eq!(contexts, 1, "an egui context is attached to the camera");
    let drawn = world.resource::<NprInspector>().frames_drawn;
    assert!(drawn >= 10, "the panel was drawn in {drawn} frames");
}
