//! Stage 6, the default outlines' 2x2 edge blocks: the lines drawn from flags in
//! blocks are the lines of flags a pixel a texel (`PerPixelEdgeFlags`, the oracle), bit
//! for bit, with and without a width falloff, with MSAA, in viewports and on odd sizes,
//! and a camera switched between them at run time keeps its lines.

use bevy::{
    prelude::*,
    render::{render_resource::TextureFormat, view::Msaa},
};
use bevy_npr_ssao::{
    headless::Frame,
    memory::{NprMemory, NprTexture},
    outline::PerPixelEdgeFlags,
    prelude::*,
};

use crate::{common::*, outline::spawn_stairs};

const SIZE: UVec2 = UVec2::new(192, 192);

/// The stairs with a toon box marked `Accent`, a toon ball marked `Hidden` and a box
/// hidden by `EntityOutline::Hidden` (the entity mask) on them: every kind of pixel the
/// edge flags tell apart.
fn spawn_marked_stairs(world: &mut World) {
    spawn_stairs(world, 14, 0.05, 0.07);
    let mut meshes = world.resource_mut::<Assets<Mesh>>();
    let cube = meshes.add(Cuboid::from_length(0.25));
    let ball = meshes.add(Sphere::new(0.15).mesh().ico(3).unwrap());
    let marked = |world: &mut World, outline| {
        world
            .resource_mut::<Assets<ToonMaterial>>()
            .add(ToonMaterial {
                base: StandardMaterial::from_color(Color::srgb(0.8, 0.7, 0.5)),
                extension: ToonShading {
                    outline,
                    ..default()
                },
            })
    };
    let accent = marked(world, MaterialOutline::Accent);
    let hidden = marked(world, MaterialOutline::Hidden);
    world.spawn((
        Mesh3d(cube.clone()),
        MeshMaterial3d(accent),
        Transform::from_xyz(-0.4, 0.45, -0.3).with_rotation(Quat::from_rotation_y(0.6)),
    ));
    world.spawn((
        Mesh3d(ball),
        MeshMaterial3d(hidden),
        Transform::from_xyz(0.35, 0.5, -0.35),
    ));
    let drawn = marked(world, MaterialOutline::Drawn);
    world.spawn((
        Mesh3d(cube),
        MeshMaterial3d(drawn),
        Transform::from_xyz(0.0, 0.75, -0.6),
        EntityOutline::Hidden,
    ));
}

/// A renderer of the marked stairs, and its camera with `camera_components`. The caller
/// holds the GPU.
fn marked_stairs_renderer(
    size: UVec2,
    camera_components: impl Bundle,
) -> (bevy_npr_ssao::headless::HeadlessRenderer, Entity) {
    let mut renderer = renderer(size);
    let view = View::new(Vec3::new(0.9, 1.6, 2.2), Vec3::new(0.0, 0.3, -0.4));
    let mut id = None;
    spawn_view(&mut renderer, true, view, spawn_marked_stairs, |entity| {
        entity.insert(camera_components);
        id = Some(entity.id());
    });
    (renderer, id.unwrap())
}

/// The lines over the marked stairs once the renderer's camera has `outlines`, and
/// [`PerPixelEdgeFlags`] as `per_pixel` says, and the format and size of the edge flags
/// it allocated. The caller holds the GPU.
fn lines_with(
    renderer: &mut bevy_npr_ssao::headless::HeadlessRenderer,
    camera: Entity,
    outlines: Outlines,
    per_pixel: bool,
) -> (Frame, TextureFormat, UVec2) {
    let world = renderer.app_mut().world_mut();
    let mut entity = world.entity_mut(camera);
    entity.insert(outlines);
    if per_pixel {
        entity.insert(PerPixelEdgeFlags);
    } else {
        entity.remove::<PerPixelEdgeFlags>();
    }
    let frame = renderer.render().expect("renders");
    let edges = edge_flags(renderer, camera).expect("the camera has edge flags");
    (frame, edges.format, edges.size)
}

/// How many pixels of two frames of one size differ.
fn differing_pixels(a: &Frame, b: &Frame) -> usize {
    (0..a.size.y)
        .flat_map(|y| (0..a.size.x).map(move |x| (x, y)))
        .filter(|&(x, y)| a.pixel(x, y) != b.pixel(x, y))
        .count()
}

/// A camera's edge flags (`npr_outline_edges` in [`NprMemory`]'s report), or `None`
/// where it holds none.
fn edge_flags(
    renderer: &mut bevy_npr_ssao::headless::HeadlessRenderer,
    camera: Entity,
) -> Option<NprTexture> {
    let report = renderer.app_mut().world().resource::<NprMemory>().report();
    report
        .cameras
        .get(&camera)?
        .iter()
        .find(|t| t.label == "npr_outline_edges")
        .cloned()
}

