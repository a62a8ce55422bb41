//! Lines per entity (`EntityOutline`): on any material, only on the marked entity, drawn
//! through walls when x-ray, hiding the camera's lines when `Hidden`, and respecting
//! `Visibility` and `RenderLayers`.

use bevy::{camera::visibility::RenderLayers, prelude::*, render::view::Msaa};
use bevy_npr_ssao::{headless::Frame, prelude::*};

use crate::common::*;
use crate::toon::test_camera;

const SIZE: UVec2 = UVec2::new(128, 96);
const LEFT: Vec3 = Vec3::new(-1.2, 0.0, 0.0);
const RIGHT: Vec3 = Vec3::new(1.2, 0.0, 0.0);
const RADIUS: f32 = 0.8;
const GREEN: Color = Color::srgb(0.0, 1.0, 0.0);

fn view() -> View {
    View::new(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO)
}

/// Two identical grey StandardMaterial spheres, left and right of the centre; `left`
/// and `right` are inserted on them. `wall`: a grey wall in front of both.
fn two_spheres(
    left: impl Bundle,
    right: impl Bundle,
    wall: bool,
    camera_extra: impl FnOnce(&mut EntityWorldMut),
) -> Frame {
    render_scene(
        SIZE,
        view(),
        true,
        move |world| {
            let sphere = world
                .resource_mut::<Assets<Mesh>>()
                .add(Sphere::new(RADIUS).mesh().ico(5).unwrap());
            let grey = world
                .resource_mut::<Assets<StandardMaterial>>()
                .add(StandardMaterial::from_color(Color::srgb(0.5, 0.5, 0.5)));
            let mut spawn = |at: Vec3, extra: Box<dyn FnOnce(&mut EntityWorldMut)>| {
                let mut entity = world.spawn((
                    Mesh3d(sphere.clone()),
                    MeshMaterial3d(grey.clone()),
                    Transform::from_translation(at),
                ));
                extra(&mut entity);
            };
            spawn(
                LEFT,
                Box::new(|e| {
                    e.insert(left);
                }),
            );
            spawn(
                RIGHT,
                Box::new(|e| {
                    e.insert(right);
                }),
            );
            if wall {
                let wall = world
                    .resource_mut::<Assets<Mesh>>()
                    .add(Cuboid::new(6.0, 3.0, 0.1));
                world.spawn((
                    Mesh3d(wall),
                    MeshMaterial3d(grey.clone()),
                    Transform::from_xyz(0.0, 0.0, 1.5),
                ));
            }
            world.spawn((
                DirectionalLight::default(),
                Transform::from_xyz(1.0, 2.0, 3.0).looking_at(Vec3::ZERO, Vec3::Y),
            ));
        },
        move |camera| {
            test_camera(camera);
            // Bright ambient: no surface is near black but the lines.
            camera.insert(AmbientLight {
                brightness: 3_000.0,
                ..default()
            });
            camera_extra(camera);
        },
    )
}

fn is_green(p: [u8; 4]) -> bool {
    p[1] > 200 && p[0] < 60 && p[2] < 60
}

fn is_black(p: [u8; 4]) -> bool {
    p[..3].iter().all(|&c| c < 40)
}

/// Green pixels around the sphere at `centre`, and how far (in pixels) the farthest of
/// them lies outside its disk, and the nearest inside it.
fn ring(frame: &Frame, centre: Vec3) -> (usize, f32, f32) {
    ring_of(frame, centre, is_green)
}

/// [`ring`] of the pixels `wanted` picks.
fn ring_of(frame: &Frame, centre: Vec3, wanted: fn([u8; 4]) -> bool) -> (usize, f32, f32) {
    let middle = view().project(centre, frame.size).as_vec2() + 0.5;
    let edge = view()
        .project(centre + Vec3::Y * RADIUS, frame.size)
        .as_vec2();
    let radius = (middle.y - edge.y).abs();
    let (mut count, mut outside, mut inside) = (0, 0.0f32, f32::MAX);
    for y in 0..frame.size.y {
        for x in 0..frame.size.x {
            let distance = (Vec2::new(x as f32, y as f32) + 0.5).distance(middle);
            if distance > radius * 1.6 || !wanted(frame.pixel(x, y)) {
                continue;
            }
            count += 1;
            outside = outside.max(distance - radius);
            inside = inside.min(distance - radius);
        }
    }
    (count, outside, inside)
}

