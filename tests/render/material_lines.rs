//! Stage 6 per material: a `ToonMaterial` hides its surfaces' lines or draws them in the
//! camera's accent colour (`ToonShading::outline`, written by its prepass into the
//! normal texture's alpha).

use bevy::{
    core_pipeline::tonemapping::{DebandDither, Tonemapping},
    prelude::*,
    render::view::Msaa,
};
use bevy_npr_ssao::{headless::Frame, prelude::*};

use crate::common::*;

const SIZE: UVec2 = UVec2::new(192, 128);
/// The spheres' centres: left and right of the view's middle.
const LEFT: Vec3 = Vec3::new(-1.3, 0.0, 0.0);
const RIGHT: Vec3 = Vec3::new(1.3, 0.0, 0.0);

/// Two identical white spheres against a white clear colour, the left one `Drawn`, the
/// right one marked `right`; the camera has `Outlines` (silhouettes `width` pixels
/// wide, accent pure red) and `camera_extra`.
fn two_spheres(
    right: MaterialOutline,
    width: f32,
    msaa: Msaa,
    camera_extra: impl FnOnce(&mut EntityWorldMut) + Send + Sync + 'static,
) -> Frame {
    let view = View::new(Vec3::new(0.0, 0.0, 6.0), Vec3::ZERO);
    render_scene(
        SIZE,
        view,
        true,
        move |world| {
            let sphere = world
                .resource_mut::<Assets<Mesh>>()
                .add(Sphere::new(1.0).mesh().ico(5).unwrap());
            for (at, outline) in [(LEFT, MaterialOutline::Drawn), (RIGHT, right)] {
                let material = world
                    .resource_mut::<Assets<ToonMaterial>>()
                    .add(ToonMaterial {
                        base: StandardMaterial::from_color(Color::WHITE),
                        // No light: the white floor colour everywhere.
                        extension: ToonShading {
                            outline,
                            shadow_color: Color::WHITE,
                            ..default()
                        },
                    });
                world.spawn((
                    Mesh3d(sphere.clone()),
                    MeshMaterial3d(material),
                    Transform::from_translation(at),
                ));
            }
        },
        move |camera| {
            camera.insert((
                Outlines {
                    silhouette: Some(SilhouetteStyle { width, ..default() }),
                    accent_color: Color::srgb(1.0, 0.0, 0.0),
                    ..default()
                },
                Tonemapping::None,
                DebandDither::Disabled,
                msaa,
                Camera {
                    clear_color: ClearColorConfig::Custom(Color::WHITE),
                    ..default()
                },
            ));
            camera_extra(camera);
        },
    )
}

/// Pixels of `frame` in the left and right halves that `is_line` picks.
fn count_halves(frame: &Frame, is_line: impl Fn([u8; 4]) -> bool) -> (u32, u32) {
    let (mut left, mut right) = (0, 0);
    for y in 0..frame.size.y {
        for x in 0..frame.size.x {
            if is_line(frame.pixel(x, y)) {
                if x < frame.size.x / 2 {
                    left += 1;
                } else {
                    right += 1;
                }
            }
        }
    }
    (left, right)
}

fn dark(p: [u8; 4]) -> bool {
    p[0] < 100 && p[1] < 100 && p[2] < 100
}

fn red(p: [u8; 4]) -> bool {
    p[0] > 200 && p[1] < 60 && p[2] < 60
}

#[test]
fn a_hidden_material_gets_no_silhouette() {
    // The edge flags: red silhouette pixels around the drawn sphere only.
    let edges = two_spheres(MaterialOutline::Hidden, 2.0, Msaa::Off, |camera| {
        camera.insert(NprDebugView::Edges);
    });
    edges
        .save_png(out_path("material_lines_hidden_edges"))
        .unwrap();
    let (left, right) = count_halves(&edges, |p| p[0] > 128 && p[1] < 128);
    // A sphere of radius about 30 px: a ring of about 190 silhouette pixels.
    assert!(left > 120, "the drawn sphere's silhouette: {left} pixels");
    assert_eq!(right, 0, "the hidden sphere's silhouette");
    // And the drawn lines, with MSAA too (the prepass alpha read from sample 0).
    for msaa in [Msaa::Off, Msaa::Sample4] {
        let frame = two_spheres(MaterialOutline::Hidden, 2.0, msaa, |_| {});
        frame
            .save_png(out_path(&format!(
                "material_lines_hidden_{}x",
                msaa.samples()
            )))
            .unwrap();
        let (left, right) = count_halves(&frame, dark);
        assert!(
            left > 100,
            "{msaa:?}: the drawn sphere's line: {left} pixels"
        );
        assert_eq!(right, 0, "{msaa:?}: the hidden sphere's line");
    }
}

#[test]
fn an_accent_material_gets_lines_in_the_accent_colour() {
    // 2 px: the direct line pass; 8 px: the separable one.
    for width in [2.0, 8.0] {
        let frame = two_spheres(MaterialOutline::Accent, width, Msaa::Off, |_| {});
        frame
            .save_png(out_path(&format!("material_lines_accent_{width}")))
            .unwrap();
        let (left_dark, right_dark) = count_halves(&frame, dark);
        let (left_red, right_red) = count_halves(&frame, red);
        assert!(
            right_red as f32 > 50.0 * width,
            "width {width}: the accent sphere's line is red: {right_red} pixels"
        );
        assert_eq!(
            right_dark, 0,
            "width {width}: no black line on the accent sphere"
        );
        assert!(
            left_dark as f32 > 50.0 * width,
            "width {width}: the drawn sphere's line stays black: {left_dark}"
        );
        assert_eq!(left_red, 0, "width {width}: no accent on the drawn sphere");
    }
}
