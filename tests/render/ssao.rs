//! Stage 3: AO where geometry occludes, none where it does not.

use bevy::prelude::*;
use bevy_npr_ssao::{headless::Frame, prelude::*};

use crate::common::*;

const SIZE: UVec2 = UVec2::new(192, 192);

fn corner_view() -> View {
    View::new(Vec3::new(2.2, 1.8, 2.2), Vec3::new(0.0, 0.3, 0.0))
}

/// The darkest AO on the floor 3 cm in front of the box's +x face (half-way along it),
/// and the mean AO of open floor at `open`, under `corner_view`.
fn corner_and_floor(frame: &Frame, view: View, open: Vec3) -> (f32, f32) {
    let corner = view.project(Vec3::new(0.53, 0.0, 0.0), SIZE);
    let corner_ao = window(frame, corner, 1).into_iter().fold(1.0, f32::min);
    let (open_ao, _) = mean_variance(&window(frame, view.project(open, SIZE), 2));
    (corner_ao, open_ao)
}

#[test]
fn crease_is_dark_and_open_floor_is_not() {
    let view = corner_view();
    let frame = render_ao(SIZE, view, 1.0, true, Ssao::high(), NprDebugView::BlurredAo);
    frame.save_png(out_path("ssao_box_on_plane")).unwrap();

    // The floor 3 cm in front of the box's +x face, half-way along it.
    let corner = view.project(Vec3::new(0.53, 0.0, 0.0), SIZE);
    let corner_ao = window(&frame, corner, 1).into_iter().fold(1.0, f32::min);
    assert!(
        corner_ao < CREASE_AO,
        "AO in the inner corner is {corner_ao}"
    );

    // The floor more than 3 radii from the box.
    for point in [
        Vec3::new(1.8, 0.0, 2.0),
        Vec3::new(-1.0, 0.0, 2.2),
        Vec3::new(2.3, 0.0, -0.6),
    ] {
        let pixel = view.project(point, SIZE);
        let (mean, _) = mean_variance(&window(&frame, pixel, 2));
        assert!(
            mean > OPEN_AO,
            "open floor at {point} ({pixel}) has AO {mean}"
        );
    }
}

#[test]
fn flat_floor_at_grazing_angle_is_unoccluded() {
    // Eye 20 cm above an endless floor: the far floor is seen at a few degrees.
    let view = View::new(Vec3::new(0.0, 0.2, 5.0), Vec3::new(0.0, 0.0, -5.0));
    let frame = render_ao(SIZE, view, 1.0, false, Ssao::high(), NprDebugView::RawAo);
    frame.save_png(out_path("ssao_grazing_floor")).unwrap();
    let depth = render_ao(SIZE, view, 1.0, false, Ssao::high(), NprDebugView::Depth);
    let floor: Vec<f32> = frame
        .values()
        .into_iter()
        .zip(depth.values())
        .filter(|&(_, d)| d > 0.0) // the sky is black in the depth view
        .map(|(ao, _)| ao)
        .collect();
    assert!(
        floor.len() > (SIZE.x * SIZE.y / 3) as usize,
        "floor covers the lower half"
    );
    let worst = floor.iter().copied().fold(1.0, f32::min);
    let (mean, _) = mean_variance(&floor);
    // A plane occludes nothing of itself: the reference is 1 on every floor pixel.
    assert!(
        worst > OPEN_AO,
        "darkest floor pixel {worst}: self-occlusion banding"
    );
    assert!(mean > 0.98, "mean floor AO {mean}");
}

#[test]
fn half_resolution_still_finds_the_crease() {
    let view = corner_view();
    let frame = render_ao(
        SIZE,
        view,
        1.0,
        true,
        Ssao::medium(),
        NprDebugView::BlurredAo,
    );
    frame.save_png(out_path("ssao_half_resolution")).unwrap();
    let (corner_ao, open_ao) = corner_and_floor(&frame, view, Vec3::new(1.8, 0.0, 2.0));
    assert!(
        corner_ao < CREASE_AO && open_ao > OPEN_AO,
        "corner {corner_ao}, open {open_ao}"
    );
}

#[test]
fn bevy_ssao_debug_view_shows_bevys_own_ao() {
    let view = corner_view();
    let frame = render_scene(
        SIZE,
        view,
        true,
        |world| spawn_box_on_plane(world, 1.0, true),
        |camera| {
            camera.insert((
                bevy::pbr::ScreenSpaceAmbientOcclusion::default(),
                bevy::render::view::Msaa::Off,
                NprDebugView::BevySsao,
            ));
        },
    );
    frame.save_png(out_path("ssao_bevy_debug_view")).unwrap();
    let (corner_ao, open_ao) = corner_and_floor(&frame, view, Vec3::new(1.8, 0.0, 2.0));
    // Bevy's AO is darker on open floors than ours; the crease is darker still.
    assert!(
        corner_ao + 0.15 < open_ao,
        "Bevy's AO: corner {corner_ao}, open floor {open_ao}"
    );
}

/// `Ssao::tint`: occlusion darkens towards the tint, so the crease of a grey scene
/// turns blue, while open floor (visibility 1) keeps its colour.
#[test]
fn tint_moves_occluded_hue_towards_the_tint() {
    let view = corner_view();
    let lit = |tint: Color| {
        render_scene(
            SIZE,
            view,
            true,
            |world| spawn_box_on_plane(world, 1.0, true),
            |camera| {
                camera.insert(Ssao { tint, ..default() });
            },
        )
    };
    let plain = lit(Color::BLACK);
    let tinted = lit(Color::srgb(0.1, 0.25, 0.9));
    tinted.save_png(out_path("ssao_tint")).unwrap();
    let corner = view.project(Vec3::new(0.53, 0.0, 0.0), SIZE);
    let open = view.project(Vec3::new(1.8, 0.0, 2.0), SIZE);
    let blueness = |c: Vec3| c.z / (c.x + c.y + c.z).max(1e-6);
    let (plain_corner, tinted_corner) = (mean_rgb(&plain, corner, 1), mean_rgb(&tinted, corner, 1));
    let (plain_open, tinted_open) = (mean_rgb(&plain, open, 2), mean_rgb(&tinted, open, 2));
    println!(
        "crease blueness {:.3} -> {:.3}; open floor {plain_open} -> {tinted_open}",
        blueness(plain_corner),
        blueness(tinted_corner)
    );
    // The grey scene's crease is grey without a tint (blueness 1/3, and 0.03 for the
    // sRGB read-back's rounding) and blue with one.
    assert!(
        blueness(plain_corner) < 0.36,
        "untinted crease {plain_corner}"
    );
    assert!(
        blueness(tinted_corner) > blueness(plain_corner) + 0.1,
        "tinted crease {tinted_corner} vs {plain_corner}"
    );
    // Still shade: not brighter than the open floor.
    assert!(tinted_corner.element_sum() < tinted_open.element_sum());
    // Open floor: the same colour within 2/255 a channel.
    assert!(
        (tinted_open - plain_open).abs().max_element() < 2.0 / 255.0,
        "open floor {plain_open} -> {tinted_open}"
    );
}
