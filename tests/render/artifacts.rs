//! The AO's artifacts where surfaces meet (issue 23), each on a scene made for it
//! (`ARTIFACT_SCENES` in examples/common/ao_scenes.rs), with `Ssao::high()` at the
//! reference's radius and intensity 1, as the tradeoff sweep measures it. The oracles
//! are the geometry (which surface each pixel's primary ray hits) and the ray-traced
//! reference, cast only at the pixels a test reads.

use bevy::prelude::*;
use bevy_npr_ssao::prelude::*;

use crate::ao_reference::BEVY_SSAO_RADIUS;
use crate::common::*;
use crate::reference::ReferenceScene;

const SIZE: UVec2 = UVec2::new(320, 240);

/// `Ssao::high()` (or `base`) as the sweep measures it: the reference's radius, no
/// artistic exponent.
fn measured(base: Ssao) -> Ssao {
    Ssao {
        radius: BEVY_SSAO_RADIUS,
        intensity: 1.0,
        ..base
    }
}

fn index(x: u32, y: u32) -> usize {
    (y * SIZE.x + x) as usize
}

/// Where a curved body meets the floor the reference is darkest. Neither the floor pixel
/// at the contact nor the body's lowest pixel above it may be lighter than the floor
/// one pixel farther out by more than the reference is: a thin white line along the
/// contact is.
#[test]
fn the_contact_line_is_not_lighter_than_the_floor_beside_it() {
    let _gpu = gpu_lock();
    // Floor points and the bodies' lowest few centimetres: where the contact is.
    let mut scene = ReferenceScene::new_within("contact", SIZE, |p| p.y < 0.06);
    let hits = scene.hit_points();
    let ao = scene.render_ao(measured(Ssao::high()), false, "artifact_contact_high");
    let floor = |x: u32, y: u32| hits[index(x, y)].is_some_and(|p| p.y < 1e-3);
    let body_near_floor =
        |x: u32, y: u32| hits[index(x, y)].is_some_and(|p| p.y >= 1e-3 && p.y < 0.06);
    // Columns where the body's lower silhouette meets the floor: a body pixel just
    // above the floor, the floor pixel under it, and the floor pixel under that.
    let mut worst = f32::NEG_INFINITY;
    let mut columns = 0;
    // How much lighter than the floor beside it the body's lowest pixel is, beyond
    // what the reference has.
    let mut body_excess = Vec::new();
    for x in 0..SIZE.x {
        for y in 1..SIZE.y - 2 {
            if !(body_near_floor(x, y) && floor(x, y + 1) && floor(x, y + 2)) {
                continue;
            }
            let (body, contact, beside) = (index(x, y), index(x, y + 1), index(x, y + 2));
            let reference = &scene.reference;
            // As much lighter as the reference is, and its noise.
            let allowed = (reference.ao[contact] - reference.ao[beside]).max(0.0)
                + 2.0 * (reference.std_error[contact] + reference.std_error[beside]);
            worst = worst.max(ao[contact] - ao[beside] - allowed);
            body_excess.push(ao[body] - ao[beside] - (reference.ao[body] - reference.ao[beside]));
            columns += 1;
        }
    }
    assert!(columns > 40, "only {columns} contact columns found");
    body_excess.sort_by(f32::total_cmp);
    println!(
        "{columns} contact columns; the contact lighter than beside it by at most {worst:+.4}; the body's lowest pixel lighter than the reference has it: median {:+.4}, largest {:+.4}",
        body_excess[body_excess.len() / 2],
        body_excess[body_excess.len() - 1]
    );
    assert!(
        worst <= 0.02,
        "the contact is lighter than the floor beside it by {worst:.4}"
    );
    // The white line: the body's lowest pixels lighter than the floor beside them by
    // more than the reference has them. Before the G-buffer's checkerboard it was the
    // median column (+0.048 with the plain box blur, +0.033 with the surface-aware one).
    let median = body_excess[body_excess.len() / 2];
    assert!(
        median <= 0.02,
        "the body's lowest pixels are {median:.4} lighter than the reference has them"
    );
}

