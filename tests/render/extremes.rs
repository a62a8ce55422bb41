//! AO stays finite, in [0, 1] and sensible at the extremes of every setting. The AO
//! and the G-buffer's depth are read back as raw floats (a float target makes the AO
//! chain compute in 32-bit floats), so a NaN or an out-of-range value is seen.

use bevy::{camera::Hdr, prelude::*, render::view::Msaa};
use bevy_npr_ssao::{prelude::*, prepass::SKY_DEPTH, validation::Sanitize};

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

/// Renders AO and depth for `ssao` at `scale` as floats, checks that every value is
/// finite (depth: a distance or the sky; AO: within `[0, 1]`), that geometry is
/// visible, and returns (open floor AO, corner AO, mean AO of the surface).
fn check(
    name: &str,
    view: View,
    scale: f32,
    ssao: Ssao,
    extra: impl Fn(&mut EntityWorldMut) + Copy,
) -> (f32, f32, f32) {
    let render = |mode: NprDebugView| {
        render_floats(
            SIZE,
            view,
            |world| spawn_box_on_plane(world, scale, true),
            |camera| {
                camera.insert((ssao, mode));
                extra(camera);
            },
        )
    };
    let ao = render(NprDebugView::BlurredAo);
    ao.save_png(out_path(&format!("extreme_{name}"))).unwrap();
    let depth = render(NprDebugView::Depth);
    let (ao, depth) = (ao.floats.unwrap(), depth.floats.unwrap());
    for (i, (a, d)) in ao.iter().zip(&depth).enumerate() {
        let (x, y) = (i as u32 % SIZE.x, i as u32 / SIZE.x);
        assert!(
            d.x.is_finite() && d.x >= 0.0,
            "{name}: depth {} at ({x}, {y})",
            d.x
        );
        assert!(
            (0.0..=1.0).contains(&a.x),
            "{name}: AO {} at ({x}, {y})",
            a.x
        );
    }
    let surface: Vec<f32> = ao
        .iter()
        .zip(&depth)
        .filter(|(_, d)| d.x < SKY_DEPTH)
        .map(|(a, _)| a.x)
        .collect();
    assert!(
        surface.len() > (SIZE.x * SIZE.y / 4) as usize,
        "{name}: too little geometry visible ({} pixels)",
        surface.len()
    );
    let (mean, _) = mean_variance(&surface);
    let at = |p: Vec3, radius: u32| {
        let pixel = view.project(p * scale, SIZE);
        let mut values = Vec::new();
        for y in pixel.y.saturating_sub(radius)..=(pixel.y + radius).min(SIZE.y - 1) {
            for x in pixel.x.saturating_sub(radius)..=(pixel.x + radius).min(SIZE.x - 1) {
                values.push(ao[(y * SIZE.x + x) as usize].x);
            }
        }
        values
    };
    let open = mean_variance(&at(Vec3::new(1.8, 0.0, 2.0), 1)).0;
    let corner = at(Vec3::new(0.53, 0.0, 0.0), 2)
        .into_iter()
        .fold(1.0, f32::min);
    (open, corner, mean)
}

/// What every sensible AO shows on this scene: the crease darker than the open floor.
fn assert_sensible(name: &str, (open, corner, _): (f32, f32, f32)) {
    assert!(
        open > OPEN_AO && corner < CREASE_AO,
        "{name}: open floor {open}, corner {corner}"
    );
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
        let (open, corner, _) = check(&format!("near_{near}"), view, scale, ssao, nothing);
        assert!(
            open > 0.9 && corner < open,
            "near {near}: open {open}, corner {corner}"
        );
    }
}

#[test]
fn radius_extremes() {
    // A radius far below a pixel finds no occluder: AO 1 everywhere.
    let tiny = Ssao {
        radius: 1e-5,
        ..Ssao::high()
    };
    let (open, corner, mean) = check("radius_tiny", view(1.0), 1.0, tiny, nothing);
    assert!(
        open > 0.99 && corner > 0.99 && mean > 0.99,
        "tiny radius: open {open}, corner {corner}, mean {mean}"
    );
    // A radius far beyond the scene: every sample lands off screen, so the AO is 1
    // everywhere (finite, in range) and one warning says why.
    let huge = Ssao {
        radius: 1e4,
        method: AoMethod::hemisphere(32),
        ..Ssao::high()
    };
    let _ = take_warnings();
    let (open, corner, mean) = check("radius_huge", view(1.0), 1.0, huge, nothing);
    println!("huge radius: open {open}, corner {corner}, mean {mean}");
    assert!(
        open == 1.0 && corner == 1.0 && mean == 1.0,
        "huge radius: open {open}, corner {corner}, mean {mean}"
    );
    let warnings = take_warnings();
    let said = warnings
        .iter()
        .filter(|w| w.contains("times the distance to the farthest mesh"))
        .count();
    // Once per camera: the AO and the depth renders are two apps.
    assert_eq!(said, 2, "huge radius warned {warnings:#?}");
}

