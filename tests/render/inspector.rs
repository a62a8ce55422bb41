//! The inspector panel builds and draws headless.

use bevy::{camera::RenderTarget, prelude::*};
use bevy_npr_ssao::{inspector::NprInspectorPlugin, prelude::*};

use crate::common::*;

/// The scene through a camera with `Ssao` and `Outlines`, with or without the panel.
fn render(inspector: bool) -> bevy_npr_ssao::headless::Frame {
    let _gpu = gpu_lock();
    let mut renderer = renderer(UVec2::new(480, 240));
    renderer.app_mut().add_plugins(NprPlugin);
    if inspector {
        renderer.app_mut().add_plugins(NprInspectorPlugin);
    }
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
    if inspector {
        let world = renderer.app_mut().world_mut();
        let contexts = world.query::<&bevy_egui::EguiContext>().iter(world).count();
        assert_eq!(contexts, 1, "an egui context is attached to the camera");
    }
    frame
}

/// The panel is drawn over the scene: where it stands (the top left, egui's dark
/// window) most pixels are dark and differ from the scene without it; outside it the
/// scene is unchanged.
#[test]
fn inspector_draws_its_panel_headless() {
    let with = render(true);
    with.save_png(out_path("inspector")).unwrap();
    let without = render(false);
    let luminance = |p: [u8; 4]| (p[0] as u32 + p[1] as u32 + p[2] as u32) / 3;
    let (mut dark, mut changed, mut total) = (0, 0, 0);
    // The panel's corner: 200 x 120 pixels from the top left.
    for y in 20..120 {
        for x in 10..200 {
            total += 1;
            dark += (luminance(with.pixel(x, y)) < 60) as u32;
            changed += (with.pixel(x, y) != without.pixel(x, y)) as u32;
        }
    }
    println!("panel corner: {dark} of {total} pixels dark, {changed} changed");
    // egui's dark theme fills the window with near-black; its text and widgets are
    // the rest (measured: most of the corner).
    assert!(
        dark * 2 > total,
        "the panel's background: {dark} of {total} dark"
    );
    assert!(
        changed * 10 > total * 9,
        "the panel covers its corner: {changed} of {total}"
    );
    // The panel is about 310 px wide.
    let far_corner = max_difference_in(&with, &without, 400..480);
    assert!(
        far_corner <= 1,
        "the scene beside the panel changed by {far_corner}/255"
    );
}
