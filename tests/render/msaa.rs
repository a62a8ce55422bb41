//! MSAA kept on cameras with our components: edges stay anti-aliased, the AO matches
//! the single-sampled result, and nothing is switched off behind the user's back.

use bevy::{core_pipeline::tonemapping::Tonemapping, prelude::*, render::view::Msaa};
use bevy_npr_ssao::{headless::Frame, prelude::*};

use crate::common::*;

const SIZE: UVec2 = UVec2::new(160, 120);

/// A white unlit box, turned so its silhouette runs diagonally, against the black
/// sky: without MSAA every pixel is white or black, with it the edge pixels are grey.
fn box_against_the_sky(world: &mut World) {
    let cube = world
        .resource_mut::<Assets<Mesh>>()
        .add(Cuboid::from_length(1.0));
    let white = world
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial {
            base_color: Color::WHITE,
            unlit: true,
            ..default()
        });
    world.spawn((
        Mesh3d(cube),
        MeshMaterial3d(white),
        Transform::from_rotation(Quat::from_euler(EulerRot::XYZ, 0.5, 0.7, 0.3)),
    ));
    world.insert_resource(ClearColor(Color::BLACK));
}

/// Pixels strictly between the box's white and the sky's black: partial coverage.
fn intermediate_pixels(frame: &Frame) -> usize {
    frame
        .rgba
        .chunks_exact(4)
        .filter(|p| (25..=230).contains(&p[0]))
        .count()
}

fn render_box(msaa: Msaa, ssao: bool) -> Frame {
    let view = View::new(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO);
    render_scene(SIZE, view, true, box_against_the_sky, |camera| {
        // Unlit white stays white: every covered pixel is 255, every other 0.
        camera.insert((msaa, Tonemapping::None));
        if ssao {
            camera.insert(Ssao::high());
        }
    })
}

#[test]
fn silhouettes_keep_their_msaa_coverage_with_ssao() {
    let plain_off = render_box(Msaa::Off, false);
    let plain = render_box(Msaa::Sample4, false);
    let ours = render_box(Msaa::Sample4, true);
    ours.save_png(out_path("msaa_box_ssao")).unwrap();
    plain.save_png(out_path("msaa_box_plain")).unwrap();
    let (off, plain, ours) = (
        intermediate_pixels(&plain_off),
        intermediate_pixels(&plain),
        intermediate_pixels(&ours),
    );
    println!(
        "intermediate silhouette pixels: MSAA off {off}, plain MSAA 4x {plain}, Ssao + MSAA 4x {ours}"
    );
    assert!(
        plain > 100,
        "plain MSAA should blend the box's edges ({plain})"
    );
    assert!(
        off < plain / 10,
        "without MSAA the edges are hard ({off} vs {plain})"
    );
    assert!(
        ours * 5 >= plain * 4,
        "with Ssao, {ours} partially covered pixels, below 80 % of plain MSAA's {plain}"
    );
}

/// (crease, open floor) AO of the box-on-floor scene, as the composite applies it.
fn crease_and_floor(msaa: Msaa, method: AoMethod) -> (f32, f32) {
    let view = View::new(Vec3::new(2.2, 1.8, 2.2), Vec3::new(0.0, 0.3, 0.0));
    let frame = render_scene(
        SIZE,
        view,
        true,
        |world| spawn_box_on_plane(world, 1.0, true),
        |camera| {
            let ssao = Ssao {
                method,
                ..Ssao::high()
            };
            camera.insert((msaa, ssao, NprDebugView::BlurredAo));
        },
    );
    frame
        .save_png(out_path(&format!("msaa_ao_{}_{method:?}", msaa.samples())))
        .unwrap();
    // The floor 3 cm in front of the box's +x face, half-way along it, and the open
    // floor more than 3 AO radii away.
    let crease = view.project(Vec3::new(0.53, 0.0, 0.0), SIZE);
    let floor = view.project(Vec3::new(1.8, 0.0, 2.0), SIZE);
    let mean = |p: UVec2| {
        let w = window(&frame, p, 1);
        w.iter().sum::<f32>() / w.len() as f32
    };
    (mean(crease), mean(floor))
}

#[test]
fn ao_with_msaa_matches_ao_without_and_nothing_is_switched_off() {
    let _ = take_warnings();
    for method in [AoMethod::hemisphere(32), AoMethod::horizon(4, 8)] {
        let (crease_off, floor_off) = crease_and_floor(Msaa::Off, method);
        let (crease_4, floor_4) = crease_and_floor(Msaa::Sample4, method);
        println!(
            "{method:?}: crease AO {crease_off:.3} (MSAA off) vs {crease_4:.3} (4x); \
             open floor {floor_off:.3} vs {floor_4:.3}"
        );
        assert!(
            crease_off < 0.8,
            "the crease should be occluded ({crease_off})"
        );
        assert!(
            floor_off > 0.95,
            "the open floor should not be ({floor_off})"
        );
        assert!(
            (crease_4 - crease_off).abs() <= 0.03,
            "crease {crease_4} vs {crease_off}"
        );
        assert!(
            (floor_4 - floor_off).abs() <= 0.03,
            "floor {floor_4} vs {floor_off}"
        );
    }
    // Ours, and any error: other tests' apps may log their own warnings meanwhile.
    let warnings: Vec<String> = take_warnings()
        .into_iter()
        .filter(|w| w.contains("bevy_npr_ssao") || w.starts_with("ERROR"))
        .collect();
    assert!(warnings.is_empty(), "warnings with MSAA on: {warnings:#?}");
}

#[test]
fn outlines_draw_on_the_resolved_image_with_msaa() {
    let view = View::new(Vec3::new(2.2, 1.6, 2.6), Vec3::new(0.0, 0.3, 0.0));
    let lines = |msaa: Msaa| {
        let frame = render_scene(
            SIZE,
            view,
            true,
            |world| spawn_box_on_plane(world, 1.0, true),
            |camera| {
                camera.insert((
                    msaa,
                    Outlines {
                        silhouette: Some(SilhouetteStyle {
                            color: Color::srgb(1.0, 0.0, 0.0),
                            ..default()
                        }),
                        ..default()
                    },
                ));
            },
        );
        frame
            .save_png(out_path(&format!("msaa_lines_{}", msaa.samples())))
            .unwrap();
        // How much red the silhouette lines add, in pixels' worth of pure red (the
        // scene itself is grey).
        frame
            .rgba
            .chunks_exact(4)
            .map(|p| (p[0] as f32 - p[1].max(p[2]) as f32).max(0.0) / 255.0)
            .sum::<f32>()
    };
    let (off, on) = (lines(Msaa::Off), lines(Msaa::Sample4));
    println!("silhouette redness: MSAA off {off:.1}, 4x {on:.1} pixels' worth");
    assert!(off > 50.0, "silhouette lines without MSAA ({off})");
    assert!(
        on > off * 0.8 && on < off * 1.25,
        "lines with MSAA ({on}) should match those without ({off})"
    );
}