#[test]
fn sample_count_extremes() {
    for samples in [1, 256] {
        let ssao = Ssao {
            // The hemisphere estimator at full resolution: what this test is about.
            method: AoMethod::hemisphere(samples),
            resolution: AoResolution::Full,
            ..Ssao::high()
        };
        let (open, corner, mean) =
            check(&format!("samples_{samples}"), view(1.0), 1.0, ssao, nothing);
        println!("{samples} samples: open {open}, corner {corner}, mean {mean}");
        // One sample is noisy but the crease still reads occluded (measured: the
        // darkest pixel by the box 0.44 with 1 sample, 0.48 with 256).
        assert!(open > 0.9, "{samples} samples: open floor {open}");
        assert!(corner < CREASE_AO, "{samples} samples: corner {corner}");
    }
}

#[test]
fn scene_scale_extremes() {
    for scale in [0.01, 1000.0] {
        let ssao = Ssao {
            radius: 0.5 * scale,
            ..Ssao::high()
        };
        let name = format!("scale_{scale}");
        assert_sensible(&name, check(&name, view(scale), scale, ssao, nothing));
    }
}

#[test]
fn orthographic_projection() {
    let view = View {
        orthographic: Some(4.0),
        ..view(1.0)
    };
    assert_sensible(
        "orthographic",
        check("orthographic", view, 1.0, Ssao::high(), nothing),
    );
}

#[test]
fn degenerate_target_sizes() {
    for size in [UVec2::new(1, 1), UVec2::new(3, 1000), UVec2::new(1000, 3)] {
        let frame = render_floats(
            size,
            view(1.0),
            |world| spawn_box_on_plane(world, 1.0, true),
            |camera| {
                camera.insert((Ssao::high(), NprDebugView::BlurredAo));
            },
        );
        let floats = frame.floats.unwrap();
        assert_eq!(floats.len(), (size.x * size.y) as usize);
        assert!(
            floats.iter().all(|p| (0.0..=1.0).contains(&p.x)),
            "{size}: {:?}",
            floats.iter().find(|p| !(0.0..=1.0).contains(&p.x))
        );
    }
}

#[test]
fn hdr_camera() {
    assert_sensible(
        "hdr",
        check("hdr", view(1.0), 1.0, Ssao::high(), |c| {
            c.insert(Hdr);
        }),
    );
}

#[test]
fn msaa_4x_keeps_the_ao() {
    assert_sensible(
        "msaa",
        check("msaa", view(1.0), 1.0, Ssao::high(), |c| {
            c.insert(Msaa::Sample4);
        }),
    );
}

#[test]
fn out_of_range_settings_render_as_their_sanitized_values() {
    let wild = Ssao {
        radius: f32::NAN,
        intensity: -3.0,
        bias: f32::INFINITY,
        thickness: f32::NAN,
        blur: AoBlur::Bilateral {
            radius: 1000,
            depth_sigma: 0.0,
            normal_sigma: f32::NAN,
        },
        ..Ssao::high()
    };
    let render = |ssao: Ssao| {
        render_floats(
            SIZE,
            view(1.0),
            |world| spawn_box_on_plane(world, 1.0, true),
            |camera| {
                camera.insert((ssao, NprDebugView::BlurredAo));
            },
        )
    };
    let _ = take_warnings();
    let clamped = render(wild);
    let warnings = take_warnings();
    let (sanitized, fields) = wild.sanitized();
    assert_eq!(clamped, render(sanitized), "rendered as its sanitized self");
    for field in fields {
        let needle = format!("Ssao::{field} is out of range");
        let count = warnings.iter().filter(|w| w.contains(&needle)).count();
        assert_eq!(count, 1, "{needle}: {warnings:#?}");
    }
    // Intensity -3 clamps to Ssao::MIN_INTENSITY (0.01): the AO all but vanishes (a
    // visibility of 0.006 would still read 0.95; the darkest here is about 0.3, 0.988).
    let floats = clamped.floats.unwrap();
    let darkest = floats.iter().map(|p| p.x).fold(1.0, f32::min);
    assert!(
        (0.95..1.0).contains(&darkest),
        "intensity at its least: darkest AO {darkest}"
    );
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