/// Lines beyond 1.5 m thin: to about half their width at the middle of the stairs, 3 m
/// from the camera, so the width scales stored with the flags vary across the frame.
const THINNING: WidthFalloff = WidthFalloff {
    full_width_distance: 1.5,
    min_width: 0.75,
};

/// One camera switched between blocked flags and per-pixel ones ([`PerPixelEdgeFlags`]
/// added and removed), and a width falloff put on and taken off, draws the same lines
/// from either kind of flags each time, from a texture of the new kind, and frees its
/// flags when `Outlines` is removed: a camera whose source of lines changes at run time
/// (the debug view, a width falloff, wider lines) keeps drawing.
#[test]
fn switching_between_blocked_and_per_pixel_flags_keeps_the_lines() {
    let outlines = Outlines {
        accent_color: Color::srgb(1.0, 0.0, 0.0),
        ..default()
    };
    let _gpu = gpu_lock();
    let (mut renderer, camera) = marked_stairs_renderer(SIZE, outlines);
    let mut frames = Vec::new();
    for (step, per_pixel, falloff, format) in [
        ("blocked", false, false, TextureFormat::R32Uint),
        ("per_pixel", true, false, TextureFormat::Rgba8Unorm),
        ("falloff", false, true, TextureFormat::Rg32Uint),
        ("falloff_per_pixel", true, true, TextureFormat::Rgba8Unorm),
        ("blocked_again", false, false, TextureFormat::R32Uint),
    ] {
        let stepped = Outlines {
            width_falloff: falloff.then_some(THINNING),
            ..outlines
        };
        let (frame, flags, _) = lines_with(&mut renderer, camera, stepped, per_pixel);
        assert_eq!(flags, format, "{step}");
        frame
            .save_png(out_path(&format!("outline_switch_{step}")))
            .unwrap();
        frames.push(frame);
    }
    renderer
        .app_mut()
        .world_mut()
        .entity_mut(camera)
        .remove::<Outlines>();
    let plain = renderer.render().expect("renders");
    assert_eq!(edge_flags(&mut renderer, camera), None, "flags freed");
    let lined = differing_pixels(&frames[0], &plain);
    let thinned = differing_pixels(&frames[0], &frames[2]);
    let switched = [
        differing_pixels(&frames[0], &frames[1]),
        differing_pixels(&frames[2], &frames[3]),
        differing_pixels(&frames[0], &frames[4]),
    ];
    println!("{lined} line pixels, {thinned} thinned; {switched:?} differ after each switch");
    assert!(lined > 2000, "only {lined} line pixels");
    assert!(thinned > 500, "the falloff thinned only {thinned} pixels");
    assert_eq!(switched, [0, 0, 0], "a switch drew other lines");
}

