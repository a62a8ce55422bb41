//! AO stays finite, in [0, 1] and sensible at the extremes of every setting. The AO
//! buffer is read back through the debug view; a NaN would read as 0 (black), so
//! "sensible" checks also catch NaNs.

use bevy::{camera::Hdr, prelude::*, render::view::Msaa};
use bevy_npr_ssao::{headless::Frame, prelude::*};

use crate::common::*;

const SIZE: UVec2 = UVec2::new(128, 128);

fn view(scale: f32) -> View {
    View {
        near: 0.1 * scale,
        ..View::new(
            Vec3::new(2.2, 1.8, 2.2) * scale,
            Vec3::new(0.0, 0.3, 0.0) * scale,
        )
    }
}

/// Non-sky pixels of an AO frame: the normals view marks the sky black, and no unit
/// normal encodes to black.
fn surface_values(ao: &Frame, normals: &Frame) -> Vec<f32> {
    ao.values()
        .into_iter()
        .zip(normals.rgba.chunks_exact(4))
        .filter(|(_, n)| n[..3] != [0, 0, 0])
        .map(|(v, _)| v)
        .collect()
}

/// Renders AO and depth for `ssao` at `scale`, checks the basic invariants and
/// returns (open floor AO, corner AO).
fn check(
    name: &str,
    view: View,
    scale: f32,
    ssao: Ssao,
    extra: impl Fn(&mut EntityWorldMut) + Copy,
) -> (f32, f32) {
    let render = |mode: NprDebugView| {
        render_scene(
            SIZE,
            view,
            true,
            |world| spawn_box_on_plane(world, scale, true),
            |camera| {
                camera.insert((ssao, mode));
                extra(camera);
            },
        )
    };
    let ao = render(NprDebugView::BlurredAo);
    ao.save_png(out_path(&format!("extreme_{name}"))).unwrap();
    let normals = render(NprDebugView::Normals);
    let surface = surface_values(&ao, &normals);
    assert!(!surface.is_empty(), "{name}: no geometry visible");
    assert!(surface.iter().all(|v| (0.0..=1.0).contains(v)));
    let (mean, _) = mean_variance(&surface);
    assert!(
        mean > 0.5,
        "{name}: mean AO {mean}, looks like NaN or self-occlusion"
    );
    if view.orthographic.is_some() {
        return (mean, mean);
    }
    let open = view.project(Vec3::new(1.8, 0.0, 2.0) * scale, SIZE);
    let corner = view.project(Vec3::new(0.53, 0.0, 0.0) * scale, SIZE);
    (
        mean_variance(&window(&ao, open, 1)).0,
        window(&ao, corner, 2).into_iter().fold(1.0, f32::min),
    )
}

fn nothing(_: &mut EntityWorldMut) {}

#[test]
fn near_plane_extremes() {
    for near in [1e-4, 10.0] {
        // A near plane of 10 needs the camera 10+ units away from what it shows.
        let scale = if near > 1.0 { 8.0 } else { 1.0 };
        let view = View {
            near,
            ..view(scale)
        };
        let ssao = Ssao {
            radius: 0.5 * scale,
            ..Ssao::high()
        };
        let (open, corner) = check(&format!("near_{near}"), view, scale, ssao, nothing);
        assert!(
            open > 0.9 && corner < open,
            "near {near}: open {open}, corner {corner}"
        );
    }
}

#[test]
fn radius_extremes() {
    // A radius far below a pixel finds no occluder; a huge one still stays finite.
    let (open, corner) = check(
        "radius_tiny",
        view(1.0),
        1.0,
        Ssao {
            radius: 1e-5,
            ..Ssao::high()
        },
        nothing,
    );
    assert!(
        open > 0.95 && corner > 0.95,
        "tiny radius: open {open}, corner {corner}"
    );
    check(
        "radius_huge",
        view(1.0),
        1.0,
        Ssao {
            radius: 1e4,
            ..Ssao::high()
        },
        nothing,
    );
}

#[test]
fn sample_count_extremes() {
    for samples in [1, 256] {
        let (open, corner) = check(
            &format!("samples_{samples}"),
            view(1.0),
            1.0,
            Ssao {
                samples,
                ..Ssao::high()
            },
            nothing,
        );
        assert!(open > 0.9, "{samples} samples: open floor {open}");
        if samples == 256 {
            assert!(corner < 0.7, "256 samples: corner {corner}");
        }
    }
}

#[test]
fn scene_scale_extremes() {
    for scale in [0.01, 1000.0] {
        let ssao = Ssao {
            radius: 0.5 * scale,
            ..Ssao::high()
        };
        let (open, corner) = check(&format!("scale_{scale}"), view(scale), scale, ssao, nothing);
        assert!(
            open > 0.95 && corner < 0.7,
            "scale {scale}: open {open}, corner {corner}"
        );
    }
}

#[test]
fn orthographic_projection() {
    let view = View {
        orthographic: Some(4.0),
        ..view(1.0)
    };
    check("orthographic", view, 1.0, Ssao::high(), nothing);
}

#[test]
fn degenerate_target_sizes() {
    for size in [UVec2::new(1, 1), UVec2::new(3, 1000), UVec2::new(1000, 3)] {
        let frame = render_scene(
            size,
            view(1.0),
            true,
            |world| spawn_box_on_plane(world, 1.0, true),
            |camera| {
                camera.insert((Ssao::high(), NprDebugView::BlurredAo));
            },
        );
        assert_eq!(frame.size, size);
        assert!(frame.values().iter().all(|v| (0.0..=1.0).contains(v)));
    }
}

#[test]
fn hdr_camera() {
    let (open, corner) = check("hdr", view(1.0), 1.0, Ssao::high(), |c| {
        c.insert(Hdr);
    });
    assert!(
        open > 0.95 && corner < 0.7,
        "hdr: open {open}, corner {corner}"
    );
}

#[test]
fn msaa_4x_keeps_the_ao() {
    let (open, corner) = check("msaa", view(1.0), 1.0, Ssao::high(), |c| {
        c.insert(Msaa::Sample4);
    });
    assert!(
        open > 0.95 && corner < 0.7,
        "msaa: open {open}, corner {corner}"
    );
}

#[test]
fn out_of_range_settings_are_clamped() {
    let wild = Ssao {
        radius: f32::NAN,
        intensity: -3.0,
        bias: f32::INFINITY,
        samples: 0,
        blur: AoBlur::Bilateral {
            radius: 1000,
            depth_sigma: 0.0,
            normal_sigma: f32::NAN,
        },
        ..Ssao::high()
    };
    check("clamped", view(1.0), 1.0, wild, nothing);
}

#[test]
fn debug_view_without_ssao_draws_the_scene() {
    // Nothing to show: one warning, and the camera renders as if it had no debug view.
    let scene = |world: &mut World| spawn_box_on_plane(world, 1.0, true);
    let plain = render_scene(SIZE, view(1.0), true, scene, |_| {});
    let debug = render_scene(SIZE, view(1.0), true, scene, |c| {
        c.insert(NprDebugView::RawAo);
    });
    assert_eq!(plain, debug);
}
