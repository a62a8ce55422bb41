//! Who multiplies the AO in under `AoApply::Multiply`: a camera that sees only toon
//! meshes has its toon materials do it (no composite pass), with the composite's image;
//! a mesh of another material in view brings the composite back, frame by frame. The
//! oracle is the composite itself, drawn when a `StandardMaterial` ball is in view.

use bevy::{camera::Hdr, prelude::*};
use bevy_npr_ssao::{
    headless::{Frame, HeadlessRenderer},
    prelude::*,
};

use crate::ao_apply::{
    HALF_SIZE, SIZE, SUNLIT_CREASE, VIEWPORT_AT, VIEWPORT_SIZE, bytes_at, composite_runs,
    crease_renderer, crease_view, material_ao_size, render_creases, render_or_panic,
};
use crate::common::*;

/// Where the `StandardMaterial` ball that makes a camera run the composite rests: on
/// the crease scene's floor, far from the box (its own AO does not reach the creases).
const BALL: Vec3 = Vec3::new(0.6, 0.2, 2.2);

fn spawn_ball(world: &mut World) {
    let mesh = world
        .resource_mut::<Assets<Mesh>>()
        .add(Sphere::new(0.2).mesh().ico(3).unwrap());
    let material = world
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial::from_color(Color::srgb(0.9, 0.3, 0.2)));
    world.spawn((
        Mesh3d(mesh),
        MeshMaterial3d(material),
        Transform::from_translation(BALL),
    ));
}

/// The crease scene's camera under `Multiply` towards `tint`, with the default
/// tonemapping, and `camera_extra`.
fn multiplied_camera(
    tint: Color,
    camera_extra: impl FnOnce(&mut EntityWorldMut),
) -> impl FnOnce(&mut EntityWorldMut) {
    move |camera| {
        camera.insert((
            Ssao { tint, ..default() },
            Camera {
                clear_color: ClearColorConfig::Custom(Color::srgb(1.0, 0.0, 1.0)),
                ..default()
            },
        ));
        camera_extra(camera);
    }
}

/// Renders, and asserts that the composite ran exactly when the ball is in view
/// (`ball`); `step` names the frame in the message.
fn render_with_composite_iff(renderer: &mut HeadlessRenderer, ball: bool, step: &str) -> Frame {
    let frame = render_or_panic(renderer);
    assert_eq!(
        composite_runs(renderer),
        ball,
        "{step}: the composite runs only with the ball in view"
    );
    frame
}

/// The crease scene under `Multiply` (towards `tint`), seen by a camera with
/// `camera_extra`; with `ball`, a small `StandardMaterial` ball beside the box, so that
/// the camera runs the composite over every pixel instead of having its toon materials
/// multiply the AO in (asserted by its time span).
fn multiplied_creases(
    ball: bool,
    floats: bool,
    tint: Color,
    camera_extra: impl FnOnce(&mut EntityWorldMut),
) -> Frame {
    let _gpu = gpu_lock();
    let scene = move |world: &mut World| {
        if ball {
            spawn_ball(world);
        }
    };
    let mut renderer = crease_renderer(scene, floats, multiplied_camera(tint, camera_extra));
    render_with_composite_iff(&mut renderer, ball, "a fresh app")
}

/// [`multiplied_creases`] without the ball and then, spawned into the same app, with it
/// (`a_mesh_of_another_material_in_view_brings_the_composite_back` holds that frame to
/// a fresh app's with the ball): (the toon materials' multiply, the composite's).
fn multiplied_without_and_with_ball(
    floats: bool,
    tint: Color,
    camera_extra: impl FnOnce(&mut EntityWorldMut),
) -> (Frame, Frame) {
    let _gpu = gpu_lock();
    let mut renderer = crease_renderer(|_| {}, floats, multiplied_camera(tint, camera_extra));
    let own = render_with_composite_iff(&mut renderer, false, "before the ball");
    spawn_ball(renderer.app_mut().world_mut());
    let composite = render_with_composite_iff(&mut renderer, true, "with the ball");
    (own, composite)
}

/// Whether a pixel lies within `margin` pixels of the ball's centre on screen.
fn near_ball(x: u32, y: u32, margin: f32) -> bool {
    let centre = crease_view().project(BALL, SIZE).as_vec2();
    Vec2::new(x as f32, y as f32).distance(centre) <= margin
}

/// The pixels that the ball, its shadow and its AO leave alone.
fn away_from_ball() -> impl Iterator<Item = (u32, u32)> {
    (0..SIZE.y)
        .flat_map(|y| (0..SIZE.x).map(move |x| (x, y)))
        .filter(|&(x, y)| !near_ball(x, y, 70.0))
}

