//! The paper's texture figure: a colour gradient (left), thresholded per RGB channel
//! (middle: colours collapse to a few primaries), and thresholded on L* of L*a*b* by
//! `ToonMaterial` (right: the hues survive, only lightness is banded).
//!
//! ```sh
//! cargo run --example texture_bands -- --screenshot bands.png --size 960x320
//! ```

#[path = "common/chart.rs"]
mod chart;
#[path = "common/mod.rs"]
mod common;

use bevy::prelude::*;
use bevy_npr_ssao::prelude::*;
use chart::hue_lightness_chart;
use clap::Parser;
use common::{CameraTarget, SceneOptions};

/// Levels of both thresholdings.
const LEVELS: u32 = 4;

/// A gradient thresholded per RGB channel beside thresholded on L*.
#[derive(Parser, Debug)]
struct Args {
    #[command(flatten)]
    scene: SceneOptions,
}

fn main() {
    let args = Args::parse();
    common::run("texture_bands", &args.scene, build_scene, || {});
}

fn build_scene(world: &mut World, target: CameraTarget) {
    let chart = hue_lightness_chart(128);
    // The RGB thresholding the paper argues against: each channel on its own.
    let mut rgb_banded = chart.clone();
    if let Some(data) = rgb_banded.data.as_mut() {
        for (i, value) in data.iter_mut().enumerate() {
            if i % 4 != 3 {
                let band = (*value as f32 / 256.0 * LEVELS as f32).floor();
                *value = ((band + 0.5) / LEVELS as f32 * 255.0).round() as u8;
            }
        }
    }
    let mut images = world.resource_mut::<Assets<Image>>();
    let chart = images.add(chart);
    let rgb_banded = images.add(rgb_banded);
    let quad = world
        .resource_mut::<Assets<Mesh>>()
        .add(Rectangle::new(1.9, 1.9));

    let unlit = |texture: Handle<Image>| StandardMaterial {
        base_color_texture: Some(texture),
        unlit: true,
        ..default()
    };
    let mut standard = world.resource_mut::<Assets<StandardMaterial>>();
    let original = standard.add(unlit(chart.clone()));
    let rgb = standard.add(unlit(rgb_banded));
    // No light reaches it and the shadow colour is white: the output is the L*-banded
    // texture itself.
    let lab = world
        .resource_mut::<Assets<ToonMaterial>>()
        .add(ToonMaterial {
            base: StandardMaterial {
                base_color_texture: Some(chart),
                ..default()
            },
            extension: ToonShading {
                texture_levels: Some(LEVELS),
                shadow_color: Color::WHITE,
                ..default()
            },
        });
    world.spawn((
        Mesh3d(quad.clone()),
        MeshMaterial3d(original),
        Transform::from_xyz(-2.0, 0.0, 0.0),
    ));
    world.spawn((
        Mesh3d(quad.clone()),
        MeshMaterial3d(rgb),
        Transform::from_xyz(0.0, 0.0, 0.0),
    ));
    world.spawn((
        Mesh3d(quad),
        MeshMaterial3d(lab),
        Transform::from_xyz(2.0, 0.0, 0.0),
    ));
    world.spawn((
        Camera3d::default(),
        Projection::Orthographic(OrthographicProjection {
            scaling_mode: bevy::camera::ScalingMode::FixedVertical {
                viewport_height: 2.0,
            },
            ..OrthographicProjection::default_3d()
        }),
        bevy::core_pipeline::tonemapping::Tonemapping::None,
        Transform::from_xyz(0.0, 0.0, 5.0).looking_at(Vec3::ZERO, Vec3::Y),
        target.bundle(),
    ));
}
