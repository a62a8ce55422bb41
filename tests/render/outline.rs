//! Stage 6: outlines where the geometry has edges, of the right kind and width, and
//! nowhere else.

use bevy::{core_pipeline::tonemapping::Tonemapping, prelude::*, render::view::Msaa};
use bevy_npr_ssao::{headless::Frame, prelude::*};

use crate::common::*;

const SIZE: UVec2 = UVec2::new(192, 192);

#[derive(Clone, Copy, Debug, PartialEq)]
enum Class {
    Silhouette,
    Ridge,
    Valley,
}

/// The class of an `NprDebugView::Edges` pixel: red, green, blue.
fn class(frame: &Frame, x: u32, y: u32) -> Option<Class> {
    match frame.pixel(x, y) {
        [r, ..] if r > 128 => Some(Class::Silhouette),
        [_, g, ..] if g > 128 => Some(Class::Ridge),
        [_, _, b, _] if b > 128 => Some(Class::Valley),
        _ => None,
    }
}

fn edge_pixels(frame: &Frame) -> Vec<(UVec2, Class)> {
    let mut out = Vec::new();
    for y in 0..frame.size.y {
        for x in 0..frame.size.x {
            if let Some(c) = class(frame, x, y) {
                out.push((UVec2::new(x, y), c));
            }
        }
    }
    out
}

fn distance_to_segment(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
    p.distance(a + ab * t)
}

type Segment = (Vec3, Vec3, Class);

/// Every expected segment is found (points along it have a pixel of its class within
/// 2 px), and every edge pixel lies within 2.5 px of a segment of its class.
fn check_segments(name: &str, frame: &Frame, view: View, segments: &[Segment]) {
    let pixels = edge_pixels(frame);
    let project = |p: Vec3| view.project(p, frame.size).as_vec2();
    for &(a, b, expected) in segments {
        for i in 1..8 {
            let t = 0.15 + 0.7 * i as f32 / 8.0;
            let target = project(a.lerp(b, t));
            let found = pixels
                .iter()
                .any(|&(p, c)| c == expected && p.as_vec2().distance(target) <= 2.0);
            assert!(
                found,
                "{name}: no {expected:?} pixel near {} on {a}..{b}",
                target
            );
        }
    }
    for &(p, c) in &pixels {
        let near = segments
            .iter()
            .filter(|s| s.2 == c)
            .any(|&(a, b, _)| distance_to_segment(p.as_vec2(), project(a), project(b)) <= 2.5);
        // Where a silhouette runs down into a contact line, the depth jump behind it
        // shrinks below the threshold over the last ~10 % of its length and the edge
        // becomes a valley: either is right near the corner.
        let at_junction = segments
            .iter()
            .flat_map(|&(a, b, _)| [a, b])
            .any(|end| p.as_vec2().distance(project(end)) <= 12.0);
        assert!(near || at_junction, "{name}: stray {c:?} pixel at {p}");
    }
}

fn render_edges(view: View, scene: impl FnOnce(&mut World), outlines: Outlines) -> Frame {
    render_scene(SIZE, view, true, scene, |camera| {
        camera.insert((outlines, NprDebugView::Edges));
    })
}

fn cube_view(scale: f32) -> View {
    View {
        near: 0.1 * scale,
        ..View::new(
            Vec3::new(2.0, 2.8, 2.4) * scale,
            Vec3::new(0.0, 0.3, 0.0) * scale,
        )
    }
}

/// The unit cube on the floor seen from +x, +y, +z: its visible edges by class.
fn cube_segments(scale: f32) -> Vec<Segment> {
    let v = |x: f32, y: f32, z: f32| Vec3::new(x * 0.5, y, z * 0.5) * scale;
    vec![
        (v(1.0, 1.0, -1.0), v(1.0, 1.0, 1.0), Class::Ridge),
        (v(-1.0, 1.0, 1.0), v(1.0, 1.0, 1.0), Class::Ridge),
        (v(1.0, 0.0, 1.0), v(1.0, 1.0, 1.0), Class::Ridge),
        (v(1.0, 0.0, -1.0), v(1.0, 0.0, 1.0), Class::Valley),
        (v(-1.0, 0.0, 1.0), v(1.0, 0.0, 1.0), Class::Valley),
        (v(-1.0, 1.0, -1.0), v(1.0, 1.0, -1.0), Class::Silhouette),
        (v(-1.0, 1.0, -1.0), v(-1.0, 1.0, 1.0), Class::Silhouette),
        (v(1.0, 0.0, -1.0), v(1.0, 1.0, -1.0), Class::Silhouette),
        (v(-1.0, 0.0, 1.0), v(-1.0, 1.0, 1.0), Class::Silhouette),
    ]
}

