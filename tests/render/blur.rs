//! Stage 4: the blur removes noise without moving silhouettes.

use bevy::prelude::*;
use bevy_npr_ssao::{headless::Frame, prelude::*};

use crate::common::*;

const SIZE: UVec2 = UVec2::new(160, 128);

/// Variance of the AO's pixel-to-pixel noise in a window: half the mean squared
/// difference of horizontal and vertical neighbours. Unlike the plain variance it
/// ignores the smooth fall of AO towards the box, which the blur must keep.
fn noise_variance(frame: &Frame, center: UVec2, radius: u32) -> f32 {
    let mut sum = 0.0;
    let mut count = 0;
    for y in center.y - radius..=center.y + radius {
        for x in center.x - radius..=center.x + radius {
            let a = frame.value(x, y);
            for (dx, dy) in [(1, 0), (0, 1)] {
                let d = frame.value(x + dx, y + dy) - a;
                sum += 0.5 * d * d;
                count += 1;
            }
        }
    }
    sum / count as f32
}

#[test]
fn blur_lowers_variance_on_the_floor() {
    let view = View::new(Vec3::new(2.2, 1.8, 2.2), Vec3::new(0.0, 0.3, 0.0));
    // Few samples: the raw AO near the box is visibly noisy.
    let ssao = Ssao {
        // The hemisphere estimator at full resolution: what this test is about.
        method: AoMethod::hemisphere(8),
        resolution: AoResolution::Full,
        ..Ssao::high()
    };
    let raw = render_ao(SIZE, view, 1.0, true, ssao, NprDebugView::RawAo);
    raw.save_png(out_path("blur_raw")).unwrap();
    // The floor in front of the box, inside the AO radius of it.
    let region = view.project(Vec3::new(0.7, 0.0, 0.0), SIZE);
    let raw_variance = noise_variance(&raw, region, 3);
    let raw_mean = mean_variance(&window(&raw, region, 3)).0;
    println!("raw: noise variance {raw_variance}, mean {raw_mean}");
    // Eight samples leave a visible pattern: a standard deviation of over 0.03 from
    // pixel to pixel (measured 0.1); and the floor there is occluded.
    assert!(
        raw_variance > 1e-3,
        "raw AO shows the noise pattern: {raw_variance}"
    );
    assert!(
        raw_mean < 0.9,
        "the floor beside the box is occluded: {raw_mean}"
    );
    for blur in [AoBlur::Box, AoBlur::bilateral()] {
        let blurred = render_ao(
            SIZE,
            view,
            1.0,
            true,
            Ssao { blur, ..ssao },
            NprDebugView::BlurredAo,
        );
        blurred
            .save_png(out_path(
                &format!("blur_{blur:?}").replace([' ', '{', '}', ':', ','], ""),
            ))
            .unwrap();
        let variance = noise_variance(&blurred, region, 3);
        let mean = mean_variance(&window(&blurred, region, 3)).0;
        println!("{blur:?}: noise variance {variance} vs raw {raw_variance}, mean {mean}");
        assert!(
            variance < 0.5 * raw_variance,
            "{blur:?}: variance {variance} vs raw {raw_variance}"
        );
        // The blur moves the noise, not the AO: the mean stays within 0.06 of the raw
        // one (measured 0.04 for the box, whose 4x4 window reaches 2 px nearer the box).
        assert!(
            (mean - raw_mean).abs() < 0.06,
            "{blur:?}: mean {mean} vs raw {raw_mean}"
        );
    }
}

/// Column where a row-averaged AO profile crosses half-way between its value 4 px
/// left and 4 px right of `edge`.
fn edge_column(frame: &Frame, rows: std::ops::Range<u32>, edge: u32) -> f32 {
    let profile: Vec<f32> = (0..frame.size.x)
        .map(|x| rows.clone().map(|y| frame.value(x, y)).sum::<f32>() / rows.len() as f32)
        .collect();
    let (left, right) = (profile[edge as usize - 4], profile[edge as usize + 4]);
    assert!(
        (left - right).abs() > 0.1,
        "the AO steps at the silhouette: {left} .. {right}"
    );
    let half = 0.5 * (left + right);
    for x in edge - 4..edge + 4 {
        let (a, b) = (profile[x as usize], profile[x as usize + 1]);
        if (a - half) * (b - half) <= 0.0 && a != b {
            return x as f32 + (half - a) / (b - a);
        }
    }
    panic!("no AO edge near column {edge}: {left} .. {right}");
}

#[test]
fn bilateral_blur_keeps_the_silhouette_edge() {
    // A box 0.07 in front of a wall, seen head on: the wall around the box's silhouette
    // is darkened, the box's front face is not.
    let view = View::new(Vec3::new(0.0, 0.5, 3.0), Vec3::new(0.0, 0.5, 0.0));
    let scene = |world: &mut World| {
        spawn_box_on_plane(world, 1.0, true);
        let wall = world
            .resource_mut::<Assets<Mesh>>()
            .add(Cuboid::new(10.0, 4.0, 0.1));
        let material = world
            .resource_mut::<Assets<StandardMaterial>>()
            .add(StandardMaterial::default());
        world.spawn((
            Mesh3d(wall),
            MeshMaterial3d(material),
            Transform::from_xyz(0.0, 2.0, -0.62),
        ));
    };
    let render = |blur, mode| {
        render_scene(SIZE, view, true, scene, |c| {
            // A strong intensity makes the halo on the wall contrast with the box face.
            c.insert((
                Ssao {
                    blur,
                    intensity: 4.0,
                    // Full resolution: the blur's own edge, not the upsampling's. The
                    // hemisphere: it darkens the wall around the box (the box's back
                    // is 7 cm from it), which the horizon method, seeing only the box's
                    // front 1.07 m away, does not.
                    resolution: AoResolution::Full,
                    method: AoMethod::hemisphere(32),
                    ..Ssao::high()
                },
                mode,
            ));
        })
    };
    let raw = render(AoBlur::None, NprDebugView::RawAo);
    let blurred = render(AoBlur::bilateral(), NprDebugView::BlurredAo);
    raw.save_png(out_path("silhouette_raw")).unwrap();
    blurred.save_png(out_path("silhouette_bilateral")).unwrap();
    // The box's right silhouette, at mid-height of the box.
    let edge = view.project(Vec3::new(0.5, 0.5, 0.5), SIZE);
    let rows = edge.y - 8..edge.y + 8;
    let raw_edge = edge_column(&raw, rows.clone(), edge.x);
    let blurred_edge = edge_column(&blurred, rows.clone(), edge.x);
    let box_edge = edge_column(
        &render(AoBlur::Box, NprDebugView::BlurredAo),
        rows.clone(),
        edge.x,
    );
    println!("AO edge: raw {raw_edge:.2}, bilateral {blurred_edge:.2}, box {box_edge:.2}");
    assert!(
        (raw_edge - blurred_edge).abs() <= 1.0,
        "edge moved from {raw_edge} to {blurred_edge}"
    );
    // The box blur's documented bound: it bleeds across a silhouette by up to 2 pixels.
    assert!(
        (raw_edge - box_edge).abs() <= 2.0,
        "box blur moved the edge from {raw_edge} to {box_edge}"
    );
}
