//! Stage 5: the toon material's bands, shadows and L* texture quantisation.

use bevy::{
    core_pipeline::tonemapping::{DebandDither, Tonemapping},
    prelude::*,
    render::view::Msaa,
};
use bevy_npr_ssao::{headless::Frame, prelude::*};

use crate::common::*;

const SIZE: UVec2 = UVec2::new(160, 160);

fn toon(world: &mut World, colour: Color, shading: ToonShading) -> MeshMaterial3d<ToonMaterial> {
    MeshMaterial3d(world.resource_mut::<Assets<ToonMaterial>>().add(ToonMaterial {
        base: StandardMaterial::from_color(colour),
        extension: shading,
    }))
}

/// A white toon sphere lit by one directional light from the upper left, seen head on,
/// without tonemapping (so levels map straight to bytes).
fn lit_sphere(shading: ToonShading) -> Frame {
    let view = View::new(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO);
    render_scene(
        SIZE,
        view,
        true,
        move |world| {
            let sphere = world.resource_mut::<Assets<Mesh>>().add(Sphere::new(1.2).mesh().ico(6).unwrap());
            let material = toon(world, Color::WHITE, shading);
            world.spawn((Mesh3d(sphere), material));
            world.spawn((
                DirectionalLight { illuminance: 2_000.0, ..default() },
                Transform::from_xyz(-1.0, 1.0, 1.0).looking_at(Vec3::ZERO, Vec3::Y),
            ));
        },
        |camera| {
            camera.insert((Tonemapping::None, DebandDither::Disabled, Msaa::Off, Camera { clear_color: ClearColorConfig::Custom(Color::srgb(1.0, 0.0, 1.0)), ..default() }));
        },
    )
}

/// Distinct grey levels covering at least 1 % of the sphere (band edges are
/// anti-aliased, so a few pixels take values between levels).
fn levels(frame: &Frame) -> Vec<u8> {
    let mut histogram = [0u32; 256];
    let mut total = 0;
    for p in frame.rgba.chunks_exact(4) {
        if p[0] == 255 && p[1] == 0 && p[2] == 255 {
            continue; // background
        }
        histogram[p[1] as usize] += 1;
        total += 1;
    }
    let frequent: Vec<u8> = (0..=255u8).filter(|&g| histogram[g as usize] * 100 >= total).collect();
    // Neighbouring bytes are one level (rounding of the same value across pixels).
    let mut merged: Vec<u8> = Vec::new();
    for g in frequent {
        if merged.last().is_none_or(|&last| g > last + 2) {
            merged.push(g);
        }
    }
    merged
}

#[test]
fn lit_sphere_shows_one_level_per_band() {
    for bands in [1, 3, 8] {
        let frame = lit_sphere(ToonShading { bands, ..default() });
        frame.save_png(out_path(&format!("toon_sphere_{bands}_bands"))).unwrap();
        let found = levels(&frame);
        // The lit bands plus the unlit floor (the sphere's far side is in view).
        assert_eq!(found.len() as u32, bands + 1, "{bands} bands: levels {found:?}");
    }
}
