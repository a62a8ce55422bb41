//! Our passes against Bevy's post-processing: with bloom, TAA (with and without
//! `TemporalAo`), FXAA, SMAA and depth of field, a camera with `Ssao` and `Outlines`
//! renders without a wgpu error, with its lines and its AO. The lines run after Bevy's
//! main pass and before `EarlyPostProcess` (`NprSystems`), so each effect sees them.

use bevy::{
    anti_alias::{fxaa::Fxaa, smaa::Smaa, taa::TemporalAntiAliasing},
    camera::Hdr,
    core_pipeline::tonemapping::Tonemapping,
    post_process::{bloom::Bloom, dof::DepthOfField},
    prelude::*,
    render::view::Msaa,
};
use bevy_npr_ssao::{headless::Frame, prelude::*};

use crate::common::*;

const SIZE: UVec2 = UVec2::new(128, 96);

fn view() -> View {
    View::new(Vec3::new(2.2, 2.0, 3.2), Vec3::new(0.0, 0.3, 0.0))
}

/// The box on the floor through a camera with `npr` (our components) and `effect`.
/// TAA never repeats a frame bit for bit, so every render runs a fixed number of
/// frames after the pipelines settle instead of waiting for a stable image.
fn render(npr: bool, effect: impl FnOnce(&mut EntityWorldMut)) -> Frame {
    render_scene_after(
        SIZE,
        view(),
        20,
        |world| spawn_box_on_plane(world, 1.0, true),
        |camera| {
            camera.insert((Msaa::Off, Tonemapping::None));
            if npr {
                camera.insert((Ssao::high(), Outlines::default()));
            }
            effect(camera);
        },
    )
}

fn luminance(p: [u8; 4]) -> f32 {
    (0.2126 * p[0] as f32 + 0.7152 * p[1] as f32 + 0.0722 * p[2] as f32) / 255.0
}

/// Pixels less than half as bright as the brightest within 2 pixels: sharp dark
/// lines. Bloom and depth of field lighten and soften our black lines, but keep them
/// well below the surfaces beside them; the AO's gradients are too smooth to count.
fn line_pixels(frame: &Frame) -> usize {
    let brightness = |x: u32, y: u32| {
        let p = frame.pixel(x, y);
        luminance([p[0], p[1], p[2], p[3]])
    };
    let mut count = 0;
    for y in 2..frame.size.y - 2 {
        for x in 2..frame.size.x - 2 {
            let brightest = (y - 2..=y + 2)
                .flat_map(|v| (x - 2..=x + 2).map(move |u| (u, v)))
                .map(|(u, v)| brightness(u, v))
                .fold(0.0, f32::max);
            if brightness(x, y) < 0.5 * brightest {
                count += 1;
            }
        }
    }
    count
}

/// Mean luminance of the 100 darkest pixels: 0 where black lines are left as drawn.
fn darkest(frame: &Frame) -> f32 {
    let mut values: Vec<f32> = frame
        .rgba
        .chunks_exact(4)
        .map(|p| luminance([p[0], p[1], p[2], p[3]]))
        .collect();
    values.sort_by(f32::total_cmp);
    values[..100].iter().sum::<f32>() / 100.0
}

/// How much darker the floor is beside the box (its contact shadow from the AO) than
/// in the open, as a fraction of the open floor's brightness.
fn contact_darkening(frame: &Frame) -> f32 {
    let beside = view().project(Vec3::new(0.65, 0.0, 0.15), frame.size);
    let open = view().project(Vec3::new(1.6, 0.0, -0.6), frame.size);
    let brightness = |p: UVec2| mean_rgb(frame, p, 1).element_sum();
    1.0 - brightness(beside) / brightness(open)
}