#[test]
fn cube_on_floor_edges_are_classified() {
    let view = cube_view(1.0);
    let frame = render_edges(
        view,
        |w| spawn_box_on_plane(w, 1.0, true),
        Outlines::default(),
    );
    frame.save_png(out_path("outline_cube_edges")).unwrap();
    check_segments("cube", &frame, view, &cube_segments(1.0));
}

#[test]
fn open_floor_has_no_edges_even_at_grazing_angles() {
    for (name, eye) in [
        ("steep", Vec3::new(0.0, 4.0, 3.0)),
        ("grazing", Vec3::new(0.0, 0.15, 6.0)),
    ] {
        let view = View::new(eye, Vec3::new(0.0, 0.0, -4.0));
        let frame = render_edges(
            view,
            |w| spawn_box_on_plane(w, 1.0, false),
            Outlines::default(),
        );
        frame
            .save_png(out_path(&format!("outline_floor_{name}")))
            .unwrap();
        // The floor's far edge against the sky is a true silhouette; count the rest.
        let far_edge = view.project(Vec3::new(0.0, 0.0, -10.0), SIZE).y;
        let stray = edge_pixels(&frame)
            .iter()
            .filter(|(p, _)| p.y > far_edge + 3)
            .count();
        assert_eq!(stray, 0, "{name}: edge pixels on the open floor");
    }
}

#[test]
fn staircase_noses_are_ridges_and_inner_corners_valleys() {
    const STEPS: usize = 4;
    let (rise, run) = (0.3, 0.4);
    let scene = |world: &mut World| spawn_stairs(world, STEPS, rise, run);
    let view = View::new(Vec3::new(0.6, 2.6, 3.2), Vec3::new(0.0, 0.4, -0.6));
    let frame = render_edges(view, scene, Outlines::default());
    frame.save_png(out_path("outline_stairs_edges")).unwrap();
    let pixels = edge_pixels(&frame);
    let near = |point: Vec3, class: Class| {
        let target = view.project(point, SIZE).as_vec2();
        pixels
            .iter()
            .any(|&(p, c)| c == class && p.as_vec2().distance(target) <= 2.0)
    };
    for i in 0..STEPS {
        let top = rise * (i + 1) as f32;
        let front = -run * i as f32 + run / 2.0;
        for x in [-0.6, 0.0, 0.6] {
            assert!(
                near(Vec3::new(x, top, front), Class::Ridge),
                "nose of step {i} at x {x}"
            );
            // The riser of the next step (or the floor, in front of the first) meets
            // this step's tread (or the floor) in a valley.
            let corner = if i + 1 < STEPS {
                Vec3::new(x, top, front - run)
            } else {
                continue;
            };
            assert!(
                near(corner, Class::Valley),
                "inner corner behind step {i} at x {x}"
            );
        }
        assert!(
            near(Vec3::new(0.0, 0.0, run / 2.0), Class::Valley),
            "first riser meets the floor"
        );
    }
}

/// A floor and `steps` stairs of `rise` x `run` metres, 2 m wide, climbing towards -z.
pub(crate) fn spawn_stairs(world: &mut World, steps: usize, rise: f32, run: f32) {
    spawn_box_on_plane(world, 1.0, false);
    let material = world
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial::default());
    for i in 0..steps {
        let height = rise * (i + 1) as f32;
        let mesh = world
            .resource_mut::<Assets<Mesh>>()
            .add(Cuboid::new(2.0, height, run));
        world.spawn((
            Mesh3d(mesh),
            MeshMaterial3d(material.clone()),
            Transform::from_xyz(0.0, height / 2.0, -run * i as f32),
        ));
    }
}

