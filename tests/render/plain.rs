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

fn srgb_to_linear(byte: u8) -> f32 {
    let c = byte as f32 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

#[test]
fn ssao_multiplies_the_lit_colour() {
    let scene = |world: &mut World| spawn_box_on_plane(world, 1.0, true);
    let msaa_off = |c: &mut EntityWorldMut| {
        c.insert(bevy::render::view::Msaa::Off);
    };
    let plain = render_scene(SIZE, view(), true, scene, msaa_off);
    let lit = render_scene(SIZE, view(), true, scene, |c| {
        c.insert(Ssao::high());
    });
    let ao = render_scene(SIZE, view(), true, scene, |c| {
        c.insert((Ssao::high(), NprDebugView::BlurredAo));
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

/// Two cameras side by side on one target: only the one with `Ssao` is darkened.
fn split_screen(left_ssao: bool) -> bevy_npr_ssao::headless::Frame {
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
        if order == 0 && left_ssao {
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
        left < 0.75 * right,
        "left (Ssao) {left} vs right {right}, linear"
    );
    // The right half is exactly what it is without any Ssao camera.
    for y in 0..SIZE.y {
        for x in SIZE.x..2 * SIZE.x {
            let d = max_channel_difference(&frame.pixel(x, y), &reference.pixel(x, y));
            assert!(d <= 1, "right half changed at ({x}, {y}) by {d}");
        }
    }
}
