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
    ring_in(frame, centre, UVec2::ZERO, frame.size, wanted)
}

/// [`ring_of`] for a camera drawing into the viewport at `offset` of `size` pixels.
fn ring_in(
    frame: &Frame,
    centre: Vec3,
    offset: UVec2,
    size: UVec2,
    wanted: fn([u8; 4]) -> bool,
) -> (usize, f32, f32) {
    let at = |p: Vec3| (view().project(p, size) + offset).as_vec2();
    let middle = at(centre) + 0.5;
    let edge = at(centre + Vec3::Y * RADIUS);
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
        // Outside the disk (one pixel of slack for the projected radius, half a pixel
        // more under MSAA, whose resolved edge pixels blend the sphere in) and no wider
        // than its width and the anti-aliased pixel beyond.
        assert!(
            inside > -2.5,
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
    for msaa in [Msaa::Off, Msaa::Sample4] {
        let frame = two_spheres(
            EntityOutline::x_ray(GREEN),
            EntityOutline::line(GREEN),
            true,
            |camera| {
                camera.insert(msaa);
            },
        );
        frame
            .save_png(out_path(&format!("entity_lines_x_ray_{}", msaa.samples())))
            .unwrap();
        let (x_ray, ..) = ring(&frame, LEFT);
        let (hidden, ..) = ring(&frame, RIGHT);
        println!(
            "MSAA {}, behind a wall: x-ray {x_ray} green pixels, not x-ray {hidden}",
            msaa.samples()
        );
        assert!(x_ray > 150, "the x-ray line: {x_ray} pixels");
        assert_eq!(
            hidden, 0,
            "a line that is not x-ray showed through the wall"
        );
    }
}

/// A marked sphere that is hidden, or on a render layer the camera does not see, gets
/// no line.
#[test]
fn hidden_entities_and_other_layers_get_no_line() {
    // The control: both spheres seen, both lined.
    let seen = two_spheres(
        (EntityOutline::line(GREEN), Visibility::Visible),
        (EntityOutline::line(GREEN), RenderLayers::layer(0)),
        false,
        |_| {},
    );
    let (left, ..) = ring(&seen, LEFT);
    let (right, ..) = ring(&seen, RIGHT);
    assert!(
        left > 150 && right > 150,
        "both seen: {left} and {right} pixels"
    );
    let unseen = two_spheres(
        (EntityOutline::line(GREEN), Visibility::Hidden),
        (EntityOutline::line(GREEN), RenderLayers::layer(1)),
        false,
        |_| {},
    );
    let (left, ..) = ring(&unseen, LEFT);
    let (right, ..) = ring(&unseen, RIGHT);
    assert_eq!(
        (left, right),
        (0, 0),
        "lines of entities the camera does not see"
    );
}

fn is_blue(p: [u8; 4]) -> bool {
    p[2] > 200 && p[0] < 60 && p[1] < 60
}

/// Two styles in one frame, each round its own sphere: a green line on the left, a
/// blue one on the right; with the camera drawing into a viewport offset in its target
/// (the mask is the target's size, the passes draw at the viewport's place). An
/// `EntityOutline` on a node without a mesh lines the meshes under it.
#[test]
fn two_styles_in_a_viewport_and_a_marked_parent() {
    let offset = UVec2::new(24, 16);
    let size = UVec2::new(96, 72);
    let frame = render_scene(
        SIZE,
        view(),
        true,
        |world| {
            let sphere = world
                .resource_mut::<Assets<Mesh>>()
                .add(Sphere::new(RADIUS).mesh().ico(5).unwrap());
            let grey = world
                .resource_mut::<Assets<StandardMaterial>>()
                .add(StandardMaterial::from_color(Color::srgb(0.5, 0.5, 0.5)));
            world.spawn((
                Mesh3d(sphere.clone()),
                MeshMaterial3d(grey.clone()),
                Transform::from_translation(LEFT),
                EntityOutline::line(GREEN),
            ));
            // The right sphere is the child of a marked node without a mesh.
            let node = world
                .spawn((
                    Transform::from_translation(RIGHT),
                    Visibility::default(),
                    EntityOutline::line(Color::srgb(0.0, 0.0, 1.0)),
                ))
                .id();
            world.spawn((Mesh3d(sphere), MeshMaterial3d(grey), ChildOf(node)));
            world.spawn((
                DirectionalLight::default(),
                Transform::from_xyz(1.0, 2.0, 3.0).looking_at(Vec3::ZERO, Vec3::Y),
            ));
        },
        |camera| {
            test_camera(camera);
            camera.insert((
                AmbientLight {
                    brightness: 3_000.0,
                    ..default()
                },
                camera_in_viewport(offset, size),
            ));
        },
    );
    frame
        .save_png(out_path("entity_lines_two_styles_viewport"))
        .unwrap();
    let (left_green, outside, inside) = ring_in(&frame, LEFT, offset, size, is_green);
    let (left_blue, ..) = ring_in(&frame, LEFT, offset, size, is_blue);
    let (right_blue, ..) = ring_in(&frame, RIGHT, offset, size, is_blue);
    let (right_green, ..) = ring_in(&frame, RIGHT, offset, size, is_green);
    println!(
        "viewport: left {left_green} green ({inside:.1}..{outside:.1} px) / {left_blue} blue, \
         right {right_blue} blue / {right_green} green"
    );
    // Rings of about 2 pi r w = 230 pixels at this viewport's scale.
    assert!(
        left_green > 120 && right_blue > 120,
        "{left_green} and {right_blue}"
    );
    assert_eq!(
        (left_blue, right_green),
        (0, 0),
        "each line in its own style"
    );
    assert!(
        inside > -1.5 && outside < 4.5,
        "the ring sits at the sphere's edge"
    );
}

/// `EntityOutline::Hidden` takes the camera's `Outlines` off one entity: of two
/// identical spheres only the other gets its black silhouette.
#[test]
fn a_hidden_entity_gets_none_of_the_cameras_lines() {
    for msaa in [Msaa::Off, Msaa::Sample4] {
        let frame = two_spheres(EntityOutline::Hidden, (), false, |camera| {
            camera.insert((Outlines::default(), msaa));
        });
        frame
            .save_png(out_path(&format!("entity_lines_hidden_{}", msaa.samples())))
            .unwrap();
        let (hidden, ..) = ring_of(&frame, LEFT, is_black);
        let (drawn, ..) = ring_of(&frame, RIGHT, is_black);
        println!(
            "MSAA {}, camera lines: hidden entity {hidden} black pixels, the other {drawn}",
            msaa.samples()
        );
        // The silhouette of a sphere of about 15 px radius: 2 pi r, about 100 pixels.
        assert!(
            drawn > 80,
            "the unmarked sphere's silhouette: {drawn} pixels"
        );
        assert_eq!(hidden, 0, "the hidden sphere kept the camera's lines");
    }
}

/// An entity's line composes with the camera's `Outlines`: the marked sphere keeps its
/// black silhouette and gets its green line outside it.
#[test]
fn an_entity_line_composes_with_the_cameras_outlines() {
    let frame = two_spheres(EntityOutline::line(GREEN), (), false, |camera| {
        camera.insert(Outlines::default());
    });
    frame
        .save_png(out_path("entity_lines_with_outlines"))
        .unwrap();
    let (black, ..) = ring_of(&frame, LEFT, is_black);
    let (green, ..) = ring_of(&frame, LEFT, is_green);
    println!("with Outlines: the marked sphere has {black} black and {green} green pixels");
    // As in the tests above: about 100 pixels of silhouette, over 150 of 3 px line.
    assert!(black > 80 && green > 150, "{black} black, {green} green");
}