/// Lines drawn straight from their flags find them in 2x2 blocks and draw from those:
/// the same frame, bit for bit, as the per-pixel passes ([`PerPixelEdgeFlags`], the
/// oracle). Without a width falloff the blocks hold binary flags (`R32Uint` at half
/// the viewport's size), with one each pixel's width scale too (`Rg32Uint`). Cases:
/// the default style (merged creases), ridges and valleys told apart with MSAA on an
/// odd size, an odd viewport away from the target's corner, lines 2 to 4 px wide
/// (search radius 2, the widest binary blocks serve), and with a falloff that thins
/// the stairs' lines: the default widths (with ridges and valleys apart; and merged,
/// with MSAA on an odd size in a viewport), lines up to 12 px with MSAA on an odd size,
/// and 16 px lines (search radius 8, the widest the falloff's blocks serve) in a
/// viewport.
#[test]
fn blocked_edges_draw_the_lines_of_the_per_pixel_passes() {
    let apart = Outlines {
        valley: Some(CreaseStyle {
            color: Color::srgb(0.1, 0.2, 0.7),
            ..default()
        }),
        accent_color: Color::srgb(1.0, 0.0, 0.0),
        ..default()
    };
    let default_style = Outlines {
        accent_color: Color::srgb(1.0, 0.0, 0.0),
        ..default()
    };
    // Search radius 2. Where lines saturate at more than one distance (from 3 px), the
    // accent colour is that of any edge pixel that covers fully, not of the nearest:
    // every line is black here, so the colour cannot tell them apart.
    let wide = Outlines {
        silhouette: Some(SilhouetteStyle {
            width: 4.0,
            ..default()
        }),
        ridge: Some(CreaseStyle {
            width: 3.0,
            ..default()
        }),
        accent_color: Color::BLACK,
        ..default()
    };
    // Radius 2 whose lines never cover fully beyond the edge pixel (2.5 px): the
    // accent colour of the generic window's inner rings is compared too.
    let wide_accent = Outlines {
        silhouette: Some(SilhouetteStyle {
            width: 2.5,
            ..default()
        }),
        ridge: Some(CreaseStyle {
            width: 2.5,
            ..default()
        }),
        ..apart
    };
    let thinning = Some(THINNING);
    let falloff = Outlines {
        width_falloff: thinning,
        ..apart
    };
    let falloff_merged = Outlines {
        width_falloff: thinning,
        ..default_style
    };
    let falloff_wide = Outlines {
        silhouette: Some(SilhouetteStyle {
            width: 12.0,
            ..default()
        }),
        ridge: Some(CreaseStyle {
            width: 7.0,
            ..default()
        }),
        width_falloff: thinning,
        ..apart
    };
    let falloff_widest = Outlines {
        silhouette: Some(SilhouetteStyle {
            width: 16.0,
            ..default()
        }),
        ..falloff_wide
    };
    let odd = UVec2::new(191, 177);
    let in_viewport = || camera_in_viewport(UVec2::new(13, 8), UVec2::new(151, 133));
    let cases = [
        ("merged", SIZE, default_style, Camera::default(), Msaa::Off),
        (
            "apart_msaa_odd",
            odd,
            apart,
            Camera::default(),
            Msaa::Sample4,
        ),
        ("viewport", SIZE, default_style, in_viewport(), Msaa::Off),
        ("radius_2", odd, wide, Camera::default(), Msaa::Off),
        (
            "radius_2_accent_msaa_viewport",
            SIZE,
            wide_accent,
            in_viewport(),
            Msaa::Sample4,
        ),
        ("falloff", SIZE, falloff, Camera::default(), Msaa::Off),
        (
            "falloff_merged_msaa_odd_viewport",
            odd,
            falloff_merged,
            in_viewport(),
            Msaa::Sample4,
        ),
        (
            "falloff_wide_msaa_odd",
            odd,
            falloff_wide,
            Camera::default(),
            Msaa::Sample4,
        ),
        (
            "falloff_radius_8_viewport",
            SIZE,
            falloff_widest,
            in_viewport(),
            Msaa::Off,
        ),
    ];
    for (name, size, outlines, camera, msaa) in cases {
        let viewport = camera.viewport.as_ref().map_or(size, |v| v.physical_size);
        let blocked_format = if outlines.width_falloff.is_some() {
            TextureFormat::Rg32Uint
        } else {
            TextureFormat::R32Uint
        };
        // One app a case, its camera's components switched between the frames (an app
        // a frame took 72 s for the test): each frame asserts the flags of its kind, and
        // the switching test that a switch and back draws the same lines.
        let _gpu = gpu_lock();
        let (mut renderer, id) = marked_stairs_renderer(size, (outlines, camera, msaa));
        let (blocked, format, blocks) = lines_with(&mut renderer, id, outlines, false);
        assert_eq!(format, blocked_format, "{name}: not blocked");
        assert_eq!(blocks, (viewport + 1) / 2, "{name}");
        let (oracle, format, _) = lines_with(&mut renderer, id, outlines, true);
        assert_eq!(format, TextureFormat::Rgba8Unorm, "{name}: oracle blocked");
        let unlined = Outlines {
            silhouette: None,
            ridge: None,
            valley: None,
            ..outlines
        };
        let (plain, ..) = lines_with(&mut renderer, id, unlined, false);
        blocked
            .save_png(out_path(&format!("outline_blocked_{name}")))
            .unwrap();
        let (lined, accented) = (0..size.y)
            .flat_map(|y| (0..size.x).map(move |x| (x, y)))
            .filter(|&(x, y)| blocked.pixel(x, y) != plain.pixel(x, y))
            .fold((0, 0), |(lined, accented), (x, y)| {
                let [r, g, b, _] = blocked.pixel(x, y);
                (
                    lined + 1,
                    accented + usize::from(r > 200 && g < 60 && b < 60),
                )
            });
        let changed = differing_pixels(&blocked, &oracle);
        println!(
            "{name}: {lined} line pixels ({accented} accent), {changed} differ from the per-pixel passes"
        );
        // Lines on the stairs, and accent lines on the marked box.
        assert!(lined > 2000, "{name}: only {lined} line pixels");
        let accent_shows = outlines.accent_color != Color::BLACK;
        assert!(
            accented > 20 || !accent_shows,
            "{name}: only {accented} accent pixels"
        );
        assert_eq!(changed, 0, "{name}: the blocked flags drew other lines");
        if outlines.width_falloff.is_some() {
            // The scales matter: the same lines at their set widths differ.
            let set_widths = Outlines {
                width_falloff: None,
                ..outlines
            };
            let (unthinned, ..) = lines_with(&mut renderer, id, set_widths, false);
            let thinned = differing_pixels(&blocked, &unthinned);
            println!("{name}: {thinned} pixels differ from the lines at set widths");
            assert!(
                thinned > 500,
                "{name}: the falloff thinned {thinned} pixels"
            );
        }
    }
}