/// Ridges and valleys styled alike are found as one class (no convexity test): the
/// frame may differ from telling them apart only where lines of both classes cover a
/// pixel, that is within a line's reach of a ridge pixel and of a valley pixel (the
/// classes as `NprDebugView::Edges` shows them). Small stairs put noses (ridges) and
/// inner corners (valleys) a few pixels apart, so such pixels exist.
#[test]
fn alike_creases_change_only_pixels_where_ridge_meets_valley() {
    let scene = |world: &mut World| spawn_stairs(world, 14, 0.05, 0.07);
    let view = View::new(Vec3::new(0.9, 1.6, 2.2), Vec3::new(0.0, 0.3, -0.4));
    let alike = Outlines::default();
    assert!(alike.creases_alike());
    // The same style but for an angle a ten-thousandth of a degree apart: the classes
    // are told apart (the exact path), and no crease is flagged differently.
    let apart = Outlines {
        valley: Some(CreaseStyle {
            angle_degrees: CreaseStyle::default().angle_degrees + 1e-4,
            ..default()
        }),
        ..default()
    };
    assert!(!apart.creases_alike());
    let draw = |outlines: Outlines| {
        render_scene(SIZE, view, true, scene, |camera| {
            camera.insert(outlines);
        })
    };
    let (merged, exact) = (draw(alike), draw(apart));
    let classes = render_edges(view, scene, alike);
    merged.save_png(out_path("outline_alike_merged")).unwrap();
    classes.save_png(out_path("outline_alike_classes")).unwrap();
    // A crease line (1.5 px) covers pixels less than 1.25 px from its edge pixel: the
    // pixel itself and its four neighbours. The debug view draws a silhouette pixel red
    // over any crease flag it also has, so red may hide either class.
    let within_reach = |x: u32, y: u32, channel: usize| {
        [(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1)]
            .iter()
            .any(|&(dx, dy): &(i32, i32)| {
                let (qx, qy) = (x as i32 + dx, y as i32 + dy);
                (0..SIZE.x as i32).contains(&qx) && (0..SIZE.y as i32).contains(&qy) && {
                    let class = classes.pixel(qx as u32, qy as u32);
                    class[channel] > 128 || class[0] > 128
                }
            })
    };
    let (mut changed, mut meetings) = (Vec::new(), 0);
    let mut marked = merged.clone();
    for y in 0..SIZE.y {
        for x in 0..SIZE.x {
            let meeting = within_reach(x, y, 1) && within_reach(x, y, 2);
            meetings += meeting as u32;
            let (a, b) = (merged.pixel(x, y), exact.pixel(x, y));
            if (0..3).any(|c| a[c].abs_diff(b[c]) > 1) {
                changed.push((UVec2::new(x, y), meeting));
                let i = 4 * (y * SIZE.x + x) as usize;
                marked.rgba[i..i + 4].copy_from_slice(&[255, 0, 0, 255]);
            }
        }
    }
    marked.save_png(out_path("outline_alike_changed")).unwrap();
    let stray: Vec<UVec2> = changed.iter().filter(|c| !c.1).map(|c| c.0).collect();
    println!(
        "alike creases: {} pixels changed, all within reach of both classes: {}; {meetings} \
         such pixels",
        changed.len(),
        stray.is_empty()
    );
    assert!(
        meetings > 0,
        "no pixel where a ridge and a valley line meet: the scene tests nothing"
    );
    // Where both lines overlap, one merged line is lighter than two: none changed
    // would mean the alike style did not take the merged pass.
    assert!(
        !changed.is_empty(),
        "the alike creases drew as the exact path"
    );
    assert!(
        stray.is_empty(),
        "{} changed pixels away from where ridges meet valleys, e.g. {:?}",
        stray.len(),
        &stray[..stray.len().min(8)]
    );
}