/// Of two identical spheres only the marked one gets a line, in its colour, outside
/// its disk and about its width wide; the camera has no `Outlines` at all.
#[test]
fn only_the_marked_sphere_gets_its_line() {
    for msaa in [Msaa::Off, Msaa::Sample4] {
        let frame = two_spheres(EntityOutline::line(GREEN), (), false, |camera| {
            camera.insert(msaa);
        });
        frame
            .save_png(out_path(&format!("entity_lines_marked_{}", msaa.samples())))
            .unwrap();
        let (marked, outside, inside) = ring(&frame, LEFT);
        let (unmarked, ..) = ring(&frame, RIGHT);
        println!(
            "MSAA {}: marked {marked} green pixels ({inside:.1}..{outside:.1} px from the \
             disk), unmarked {unmarked}",
            msaa.samples()
        );
        assert_eq!(unmarked, 0, "the unmarked sphere got a line");
        // A 3 px ring round a disk of about 15 px radius: 2 pi r w is about 280.
        assert!(marked > 150, "the marked sphere's line: {marked} pixels");
        // Outside the disk (one pixel of slack for the projected radius) and no wider
        // than its width and the anti-aliased pixel beyond.
        assert!(
            inside > -1.5,
            "the line reaches {inside:.1} px into the sphere"
        );
        assert!(outside < 3.0 + 1.5, "the line reaches {outside:.1} px out");
        // Ours (Bevy names the plugins WebGL2-class limits switch off).
        let warnings: Vec<String> = take_warnings()
            .into_iter()
            .filter(|w| w.contains("bevy_npr_ssao") || w.starts_with("ERROR"))
            .collect();
        assert!(warnings.is_empty(), "{warnings:#?}");
    }
}

/// Behind a wall, an x-ray sphere's line shows on the wall; a marked sphere that is not
/// x-ray shows none, nor does an unmarked one.
#[test]
fn an_x_ray_line_shows_through_a_wall() {
    let frame = two_spheres(
        EntityOutline::x_ray(GREEN),
        EntityOutline::line(GREEN),
        true,
        |_| {},
    );
    frame.save_png(out_path("entity_lines_x_ray")).unwrap();
    let (x_ray, ..) = ring(&frame, LEFT);
    let (hidden, ..) = ring(&frame, RIGHT);
    println!("behind a wall: x-ray {x_ray} green pixels, not x-ray {hidden}");
    assert!(x_ray > 150, "the x-ray line: {x_ray} pixels");
    assert_eq!(
        hidden, 0,
        "a line that is not x-ray showed through the wall"
    );
}

/// A marked sphere that is hidden, or on a render layer the camera does not see, gets
/// no line.
#[test]
fn hidden_entities_and_other_layers_get_no_line() {
    let frame = two_spheres(
        (EntityOutline::line(GREEN), Visibility::Hidden),
        (EntityOutline::line(GREEN), RenderLayers::layer(1)),
        false,
        |_| {},
    );
    let (left, ..) = ring(&frame, LEFT);
    let (right, ..) = ring(&frame, RIGHT);
    assert_eq!(
        (left, right),
        (0, 0),
        "lines of entities the camera does not see"
    );
}

/// `EntityOutline::Hidden` takes the camera's `Outlines` off one entity: of two
/// identical spheres only the other gets its black silhouette.
#[test]
fn a_hidden_entity_gets_none_of_the_cameras_lines() {
    let frame = two_spheres(EntityOutline::Hidden, (), false, |camera| {
        camera.insert(Outlines::default());
    });
    frame.save_png(out_path("entity_lines_hidden")).unwrap();
    let (hidden, ..) = ring_of(&frame, LEFT, is_black);
    let (drawn, ..) = ring_of(&frame, RIGHT, is_black);
    println!("camera lines: hidden entity {hidden} black pixels, the other {drawn}");
    assert!(
        drawn > 100,
        "the unmarked sphere's silhouette: {drawn} pixels"
    );
    assert_eq!(hidden, 0, "the hidden sphere kept the camera's lines");
}