/// A thin slab stands in front of a wall: the wall beside the slab's silhouette is
/// darkest nearest the slab (the reference is); a band there lighter than the wall a few
/// pixels out is the seam.
#[test]
fn no_bright_band_beside_a_silhouette() {
    let _gpu = gpu_lock();
    let mut scene = ReferenceScene::new_within("slab", SIZE, |p| p.z < -0.79);
    let hits = scene.hit_points();
    let ao = scene.render_ao(measured(Ssao::high()), false, "artifact_slab_high");
    let wall = |x: u32, y: u32| hits[index(x, y)].is_some_and(|p| p.z < -0.79 && p.y > 0.05);
    let slab = |x: u32, y: u32| hits[index(x, y)].is_some_and(|p| p.z > -0.43 && p.z < -0.37);
    let mean = |values: &[usize], image: &[f32]| {
        values.iter().map(|&i| image[i]).sum::<f32>() / values.len() as f32
    };
    let (mut worst, mut worst_reference, mut rows) = (f32::NEG_INFINITY, f32::NEG_INFINITY, 0);
    for y in 0..SIZE.y {
        for x in 1..SIZE.x - 10 {
            // The wall's first pixel right of the slab, and eight more of wall.
            if !(slab(x - 1, y) && (x..x + 10).all(|x| wall(x, y))) {
                continue;
            }
            let band: Vec<usize> = (x..x + 2).map(|x| index(x, y)).collect();
            let out: Vec<usize> = (x + 5..x + 10).map(|x| index(x, y)).collect();
            worst = worst.max(mean(&band, &ao) - mean(&out, &ao));
            worst_reference = worst_reference
                .max(mean(&band, &scene.reference.ao) - mean(&out, &scene.reference.ao));
            rows += 1;
        }
    }
    println!(
        "{rows} rows; the band beside the silhouette lighter than the wall out by at most {worst:+.4} (reference {worst_reference:+.4})"
    );
    assert!(rows > 40, "only {rows} rows found");
    assert!(
        worst_reference < 0.0,
        "the reference has a band too: {worst_reference}"
    );
    assert!(
        worst <= 0.02,
        "a band {worst:.4} lighter beside the silhouette"
    );
}

/// A box on a floor seen at a low angle, AO at half resolution: on the open floor, where
/// the contact shadow fades out, no pixel's AO is farther from the mean of its two
/// neighbours than a twentieth of the shadow's depth. The upsampling's plain depth test
/// split the floor's texels (their depths differ by more than it tolerated) into rows
/// two pixels tall: steps of 0.035 on a shadow 0.45 deep.
#[test]
fn the_contact_shadow_has_no_stair_steps_at_half_resolution() {
    const STEP_FRACTION: f32 = 0.05;
    let _gpu = gpu_lock();
    let mut scene = ReferenceScene::new_within("box", SIZE, |_| false);
    let hits = scene.hit_points();
    let floor = |x: u32, y: u32| hits[index(x, y)].is_some_and(|p| p.y < 1e-3);
    // Floor pixels with floor all around (3 px), so no step is a silhouette's.
    let open: Vec<(u32, u32)> = (3..SIZE.y - 3)
        .flat_map(|y| (3..SIZE.x - 3).map(move |x| (x, y)))
        .filter(|&(x, y)| (x - 3..=x + 3).all(|x| (y - 3..=y + 3).all(|y| floor(x, y))))
        .collect();
    // How far a pixel's AO is from the mean of its two neighbours, across rows or
    // columns: a smooth ramp is near 0, a step between two rows of half-resolution
    // texels is half the step.
    let largest_step = |ao: &[f32]| {
        open.iter()
            .map(|&(x, y)| {
                let here = ao[index(x, y)];
                let across = (here - 0.5 * (ao[index(x - 1, y)] + ao[index(x + 1, y)])).abs();
                let down = (here - 0.5 * (ao[index(x, y - 1)] + ao[index(x, y + 1)])).abs();
                across.max(down)
            })
            .fold(0.0f32, f32::max)
    };
    let half = scene.render_ao(measured(Ssao::high()), false, "artifact_box_high");
    let shadow = 1.0
        - open
            .iter()
            .map(|&(x, y)| half[index(x, y)])
            .fold(1.0f32, f32::min);
    let half_step = largest_step(&half);
    println!(
        "{} open floor pixels, shadow depth {shadow:.3}; largest step {half_step:.4}",
        open.len()
    );
    assert!(shadow > 0.2, "no contact shadow on the floor ({shadow})");
    assert!(
        half_step <= STEP_FRACTION * shadow,
        "steps of {half_step:.4} at half resolution on a shadow {shadow:.3} deep"
    );
}
