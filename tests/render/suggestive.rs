//! The fourth line class, suggestive contours (`Outlines::suggestive`): lines where
//! `n . v` has a minimum on a smooth surface. A torus seen nearly edge-on has them where
//! its inner contour fades out; a plane has none.

use bevy::{prelude::*, render::view::Msaa};
use bevy_npr_ssao::{headless::Frame, prelude::*};

use crate::common::*;
use crate::toon::test_camera;

const SIZE: UVec2 = UVec2::new(256, 192);

/// Only suggestive contours, in pure red (when `suggestive` is true; else no line at
/// all).
fn red_suggestive_only(suggestive: bool) -> Outlines {
    Outlines {
        silhouette: None,
        ridge: None,
        valley: None,
        suggestive: suggestive.then_some(SuggestiveStyle {
            color: Color::srgb(1.0, 0.0, 0.0),
            width: 2.0,
            ..default()
        }),
        ..default()
    }
}

fn grey_material(world: &mut World) -> MeshMaterial3d<StandardMaterial> {
    MeshMaterial3d(
        world
            .resource_mut::<Assets<StandardMaterial>>()
            .add(StandardMaterial {
                base_color: Color::srgb(0.6, 0.6, 0.6),
                perceptual_roughness: 1.0,
                ..default()
            }),
    )
}

fn light(world: &mut World) {
    world.spawn((
        DirectionalLight {
            illuminance: 3_000.0,
            ..default()
        },
        Transform::from_xyz(1.0, 3.0, 2.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
}

/// A smooth torus lying flat, seen from a little above its plane.
fn torus(outlines: Outlines, msaa: Msaa) -> Frame {
    torus_with(outlines, msaa, ())
}

/// [`torus`] with `extra` on the torus.
fn torus_with(outlines: Outlines, msaa: Msaa, extra: impl Bundle) -> Frame {
    let view = View::new(Vec3::new(0.0, 1.3, 4.6), Vec3::ZERO);
    render_scene(
        SIZE,
        view,
        true,
        |world| {
            let mesh = world.resource_mut::<Assets<Mesh>>().add(
                Torus::new(1.0, 2.0)
                    .mesh()
                    .minor_resolution(96)
                    .major_resolution(192),
            );
            let material = grey_material(world);
            world.spawn((Mesh3d(mesh), material, extra));
            light(world);
        },
        move |camera| {
            test_camera(camera);
            camera.insert((outlines, msaa));
        },
    )
}

/// A flat floor seen at a grazing angle (in perspective, towards the horizon, or
/// orthographic), or a sphere (curved the same way everywhere: no suggestive contours
/// either).
fn plane_or_sphere(outlines: Outlines, sphere: bool, orthographic: bool) -> Frame {
    let mut view = View::new(Vec3::new(0.0, 1.0, 4.0), Vec3::new(0.0, 0.0, -4.0));
    if orthographic {
        view.orthographic = Some(6.0);
    }
    render_scene(
        SIZE,
        view,
        true,
        move |world| {
            let mesh = world.resource_mut::<Assets<Mesh>>().add(if sphere {
                Sphere::new(1.0).mesh().ico(6).unwrap()
            } else {
                Plane3d::default().mesh().size(40.0, 40.0).build()
            });
            let material = grey_material(world);
            world.spawn((Mesh3d(mesh), material));
            light(world);
        },
        move |camera| {
            test_camera(camera);
            camera.insert(outlines);
        },
    )
}

/// Pixels that are clearly the red line colour (the grey surface has r = g = b).
fn red_pixels(frame: &Frame) -> usize {
    let mut count = 0;
    for y in 0..frame.size.y {
        for x in 0..frame.size.x {
            let [r, g, b, _] = frame.pixel(x, y);
            if r as i32 > g as i32 + 60 && g.abs_diff(b) < 20 {
                count += 1;
            }
        }
    }
    count
}

#[test]
fn a_torus_gets_suggestive_contours_and_a_plane_none() {
    for (msaa, name) in [(Msaa::Off, "off"), (Msaa::Sample4, "msaa4")] {
        let with = torus(red_suggestive_only(true), msaa);
        with.save_png(out_path(&format!("suggestive_torus_{name}")))
            .unwrap();
        let without = torus(red_suggestive_only(false), msaa);
        let (on, off) = (red_pixels(&with), red_pixels(&without));
        println!("{name}: torus red pixels with suggestive contours {on}, without {off}");
        assert_eq!(off, 0, "{name}: red without suggestive contours");
        // Short strokes where the inner contour fades out, not every silhouette (the
        // same-surface test off drew 1543).
        assert!(
            (40..400).contains(&on),
            "{name}: {on} suggestive-contour pixels"
        );
    }
    for (sphere, orthographic, name) in [
        (false, false, "plane"),
        (false, true, "orthographic_plane"),
        (true, false, "sphere"),
    ] {
        let mut outlines = red_suggestive_only(true);
        if orthographic {
            // There n.v is the same everywhere on a plane: no dip even at the least
            // setting.
            outlines.suggestive.as_mut().unwrap().min_dip = 0.0;
        }
        let frame = plane_or_sphere(outlines, sphere, orthographic);
        frame
            .save_png(out_path(&format!("suggestive_{name}")))
            .unwrap();
        let found = red_pixels(&frame);
        println!("{name}: {found}");
        assert_eq!(found, 0, "suggestive contours on a {name}");
    }
}

/// `EntityOutline::Hidden` takes the suggestive contours off its entity too (the flag
/// pass reads the entity mask as the edge pass does).
#[test]
fn a_hidden_entity_gets_no_suggestive_contours() {
    let frame = torus_with(red_suggestive_only(true), Msaa::Off, EntityOutline::Hidden);
    let found = red_pixels(&frame);
    println!("hidden torus: {found} suggestive-contour pixels");
    assert_eq!(found, 0, "a hidden entity kept its suggestive contours");
}