/// Colour of the middle row around a vertical silhouette: a white unlit box before a
/// grey unlit wall, no tonemapping, so line coverage = 1 - lit / unlit in linear light.
fn silhouette_row(outlines: Option<Outlines>) -> (Frame, UVec2) {
    let view = View::new(Vec3::new(0.0, 0.5, 3.0), Vec3::new(0.0, 0.5, 0.0));
    let scene = |world: &mut World| {
        let mut materials = world.resource_mut::<Assets<StandardMaterial>>();
        let white = materials.add(StandardMaterial {
            base_color: Color::WHITE,
            unlit: true,
            ..default()
        });
        let grey = materials.add(StandardMaterial {
            base_color: Color::srgb(0.5, 0.5, 0.5),
            unlit: true,
            ..default()
        });
        let mut meshes = world.resource_mut::<Assets<Mesh>>();
        let cube = meshes.add(Cuboid::from_length(1.0));
        let wall = meshes.add(Cuboid::new(20.0, 20.0, 0.1));
        world.spawn((
            Mesh3d(cube),
            MeshMaterial3d(white),
            Transform::from_xyz(0.0, 0.5, 0.0),
        ));
        world.spawn((
            Mesh3d(wall),
            MeshMaterial3d(grey),
            Transform::from_xyz(0.0, 0.5, -3.0),
        ));
    };
    let frame = render_scene(SIZE, view, true, scene, |camera| {
        camera.insert((Tonemapping::None, Msaa::Off));
        if let Some(outlines) = outlines {
            camera.insert(outlines);
        }
    });
    (frame, view.project(Vec3::new(0.5, 0.5, 0.5), SIZE))
}

#[test]
fn line_width_matches_the_setting() {
    let (plain, edge) = silhouette_row(None);
    for width in [1.0, 3.0, 8.0] {
        let outlines = Outlines {
            silhouette: Some(SilhouetteStyle { width, ..default() }),
            ridge: None,
            valley: None,
            ..default()
        };
        let (lined, _) = silhouette_row(Some(outlines));
        lined
            .save_png(out_path(&format!("outline_width_{width}")))
            .unwrap();
        let measured: f32 = (edge.x.saturating_sub(16)..(edge.x + 16).min(SIZE.x))
            .map(|x| {
                let unlit = srgb_to_linear(plain.pixel(x, edge.y)[1]);
                let lit = srgb_to_linear(lined.pixel(x, edge.y)[1]);
                (1.0 - lit / unlit.max(1e-3)).clamp(0.0, 1.0)
            })
            .sum();
        println!("silhouette width {width}: measured {measured:.2} px");
        assert!(
            (measured - width).abs() <= 1.0,
            "width {width}: measured {measured}"
        );
    }
}

#[test]
fn classification_is_scale_invariant() {
    let reference = render_edges(
        cube_view(1.0),
        |w| spawn_box_on_plane(w, 1.0, true),
        Outlines::default(),
    );
    let reference_pixels = edge_pixels(&reference);
    for scale in [0.01, 1000.0] {
        let frame = render_edges(
            cube_view(scale),
            |w| spawn_box_on_plane(w, scale, true),
            Outlines::default(),
        );
        frame
            .save_png(out_path(&format!("outline_scale_{scale}")))
            .unwrap();
        let agree = reference_pixels
            .iter()
            .filter(|&&(p, c)| class(&frame, p.x, p.y) == Some(c))
            .count();
        let fraction = agree as f32 / reference_pixels.len() as f32;
        println!(
            "scale {scale}: {agree} of {} edge pixels agree ({:.1} %)",
            reference_pixels.len(),
            100.0 * fraction
        );
        assert!(
            fraction >= 0.95,
            "scale {scale}: {:.1} % of edge pixels agree",
            100.0 * fraction
        );
    }
}

#[test]
fn works_orthographic_hdr_and_with_msaa() {
    let ortho = View {
        orthographic: Some(3.0),
        ..cube_view(1.0)
    };
    fn hdr(c: &mut EntityWorldMut) {
        c.insert(bevy::camera::Hdr);
    }
    fn msaa(c: &mut EntityWorldMut) {
        c.insert(Msaa::Sample4);
    }
    type Extra = Option<fn(&mut EntityWorldMut)>;
    let cases: [(&str, View, Extra); 3] = [
        ("orthographic", ortho, None),
        ("hdr", cube_view(1.0), Some(hdr)),
        ("msaa", cube_view(1.0), Some(msaa)),
    ];
    for (name, view, extra) in cases {
        let frame = render_scene(
            SIZE,
            view,
            true,
            |w| spawn_box_on_plane(w, 1.0, true),
            |camera| {
                camera.insert((Outlines::default(), NprDebugView::Edges));
                if let Some(extra) = extra {
                    extra(camera);
                }
            },
        );
        frame
            .save_png(out_path(&format!("outline_{name}")))
            .unwrap();
        let pixels = edge_pixels(&frame);
        for class in [Class::Silhouette, Class::Ridge, Class::Valley] {
            let n = pixels.iter().filter(|p| p.1 == class).count();
            assert!(n >= 20, "{name}: only {n} {class:?} pixels");
        }
    }
}

