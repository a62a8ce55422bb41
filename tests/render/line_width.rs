//! Stage 6's widths with distance: `Outlines::width_falloff` thins lines on far
//! surfaces, between the set width and a least width.

use bevy::{core_pipeline::tonemapping::Tonemapping, prelude::*, render::view::Msaa};
use bevy_npr_ssao::{headless::Frame, prelude::*};

use crate::common::*;

const SIZE: UVec2 = UVec2::new(192, 128);

/// A white unlit plate, `distance` metres in front of the camera and a quarter of that
/// wide, before a grey wall far behind; its right edge is a vertical silhouette.
/// Returns the frame and the pixel of that edge.
fn plate(distance: f32, outlines: Option<Outlines>) -> (Frame, UVec2) {
    let view = View::new(Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0));
    let side = distance * 0.25;
    let scene = move |world: &mut World| {
        let mut materials = world.resource_mut::<Assets<StandardMaterial>>();
        let unlit = |c: Color| StandardMaterial {
            base_color: c,
            unlit: true,
            ..default()
        };
        let white = materials.add(unlit(Color::WHITE));
        let grey = materials.add(unlit(Color::srgb(0.5, 0.5, 0.5)));
        let mut meshes = world.resource_mut::<Assets<Mesh>>();
        let plate = meshes.add(Cuboid::new(side, side, side * 0.01));
        let wall = meshes.add(Cuboid::new(2000.0, 2000.0, 1.0));
        world.spawn((
            Mesh3d(plate),
            MeshMaterial3d(white),
            Transform::from_xyz(0.0, 0.0, -distance),
        ));
        world.spawn((
            Mesh3d(wall),
            MeshMaterial3d(grey),
            Transform::from_xyz(0.0, 0.0, -distance * 4.0),
        ));
    };
    let frame = render_scene(SIZE, view, true, scene, move |camera| {
        camera.insert((Tonemapping::None, Msaa::Off));
        if let Some(outlines) = outlines {
            camera.insert(outlines);
        }
    });
    let edge = view.project(Vec3::new(side * 0.5, 0.0, -distance), SIZE);
    (frame, edge)
}

/// The line's width in pixels across the middle row at `edge`: the darkening of each
/// pixel against the unlined frame, summed.
fn measured_width(plain: &Frame, lined: &Frame, edge: UVec2) -> f32 {
    (edge.x.saturating_sub(16)..(edge.x + 16).min(SIZE.x))
        .map(|x| {
            let unlit = srgb_to_linear(plain.pixel(x, edge.y)[1]);
            let lit = srgb_to_linear(lined.pixel(x, edge.y)[1]);
            (1.0 - lit / unlit.max(1e-3)).clamp(0.0, 1.0)
        })
        .sum()
}

#[test]
fn width_follows_the_falloff_with_distance() {
    let falloff = WidthFalloff {
        full_width_distance: 4.0,
        min_width: 1.0,
    };
    let outlines = |falloff: Option<WidthFalloff>| Outlines {
        silhouette: Some(SilhouetteStyle {
            width: 6.0,
            ..default()
        }),
        ridge: None,
        valley: None,
        width_falloff: falloff,
        ..default()
    };
    for distance in [2.0f32, 8.0, 16.0, 48.0] {
        let (plain, edge) = plate(distance, None);
        let (lined, _) = plate(distance, Some(outlines(Some(falloff))));
        lined
            .save_png(out_path(&format!("line_width_falloff_{distance}")))
            .unwrap();
        let expected = (6.0 * falloff.full_width_distance / distance).clamp(1.0, 6.0);
        let measured = measured_width(&plain, &lined, edge);
        println!("{distance} m: measured {measured:.2} px, expected {expected:.2}");
        assert!(
            (measured - expected).abs() <= 0.5,
            "{distance} m: measured {measured:.2} px, expected {expected:.2}"
        );
        // Without the falloff the same line keeps its 6 px.
        let (fixed, _) = plate(distance, Some(outlines(None)));
        let fixed_width = measured_width(&plain, &fixed, edge);
        assert!(
            (fixed_width - 6.0).abs() <= 0.5,
            "{distance} m without falloff: {fixed_width:.2} px"
        );
    }
}
