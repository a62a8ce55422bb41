//! Cameras without `Ssao` render exactly as plain Bevy.

use bevy::{
    camera::{RenderTarget, Viewport},
    prelude::*,
};
use bevy_npr_ssao::prelude::*;

use crate::common::*;

const SIZE: UVec2 = UVec2::new(192, 144);

fn view() -> View {
    View::new(Vec3::new(2.2, 1.8, 2.2), Vec3::new(0.0, 0.3, 0.0))
}

fn max_channel_difference(a: &[u8], b: &[u8]) -> u8 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| x.abs_diff(*y))
        .max()
        .unwrap_or(0)
}

#[test]
fn camera_without_ssao_matches_plain_bevy() {
    let scene = |world: &mut World| spawn_box_on_plane(world, 1.0, true);
    let plain = render_scene(SIZE, view(), false, scene, |_| {});
    let with_plugin = render_scene(SIZE, view(), true, scene, |_| {});
    plain.save_png(out_path("plain_bevy")).unwrap();
    let (mean, variance) = mean_variance(&plain.values());
    assert!(variance > 1e-3 && mean > 0.05, "plain render is not blank");
    let difference = max_channel_difference(&plain.rgba, &with_plugin.rgba);
    assert!(difference <= 1, "max channel difference {difference}");
}

#[test]
fn ssao_multiplies_the_lit_colour() {
    let scene = |world: &mut World| spawn_box_on_plane(world, 1.0, true);
    let msaa_off = |c: &mut EntityWorldMut| {
        c.insert(bevy::render::view::Msaa::Off);
    };
    let plain = render_scene(SIZE, view(), true, scene, msaa_off);
    // Without MSAA, so that every pixel shows one surface and its AO.
    let lit = render_scene(SIZE, view(), true, scene, |c| {
        c.insert((Ssao::high(), bevy::render::view::Msaa::Off));
    });
    let ao = render_scene(SIZE, view(), true, scene, |c| {
        c.insert((
            Ssao::high(),
            NprDebugView::BlurredAo,
            bevy::render::view::Msaa::Off,
        ));
    });
    lit.save_png(out_path("lit_with_ssao")).unwrap();
    // Every pixel: colour with AO = colour without AO * AO, in linear light, up to the
    // 8-bit quantisation of the three images.
    let mut darkened = 0;
    for y in 0..SIZE.y {
        for x in 0..SIZE.x {
            let a = ao.value(x, y);
            for c in 0..3 {
                let expected = srgb_to_linear(plain.pixel(x, y)[c]) * a;
                let got = srgb_to_linear(lit.pixel(x, y)[c]);
                assert!(
                    (got - expected).abs() <= 0.012 + 0.02 * expected,
                    "({x}, {y}) channel {c}: {got} vs {expected} (ao {a})"
                );
            }
            darkened += (a < 0.7) as u32;
        }
    }
    assert!(
        darkened > 20,
        "the crease is darkened ({darkened} pixels below 0.7)"
    );
}

/// Two cameras side by side on one target: only the one with `Ssao` (the right one,
/// so its viewport does not start at the origin) is darkened.
fn split_screen(right_ssao: bool) -> bevy_npr_ssao::headless::Frame {
    let _gpu = gpu_lock();
    let size = UVec2::new(2 * SIZE.x, SIZE.y);
    let mut renderer = renderer(size);
    renderer.app_mut().add_plugins(NprPlugin);
    let target = renderer.target();
    let world = renderer.app_mut().world_mut();
    spawn_box_on_plane(world, 1.0, true);
    for (order, origin) in [(0, 0), (1, SIZE.x)] {
        let mut camera = world.spawn((
            Camera3d::default(),
            Camera {
                order,
                viewport: Some(Viewport {
                    physical_position: UVec2::new(origin, 0),
                    physical_size: SIZE,
                    ..default()
                }),
                ..default()
            },
            RenderTarget::Image(target.clone().into()),
            view().transform(),
        ));
        if order == 1 && right_ssao {
            camera.insert(Ssao::high());
        }
    }
    renderer.render().unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn only_the_camera_with_ssao_is_darkened() {
    let frame = split_screen(true);
    frame.save_png(out_path("two_cameras")).unwrap();
    let reference = split_screen(false);
    let corner = view().project(Vec3::new(0.53, 0.0, 0.0), SIZE);
    let left = srgb_to_linear(frame.pixel(corner.x, corner.y)[1]);
    let right = srgb_to_linear(frame.pixel(corner.x + SIZE.x, corner.y)[1]);
    assert!(
        right < 0.85 * left,
        "right (Ssao) {right} vs left {left}, linear"
    );
    // The left half is exactly what it is without any Ssao camera.
    for y in 0..SIZE.y {
        for x in 0..SIZE.x {
            let d = max_channel_difference(&frame.pixel(x, y), &reference.pixel(x, y));
            assert!(d <= 1, "left half changed at ({x}, {y}) by {d}");
        }
    }
}

#[test]
fn transparent_geometry_is_not_darkened() {
    // An unlit, alpha-blended quad (alpha 1) over the crease: drawn after the AO
    // composite, it shows its own colour exactly.
    let colour = Color::srgb_u8(200, 60, 40);
    let at = Vec3::new(0.53, 0.0, 0.0).lerp(view().eye, 0.3);
    let scene = move |world: &mut World| {
        spawn_box_on_plane(world, 1.0, true);
        let quad = world
            .resource_mut::<Assets<Mesh>>()
            .add(Rectangle::new(0.6, 0.6));
        let glass = world
            .resource_mut::<Assets<StandardMaterial>>()
            .add(StandardMaterial {
                base_color: colour,
                unlit: true,
                alpha_mode: AlphaMode::Blend,
                ..default()
            });
        world.spawn((
            Mesh3d(quad),
            MeshMaterial3d(glass),
            // A rectangle faces +Z: look away from the eye so its front faces it.
            Transform::from_translation(at).looking_at(2.0 * at - view().eye, Vec3::Y),
        ));
    };
    let frame = render_scene(SIZE, view(), true, scene, |c| {
        c.insert(Ssao::high());
    });
    frame.save_png(out_path("glass_over_crease")).unwrap();
    let without_ssao = render_scene(SIZE, view(), true, scene, |c| {
        c.insert(bevy::render::view::Msaa::Off);
    });
    let corner = view().project(Vec3::new(0.53, 0.0, 0.0), SIZE);
    let pixel = frame.pixel(corner.x, corner.y);
    let expected = without_ssao.pixel(corner.x, corner.y);
    assert!(
        pixel[0] > 2 * pixel[1],
        "the glass covers the crease: {pixel:?}"
    );
    let d = max_channel_difference(&pixel, &expected);
    assert!(
        d <= 1,
        "glass over the crease is {pixel:?} with Ssao, {expected:?} without"
    );
}