#[test]
fn extreme_settings_stay_defined() {
    let view = View {
        near: 1e-4,
        ..cube_view(1.0)
    };
    let scene = |w: &mut World| spawn_box_on_plane(w, 1.0, true);
    let lit = |outlines: Option<Outlines>| {
        render_scene(SIZE, view, true, scene, |camera| {
            // The prepasses Outlines pulls in, so the only difference is our pass.
            camera.insert((
                Msaa::Off,
                bevy::core_pipeline::prepass::DepthPrepass,
                bevy::core_pipeline::prepass::NormalPrepass,
            ));
            if let Some(outlines) = outlines {
                camera.insert(outlines);
            }
        })
    };
    let plain = lit(None);
    let styled = |width: f32, depth_threshold: f32, angle_degrees: f32| {
        let crease = CreaseStyle {
            width,
            angle_degrees,
            ..default()
        };
        Outlines {
            silhouette: Some(SilhouetteStyle {
                width,
                depth_threshold,
                ..default()
            }),
            ridge: Some(crease),
            valley: Some(crease),
            ..default()
        }
    };
    // Every class left out: no line at all.
    let none = Outlines {
        silhouette: None,
        ridge: None,
        valley: None,
        ..default()
    };
    assert_eq!(lit(Some(none)), plain, "no classes draw nothing");
    // Width 0 is out of range: it draws as the thinnest line, not as none.
    assert_eq!(
        lit(Some(styled(0.0, 0.05, 35.0))),
        lit(Some(styled(Outlines::MIN_WIDTH, 0.05, 35.0))),
        "width 0 draws as Outlines::MIN_WIDTH"
    );
    // Maximal thresholds: only the floor's edge against the sky remains.
    let strict = lit(Some(styled(2.0, Outlines::MAX_DEPTH_THRESHOLD, 180.0)));
    let corner = view.project(Vec3::new(0.5, 1.0, 0.5), SIZE);
    assert_eq!(
        strict.pixel(corner.x, corner.y),
        plain.pixel(corner.x, corner.y)
    );
    // Pixels that differ from the plain frame by more than rounding.
    let changed = |frame: &Frame| {
        frame
            .rgba
            .chunks_exact(4)
            .zip(plain.rgba.chunks_exact(4))
            .filter(|(a, b)| a.iter().zip(b.iter()).any(|(x, y)| x.abs_diff(*y) > 2))
            .count()
    };
    let all = (SIZE.x * SIZE.y) as usize;
    // Threshold 0: every crease and every depth change is a line, so lines cover most
    // of the image (the right answer for 0, and finite).
    let everywhere = lit(Some(styled(2.0, 0.0, 0.0)));
    assert!(
        changed(&everywhere) > all / 3,
        "threshold 0 drew lines on {} of {all} pixels",
        changed(&everywhere)
    );
    // Width 64: the box's lines widen over a large area, and the open floor far from
    // any edge (more than 32 pixels from the box and the horizon) stays as it was.
    let wide = lit(Some(styled(64.0, 0.05, 35.0)));
    wide.save_png(out_path("outline_width_64")).unwrap();
    let normal = lit(Some(styled(2.0, 0.05, 35.0)));
    assert!(
        changed(&wide) > 4 * changed(&normal),
        "width 64 covers {} pixels, width 2 {}",
        changed(&wide),
        changed(&normal)
    );
    let far_floor = view.project(Vec3::new(1.5, 0.0, 4.5), SIZE);
    assert_eq!(
        wide.pixel(far_floor.x, far_floor.y),
        plain.pixel(far_floor.x, far_floor.y),
        "the floor far from every edge at ({}, {})",
        far_floor.x,
        far_floor.y
    );
}