/// Whether a pixel's centre lies within 1.5 pixels of one of the crease scene's box's
/// 12 edges on screen (hidden ones too).
fn on_box_edge(x: u32, y: u32) -> bool {
    let corner = |i: u32| {
        let at = |bit: u32| if i & bit == 0 { -0.5 } else { 0.5 };
        crease_view().project_exactly(Vec3::new(at(1), at(2) + 0.5, at(4)), SIZE)
    };
    let pixel = Vec2::new(x as f32, y as f32) + 0.5;
    (0..8u32)
        .flat_map(|i| [1, 2, 4].map(|bit| (i, i | bit)))
        .filter(|(i, j)| i != j)
        .any(|(i, j)| {
            let (a, b) = (corner(i), corner(j));
            let t = ((pixel - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
            pixel.distance(a + t * (b - a)) <= 1.5
        })
}

/// The largest difference of any channel between two frames, in bytes, and how many
/// pixels differ at all, away from the ball, over the pixels `counted` keeps.
fn differences_away_from_ball(
    a: &Frame,
    b: &Frame,
    counted: impl Fn(u32, u32) -> bool,
) -> (u8, usize) {
    let (mut largest, mut count) = (0, 0);
    for (x, y) in away_from_ball().filter(|&(x, y)| counted(x, y)) {
        let (p, q) = (a.pixel(x, y), b.pixel(x, y));
        let difference = (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap();
        largest = largest.max(difference);
        count += usize::from(difference > 0);
    }
    (largest, count)
}

/// Under `Multiply`, a camera that sees only toon meshes has them multiply its AO in
/// (no composite pass, which the frames check by its time span), upsampling it from
/// half resolution themselves: the same image as the composite draws over them, with
/// the default tonemapping in the shader (the multiply comes after it, as the
/// composite's does), with MSAA, towards a tint, at full resolution, and in floats on
/// an HDR camera (tonemapped after both), each within the rounding of an 8-bit AO and
/// tint. Its oracle is the composite itself, drawn when a `StandardMaterial` ball is in
/// view; the frames are compared away from the ball. With MSAA, except along the box's
/// edges: there the composite upsamples for one surface (the prepass's first sample)
/// and blends that into every sample, while each surface's fragments upsample for
/// themselves; those pixels are held to a looser bound (and the mask to a plausible
/// count). On a camera whose viewport is not at the target's origin too (the material
/// reads its viewport's corner of the shared texture). That the AO is there at all:
/// the sun-lit crease is darker than without AO.
#[test]
fn toon_materials_multiply_the_ao_as_the_composite_does() {
    let blue = Color::srgb(0.1, 0.25, 0.9);
    type CameraSetup = fn(&mut EntityWorldMut);
    let cases: [(&str, Color, CameraSetup); 5] = [
        ("off", Color::BLACK, |c| {
            c.insert(Msaa::Off);
        }),
        ("msaa4", Color::BLACK, |c| {
            c.insert(Msaa::Sample4);
        }),
        ("tinted", blue, |c| {
            c.insert(Msaa::Off);
        }),
        ("full_resolution", Color::BLACK, |c| {
            c.insert((
                Msaa::Off,
                Ssao {
                    resolution: AoResolution::Full,
                    ..default()
                },
            ));
        }),
        ("viewport", Color::BLACK, |c| {
            c.insert((Msaa::Off, camera_in_viewport(VIEWPORT_AT, VIEWPORT_SIZE)));
        }),
    ];
    for (name, tint, camera) in cases {
        let in_viewport = name == "viewport";
        let ball = if in_viewport {
            VIEWPORT_AT.as_vec2() + crease_view().project_exactly(BALL, VIEWPORT_SIZE)
        } else {
            crease_view().project_exactly(BALL, SIZE)
        };
        let away = |x: u32, y: u32| Vec2::new(x as f32, y as f32).distance(ball) > 70.0;
        let (own, composite) = multiplied_without_and_with_ball(false, tint, camera);
        own.save_png(out_path(&format!("ao_apply_multiply_in_material_{name}")))
            .unwrap();
        composite
            .save_png(out_path(&format!("ao_apply_multiply_composite_{name}")))
            .unwrap();
        let multisampled = name == "msaa4";
        let inside = |x, y| away(x, y) && (!multisampled || !on_box_edge(x, y));
        let (largest, count) = differences_away_from_ball(&own, &composite, inside);
        println!("{name}: {count} pixels differ away from the ball, by at most {largest}/255");
        assert!(
            largest <= 1,
            "{name}: the toon materials' multiply differs from the composite's by {largest}/255 \
             ({count} pixels)"
        );
        if multisampled {
            let masked = away_from_ball().filter(|&(x, y)| on_box_edge(x, y)).count();
            assert!(
                (200..3000).contains(&masked),
                "{masked} pixels taken for the box's edges"
            );
            let (largest, count) = differences_away_from_ball(&own, &composite, on_box_edge);
            println!(
                "{name}: along the box's edges {count} pixels differ, by at most {largest}/255"
            );
            assert!(
                largest <= 16,
                "{name}: along the box's edges the multiplies differ by {largest}/255"
            );
        }
        // The ball is in view (red), where the first frame shows the floor.
        let ball = ball.as_uvec2();
        let ([r, g, _, _], [floor_r, floor_g, _, _]) =
            (composite.pixel(ball.x, ball.y), own.pixel(ball.x, ball.y));
        assert!(
            r > g + 60 && floor_r.abs_diff(floor_g) < 30,
            "{name}: the ball's pixel {r}/{g}, the floor's {floor_r}/{floor_g}"
        );
    }
    let without = render_creases(|_| {}, |_| {});
    let own = multiplied_creases(false, false, Color::BLACK, |_| {});
    let (lit_without, lit_own) = (
        bytes_at(&without, SUNLIT_CREASE),
        bytes_at(&own, SUNLIT_CREASE),
    );
    assert!(
        lit_own.element_sum() + 3.0 * 8.0 < lit_without.element_sum(),
        "the toon materials' multiply does not darken the sun-lit crease: {lit_without} -> \
         {lit_own}"
    );

    let hdr = |c: &mut EntityWorldMut| {
        c.insert((Hdr, Msaa::Off));
    };
    let (own, composite) = multiplied_without_and_with_ball(true, Color::BLACK, hdr);
    let (own_floats, composite_floats) = (own.floats.unwrap(), composite.floats.unwrap());
    let (mut largest, mut at) = (0.0f32, (0, 0));
    for (x, y) in away_from_ball() {
        let i = (y * SIZE.x + x) as usize;
        let (p, q) = (own_floats[i], composite_floats[i]);
        assert!(p.is_finite(), "({x}, {y}): {p}");
        let difference = ((p - q).abs() / q.abs().max(Vec4::splat(0.05))).max_element();
        if difference > largest {
            (largest, at) = (difference, (x, y));
        }
    }
    let i = (at.1 * SIZE.x + at.0) as usize;
    println!(
        "HDR: largest relative difference away from the ball {largest} at {at:?}: {} vs {}",
        own_floats[i], composite_floats[i]
    );
    // Both upsample the same 8-bit AO texels; the composite rounds the colour to 16-bit
    // floats before its multiply (2^-11 of it), through the tonemapping's curve.
    assert!(
        largest < 3e-3,
        "HDR: the multiplies differ by {largest} (relative)"
    );
}

/// Who applies the AO is decided every frame from what the camera sees: a
/// `StandardMaterial` ball spawned into a running app brings the composite back (its
/// time span, and the frame a fresh app with the ball draws, AO on the ball included),
/// and despawning it has the toon materials multiply the AO in again, with no
/// reallocation of the material AO texture either way.
#[test]
fn a_mesh_of_another_material_in_view_brings_the_composite_back() {
    let fresh_toon = multiplied_creases(false, false, Color::BLACK, |_| {});
    let fresh_ball = multiplied_creases(true, false, Color::BLACK, |_| {});
    let _gpu = gpu_lock();
    let mut renderer = crease_renderer(|_| {}, false, multiplied_camera(Color::BLACK, |_| {}));
    let mut frames = Vec::new();
    for step in ["before the ball", "with the ball", "after the ball"] {
        let world = renderer.app_mut().world_mut();
        match step {
            "with the ball" => spawn_ball(world),
            "after the ball" => {
                let ball = world
                    .query_filtered::<Entity, With<MeshMaterial3d<StandardMaterial>>>()
                    .single(world)
                    .unwrap();
                world.despawn(ball);
            }
            _ => {}
        }
        let with_ball = step == "with the ball";
        let frame = render_with_composite_iff(&mut renderer, with_ball, step);
        assert_eq!(material_ao_size(&mut renderer), HALF_SIZE, "{step}");
        let expected = if with_ball { &fresh_ball } else { &fresh_toon };
        let difference = max_difference(&frame, expected);
        assert!(
            difference <= 1,
            "{step}: {difference}/255 from a fresh app with the same scene"
        );
        frames.push(frame);
    }
    frames[1]
        .save_png(out_path("ao_apply_ball_spawned"))
        .unwrap();
}