#[test]
fn lines_and_ao_survive_bevys_post_processing() {
    let plain = render(false, |_| {});
    let (plain_lines, plain_contact) = (line_pixels(&plain), contact_darkening(&plain));
    println!("plain Bevy: {plain_lines} line pixels, contact {plain_contact:.3}");
    type Effect = fn(&mut EntityWorldMut);
    let effects: [(&str, Effect); 7] = [
        ("none", |_| {}),
        ("bloom", |c| {
            c.insert((Hdr, Bloom::NATURAL));
        }),
        ("taa", |c| {
            c.insert(TemporalAntiAliasing::default());
        }),
        ("taa_temporal_ao", |c| {
            c.insert((TemporalAntiAliasing::default(), TemporalAo::default()));
        }),
        ("fxaa", |c| {
            c.insert(Fxaa::default());
        }),
        ("smaa", |c| {
            c.insert(Smaa::default());
        }),
        ("depth_of_field", |c| {
            c.insert((
                Hdr,
                DepthOfField {
                    focal_distance: view().eye.distance(view().look_at),
                    ..default()
                },
            ));
        }),
    ];
    for (name, effect) in effects {
        let frame = render(true, effect);
        frame
            .save_png(out_path(&format!("post_process_{name}")))
            .unwrap();
        let (lines, contact) = (line_pixels(&frame), contact_darkening(&frame));
        println!("{name}: {lines} line pixels, contact {contact:.3}");
        let warnings = take_warnings();
        assert!(
            !warnings.iter().any(|w| w.starts_with("ERROR")),
            "{name}: {warnings:#?}"
        );
        // The box's silhouette and creases: a few hundred pixels of line at this size.
        assert!(
            lines > plain_lines + 100,
            "{name}: only {lines} line pixels"
        );
        // The AO's contact shadow: beside the box the floor is darker than in plain
        // Bevy (whose floor has no AO) by a tenth of its brightness at least.
        assert!(
            contact > plain_contact + 0.1,
            "{name}: contact darkening {contact:.3} (plain {plain_contact:.3})"
        );
    }
}

/// The effects that run after the lines process them: bloom spreads light over the
/// black lines (their darkest pixels are no longer black), and depth of field focused
/// just in front of the camera blurs them (far fewer sharp dark pixels than in focus).
/// Were the lines drawn after either, they would stay black and sharp.
#[test]
fn bloom_and_depth_of_field_see_the_lines() {
    let sharp = render(true, |_| {});
    let bloomed = render(true, |c| {
        c.insert((Hdr, Bloom::NATURAL));
    });
    let defocused = render(true, |c| {
        c.insert((
            Hdr,
            // Focused 0.3 m away at f/0.5: the box, 3.5 m away, has a circle of
            // confusion of about 17 px at this size (Bevy's physical camera: a 22 mm
            // lens for the 45 degree view on its 18.66 mm sensor).
            DepthOfField {
                focal_distance: 0.3,
                aperture_f_stops: 0.5,
                ..default()
            },
        ));
    });
    defocused
        .save_png(out_path("post_process_depth_of_field_defocused"))
        .unwrap();
    let (plain, bloom) = (darkest(&sharp), darkest(&bloomed));
    let (in_focus, out_of_focus) = (line_pixels(&sharp), line_pixels(&defocused));
    println!(
        "darkest pixels {plain:.3} -> {bloom:.3} with bloom; line pixels {in_focus} -> \
         {out_of_focus} out of focus"
    );
    // Black lines read 0; bloom lifts them by a few percent of the white floor's glow.
    assert!(
        plain < 0.01,
        "the lines are black without bloom: {plain:.3}"
    );
    assert!(bloom > 0.02, "bloom lifts the lines: {bloom:.3}");
    // Out of focus, the box's lines (about 200 pixels, beside the horizon's 270 that
    // plain Bevy has too: sky against floor stays a hard edge) blur into its faces.
    assert!(
        out_of_focus + 150 < in_focus,
        "depth of field blurs the lines: {out_of_focus} of {in_focus} remain"
    );
}
