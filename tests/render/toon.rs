//! Stage 5: the toon material's bands, shadows and L* texture quantisation.

use bevy::{
    color::{Laba, LinearRgba, Srgba},
    core_pipeline::{
        prepass::{DepthPrepass, NormalPrepass},
        tonemapping::{DebandDither, Tonemapping},
    },
    prelude::*,
    render::view::Msaa,
};
use bevy_npr_ssao::{headless::Frame, prelude::*};

use crate::common::*;

pub const SIZE: UVec2 = UVec2::new(160, 160);

pub fn toon(
    world: &mut World,
    colour: Color,
    shading: ToonShading,
) -> MeshMaterial3d<ToonMaterial> {
    MeshMaterial3d(
        world
            .resource_mut::<Assets<ToonMaterial>>()
            .add(ToonMaterial {
                base: StandardMaterial::from_color(colour),
                extension: shading,
            }),
    )
}

pub fn test_camera(camera: &mut EntityWorldMut) {
    camera.insert((
        Tonemapping::None,
        DebandDither::Disabled,
        Msaa::Off,
        Camera {
            clear_color: ClearColorConfig::Custom(Color::srgb(1.0, 0.0, 1.0)),
            ..default()
        },
    ));
}

/// A white toon sphere seen head on, without tonemapping (levels map straight to
/// bytes), lit by `lights` (direction towards the light, optional ToonLight).
pub fn lit_sphere(shading: ToonShading, lights: Vec<(Vec3, Option<ToonLight>)>) -> Frame {
    lit_sphere_with(shading, lights, 2_000.0)
}

/// [`lit_sphere`] with lights of `illuminance` lux.
pub fn lit_sphere_with(
    shading: ToonShading,
    lights: Vec<(Vec3, Option<ToonLight>)>,
    illuminance: f32,
) -> Frame {
    let view = View::new(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO);
    render_scene(
        SIZE,
        view,
        true,
        move |world| {
            let sphere = world
                .resource_mut::<Assets<Mesh>>()
                .add(Sphere::new(1.2).mesh().ico(6).unwrap());
            let material = toon(world, Color::WHITE, shading);
            world.spawn((Mesh3d(sphere), material));
            for (towards, toon_light) in lights {
                let mut light = world.spawn((
                    DirectionalLight {
                        illuminance,
                        ..default()
                    },
                    Transform::from_translation(towards).looking_at(Vec3::ZERO, Vec3::Y),
                ));
                if let Some(toon_light) = toon_light {
                    light.insert(toon_light);
                }
            }
        },
        test_camera,
    )
}

pub fn is_background(p: &[u8]) -> bool {
    p[0] == 255 && p[1] == 0 && p[2] == 255
}

/// Distinct lit grey levels covering at least 1 % of the sphere pixels in columns
/// `columns` (band edges are anti-aliased, so a few pixels lie between levels). The
/// tests use a black shadow colour, so unlit pixels are 0 and not counted.
pub fn levels(frame: &Frame, columns: std::ops::Range<u32>) -> Vec<u8> {
    let mut histogram = [0u32; 256];
    let mut total = 0;
    for y in 0..frame.size.y {
        for x in columns.clone() {
            let p = frame.pixel(x, y);
            if !is_background(&p) {
                histogram[p[1] as usize] += 1;
                total += 1;
            }
        }
    }
    let frequent: Vec<u8> = (3..=255u8)
        .filter(|&g| histogram[g as usize] * 100 >= total)
        .collect();
    // Neighbouring bytes are one level (rounding of the same value across pixels).
    let mut merged: Vec<u8> = Vec::new();
    for g in frequent {
        if merged.last().is_none_or(|&last| g > last + 2) {
            merged.push(g);
        }
    }
    merged
}

pub fn black_floor(bands: u32) -> ToonShading {
    ToonShading {
        bands,
        shadow_color: Color::BLACK,
        ..default()
    }
}

/// The GPU's bands against their CPU twin (`toon::bands::band_level`): a sphere under
/// a light from the upper left, where each pixel's `N.L` is known from the geometry.
/// Away from band edges (0.1 in `N.L` below each, where it is anti-aliased) and the
/// silhouette, every pixel's level (its brightness over that of a fully lit pixel) is
/// the twin's within 0.02.
#[test]
fn bands_follow_the_cpu_twin() {
    let towards = Vec3::new(-1.0, 1.0, 1.0);
    let frame = lit_sphere(black_floor(3), vec![(towards, None)]);
    let light = towards.normalize();
    let view = View::new(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO);
    let mut projection = view.projection();
    projection.update(SIZE.x as f32, SIZE.y as f32);
    let view_from_clip = projection.get_clip_from_view().inverse();
    // `N.L` at a pixel's centre, from the ray through it (the camera looks down -z from
    // its eye) and the sphere of radius 1.2 at the origin.
    let n_dot_l = |x: u32, y: u32| {
        let ndc = Vec2::new(
            (x as f32 + 0.5) / SIZE.x as f32 * 2.0 - 1.0,
            1.0 - (y as f32 + 0.5) / SIZE.y as f32 * 2.0,
        );
        let near = view_from_clip * Vec4::new(ndc.x, ndc.y, 1.0, 1.0);
        let direction = (near.truncate() / near.w).normalize();
        let (b, c) = (view.eye.dot(direction), view.eye.length_squared() - 1.44);
        let discriminant = b * b - c;
        (discriminant > 0.0).then(|| {
            let hit = view.eye + direction * (-b - discriminant.sqrt());
            (hit / 1.2).dot(light)
        })
    };
    let on_sphere = |x: u32, y: u32| !is_background(&frame.pixel(x, y));
    // The fully lit level: the brightest pixel where N.L is nearly 1.
    let mut full = None;
    let (mut compared, mut worst) = (0, 0.0f32);
    let mut samples = Vec::new();
    for y in 1..SIZE.y - 1 {
        for x in 1..SIZE.x - 1 {
            let Some(n_dot_l) = n_dot_l(x, y) else {
                continue;
            };
            // Two pixels clear of the silhouette, where screen derivatives (and so the
            // edges' anti-aliasing) take in pixels off the sphere.
            let inside = (0..25)
                .all(|i| on_sphere((x + i % 5).saturating_sub(2), (y + i / 5).saturating_sub(2)));
            if !inside {
                continue;
            }
            let value = srgb_to_linear(frame.pixel(x, y)[1]);
            if n_dot_l > 0.95 {
                full = Some(full.map_or(value, |f: f32| f.max(value)));
            }
            // Band edges at N.L = 1/3 and 2/3, each anti-aliased over a pixel's change
            // of N.L just below it; the terminator at 0, over as much above it.
            let scaled = n_dot_l * 3.0;
            let below_edge = (1.0..=2.0).contains(&scaled.ceil()) && scaled.ceil() - scaled < 0.3;
            let above_edge =
                (1.0..=2.0).contains(&scaled.floor()) && scaled - scaled.floor() < 0.05;
            if n_dot_l > 0.1 && !below_edge && !above_edge {
                samples.push((n_dot_l, value));
            }
        }
    }
    let full = full.expect("a fully lit pixel");
    for (n_dot_l, value) in samples {
        let expected = bevy_npr_ssao::toon::bands::band_level(n_dot_l, 3.0, 1e-4);
        worst = worst.max((value / full - expected).abs());
        compared += 1;
    }
    println!("{compared} pixels compared, worst level difference {worst}");
    assert!(compared > 3000, "only {compared} pixels compared");
    assert!(
        worst < 0.02,
        "GPU band levels differ from the twin by {worst}"
    );
}

#[test]
fn lit_sphere_shows_one_level_per_band() {
    let upper_left = Vec3::new(-1.0, 1.0, 1.0);
    for bands in [1, 3, 8] {
        let frame = lit_sphere(black_floor(bands), vec![(upper_left, None)]);
        frame
            .save_png(out_path(&format!("toon_sphere_{bands}_bands")))
            .unwrap();
        let found = levels(&frame, 0..SIZE.x);
        assert_eq!(found.len() as u32, bands, "{bands} bands: levels {found:?}");
    }
    let overridden = ToonLight {
        bands: Some(5),
        ..default()
    };
    let frame = lit_sphere(black_floor(3), vec![(upper_left, Some(overridden))]);
    assert_eq!(
        levels(&frame, 0..SIZE.x).len(),
        5,
        "ToonLight overrides the band count"
    );
    let smooth = ToonLight {
        banded: false,
        ..default()
    };
    let frame = lit_sphere(black_floor(3), vec![(upper_left, Some(smooth))]);
    frame
        .save_png(out_path("toon_sphere_smooth_light"))
        .unwrap();
    let distinct: std::collections::BTreeSet<u8> = frame
        .rgba
        .chunks_exact(4)
        .filter(|p| !is_background(p))
        .map(|p| p[1])
        .collect();
    // A smooth light across the sphere spans about 200 grey values; three bands, with
    // their anti-aliased edges, a dozen.
    assert!(
        distinct.len() > 40,
        "a smooth light is not banded: {} grey values",
        distinct.len()
    );
}

#[test]
fn light_settings_follow_their_light_whatever_the_spawn_order() {
    // Lights from -x and +x light disjoint halves of the sphere; only the right one has
    // 5 bands. Spawned in both orders, so their entity order (Bevy's upload order) flips.
    let left = (Vec3::new(-1.0, 0.0, 0.0), None);
    let right = (
        Vec3::new(1.0, 0.0, 0.0),
        Some(ToonLight {
            bands: Some(5),
            ..default()
        }),
    );
    for (name, lights) in [
        ("left_first", vec![left, right]),
        ("right_first", vec![right, left]),
    ] {
        let frame = lit_sphere(black_floor(3), lights);
        frame
            .save_png(out_path(&format!("toon_two_lights_{name}")))
            .unwrap();
        let half = SIZE.x / 2;
        assert_eq!(levels(&frame, 0..half - 2).len(), 3, "{name}: left half");
        assert_eq!(
            levels(&frame, half + 2..SIZE.x).len(),
            5,
            "{name}: right half"
        );
    }
}

/// A white 12 m toon floor and a unit box on it, both shaded by `shading`.
pub fn spawn_toon_box_on_floor(world: &mut World, shading: ToonShading) {
    let floor = world
        .resource_mut::<Assets<Mesh>>()
        .add(Plane3d::default().mesh().size(12.0, 12.0));
    let cube = world
        .resource_mut::<Assets<Mesh>>()
        .add(Cuboid::from_length(1.0));
    let material = toon(world, Color::WHITE, shading);
    world.spawn((Mesh3d(floor), material.clone()));
    world.spawn((Mesh3d(cube), material, Transform::from_xyz(0.0, 0.5, 0.0)));
}

/// A toon floor with a box on it under `lights` (each shadow-casting, from the given
/// direction), seen from above; returns the frame and the camera.
fn shadowed_floor(lights: &[Vec3]) -> (Frame, View) {
    shadowed_floor_with(lights, None, None)
}

/// Like `shadowed_floor`, with a ToonLight on every directional light and optionally a
/// shadow-casting point light above the box at `point`.
fn shadowed_floor_with(
    lights: &[Vec3],
    toon_light: Option<ToonLight>,
    point: Option<(Vec3, Option<ToonLight>)>,
) -> (Frame, View) {
    let view = View::new(Vec3::new(0.0, 6.0, 4.0), Vec3::new(0.0, 0.0, 0.0));
    let lights = lights.to_vec();
    let frame = render_scene(
        SIZE,
        view,
        true,
        move |world| {
            spawn_toon_box_on_floor(
                world,
                ToonShading {
                    bands: 2,
                    ..default()
                },
            );
            for towards in lights {
                let mut light = world.spawn((
                    DirectionalLight {
                        illuminance: 500.0,
                        shadow_maps_enabled: true,
                        ..default()
                    },
                    Transform::from_translation(towards).looking_at(Vec3::ZERO, Vec3::Y),
                ));
                if let Some(toon_light) = toon_light {
                    light.insert(toon_light);
                }
            }
            if let Some((at, toon_light)) = point {
                let mut light = world.spawn((
                    PointLight {
                        intensity: 60_000.0,
                        range: 30.0,
                        shadow_maps_enabled: true,
                        ..default()
                    },
                    Transform::from_translation(at),
                ));
                if let Some(toon_light) = toon_light {
                    light.insert(toon_light);
                }
            }
        },
        test_camera,
    );
    (frame, view)
}

/// Where the shadow of the centre of the box's top falls on the floor for a light
/// from `towards`; asserted to be clear of the box itself.
fn shadow_point(towards: Vec3) -> Vec3 {
    let top = Vec3::new(0.0, 1.0, 0.0);
    let down = -towards.normalize();
    let point = top + down * (top.y / -down.y);
    assert!(
        point.x.abs().max(point.z.abs()) > 0.8,
        "{point} is under the box"
    );
    point
}

#[test]
fn box_casts_a_shadow_on_a_toon_floor_per_light() {
    let lit_floor = Vec3::new(3.5, 0.0, 2.5);
    let one = Vec3::new(2.0, 1.5, 0.0);
    let two = Vec3::new(-2.0, 1.5, 1.0);
    for (name, lights) in [("one_light", vec![one]), ("two_lights", vec![one, two])] {
        let (frame, view) = shadowed_floor(&lights);
        frame
            .save_png(out_path(&format!("toon_shadow_{name}")))
            .unwrap();
        let luma = |p: Vec3| {
            let px = view.project(p, SIZE);
            frame.pixel(px.x, px.y)[1]
        };
        let open = luma(lit_floor);
        for towards in &lights {
            let shadowed = luma(shadow_point(*towards));
            // With two lights, the other still lights this one's shadow.
            assert!(
                shadowed + 10 < open,
                "{name}: shadow of the light from {towards} is {shadowed}, open floor {open}"
            );
        }
    }
}

#[test]
fn any_number_of_lights_renders_without_nan() {
    for count in [0usize, 1, 16] {
        let view = View::new(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO);
        let frame = render_scene(
            SIZE,
            view,
            true,
            move |world| {
                let sphere = world
                    .resource_mut::<Assets<Mesh>>()
                    .add(Sphere::new(1.2).mesh().ico(5).unwrap());
                let material = toon(world, Color::WHITE, ToonShading::default());
                world.spawn((Mesh3d(sphere), material));
                for i in 0..count {
                    let angle = i as f32 / count.max(1) as f32 * core::f32::consts::TAU;
                    let at = Vec3::new(angle.cos() * 2.5, 1.0, angle.sin() * 2.5 + 1.0);
                    match i % 3 {
                        0 => world.spawn((
                            DirectionalLight {
                                illuminance: 150.0,
                                ..default()
                            },
                            Transform::from_translation(at).looking_at(Vec3::ZERO, Vec3::Y),
                        )),
                        1 => world.spawn((
                            PointLight {
                                intensity: 20_000.0,
                                shadow_maps_enabled: true,
                                ..default()
                            },
                            Transform::from_translation(at),
                        )),
                        _ => world.spawn((
                            SpotLight {
                                intensity: 20_000.0,
                                shadow_maps_enabled: true,
                                ..default()
                            },
                            Transform::from_translation(at).looking_at(Vec3::ZERO, Vec3::Y),
                        )),
                    };
                }
            },
            test_camera,
        );
        frame
            .save_png(out_path(&format!("toon_{count}_lights")))
            .unwrap();
        // The shadow colour is never black, so a NaN (stored as 0) would show.
        let sphere: Vec<_> = frame
            .rgba
            .chunks_exact(4)
            .filter(|p| !is_background(p))
            .collect();
        // The sphere covers about 3,800 of the 160 x 160 pixels; a quarter of that
        // proves it is drawn.
        assert!(sphere.len() > 1000, "{count} lights: the sphere is drawn");
        let black = sphere.iter().filter(|p| p[..3] == [0, 0, 0]).count();
        assert_eq!(black, 0, "{count} lights: {black} black (NaN) pixels");
    }
}

#[test]
fn texture_quantisation_matches_the_cpu_reference() {
    for levels in [4, 16] {
        check_quantisation(levels);
    }
}

fn check_quantisation(levels: u32) {
    use bevy_npr_ssao::toon::lab;
    const N: u32 = 64;
    let texture = crate::chart::hue_lightness_chart(N);
    let texels = texture.data.clone().unwrap();
    // A quad filling an orthographic view exactly, one texel per pixel; no light and a
    // white shadow colour, so the output is the quantised texture itself.
    let view = View {
        orthographic: Some(2.0),
        ..View::new(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO)
    };
    let frame = render_scene(
        UVec2::splat(N),
        view,
        true,
        move |world| {
            let image = world.resource_mut::<Assets<Image>>().add(texture);
            let quad = world
                .resource_mut::<Assets<Mesh>>()
                .add(Rectangle::new(2.0, 2.0));
            let material = world
                .resource_mut::<Assets<ToonMaterial>>()
                .add(ToonMaterial {
                    base: StandardMaterial {
                        base_color_texture: Some(image),
                        ..default()
                    },
                    extension: ToonShading {
                        texture_levels: Some(levels),
                        shadow_color: Color::WHITE,
                        ..default()
                    },
                });
            world.spawn((Mesh3d(quad), MeshMaterial3d(material)));
        },
        test_camera,
    );
    frame
        .save_png(out_path(&format!("toon_lab_quantized_{levels}")))
        .unwrap();
    // A texel whose L* lies within 0.2 of a band edge may fall either side on the GPU
    // (measured: GPU L* runs up to ~0.08 above the CPU's on llvmpipe; the 8-bit
    // texel's sRGB decode and float order differ); it must then match that band.
    let quantize_into = |linear: Vec3, lightness: f32| {
        let lab_colour = lab::linear_to_lab(linear);
        lab::lab_to_linear(Vec3::new(lightness, lab_colour.y, lab_colour.z))
            .to_array()
            .map(|c| (lab::linear_to_srgb_channel(c) * 255.0).round() as u8)
    };
    // The same quantisation by independent code, `bevy_color`'s `Laba`.
    let quantize_by_bevy = |linear: Vec3, lightness: f32| {
        let lab = Laba::from(LinearRgba::rgb(linear.x, linear.y, linear.z));
        let out = LinearRgba::from(Laba::new(lightness / 100.0, lab.a, lab.b, 1.0));
        let srgb = Srgba::from(out);
        [srgb.red, srgb.green, srgb.blue].map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8)
    };
    let mut worst = 0u8;
    let mut worst_bevy = 0u8;
    let mut at_edges = 0;
    for y in 0..N {
        for x in 0..N {
            let i = (4 * (y * N + x)) as usize;
            let srgb =
                Vec3::new(texels[i] as f32, texels[i + 1] as f32, texels[i + 2] as f32) / 255.0;
            let linear = Vec3::from(srgb.to_array().map(lab::srgb_to_linear_channel));
            let lightness = lab::linear_to_lab(linear).x;
            let got = frame.pixel(x, y);
            let difference =
                |expected: [u8; 3]| (0..3).map(|c| got[c].abs_diff(expected[c])).max().unwrap();
            let band = 100.0 / levels as f32;
            let mut candidates = vec![lab::quantize_lightness(lightness, levels)];
            let edge = (lightness / band).round() * band;
            if (lightness - edge).abs() < 0.2 {
                candidates.push(lab::quantize_lightness(edge - 0.1, levels));
                candidates.push(lab::quantize_lightness(edge + 0.1, levels));
            }
            let best = candidates
                .iter()
                .map(|&l| difference(quantize_into(linear, l)))
                .min()
                .unwrap();
            let best_bevy = candidates
                .iter()
                .map(|&l| difference(quantize_by_bevy(linear, l)))
                .min()
                .unwrap();
            worst_bevy = worst_bevy.max(best_bevy);
            at_edges += (candidates.len() > 1
                && difference(quantize_into(linear, candidates[0])) > 2)
                as u32;
            worst = worst.max(best);
        }
    }
    println!("{levels} levels: {at_edges} of 4096 texels took the other side of a band edge");
    println!(
        "{levels} levels: GPU vs CPU max difference {worst}/255, vs bevy_color's Laba \
         {worst_bevy}/255"
    );
    assert!(worst <= 2, "GPU and CPU quantisation differ by {worst}/255");
    // Bevy's white point differs from ours by 2e-4 (see `lab_matches_bevy_color`): at
    // most a byte more.
    assert!(
        worst_bevy <= 3,
        "GPU and bevy_color's quantisation differ by {worst_bevy}/255"
    );
}

#[test]
fn shadow_strength_zero_removes_the_shadow() {
    let luma = |frame: &Frame, view: View, p: Vec3| {
        let px = view.project(p, SIZE);
        frame.pixel(px.x, px.y)[1] as f32
    };
    let no_shadows = ToonLight {
        shadow_strength: 0.0,
        ..default()
    };
    // A directional light (mapped by Bevy's directional order).
    let sun = Vec3::new(2.0, 1.5, 0.0);
    let (with, view) = shadowed_floor_with(&[sun], None, None);
    let (without, _) = shadowed_floor_with(&[sun], Some(no_shadows), None);
    let shadow = shadow_point(sun);
    with.save_png(out_path("toon_sun_shadow")).unwrap();
    without
        .save_png(out_path("toon_sun_shadow_strength_0"))
        .unwrap();
    let (a, b) = (luma(&with, view, shadow), luma(&without, view, shadow));
    assert!(
        a < 0.8 * b,
        "directional: shadowed floor {a} with shadows, {b} without"
    );
    // A point light beside the box (mapped through Bevy's clustered-light index).
    let lamp = Vec3::new(1.6, 1.6, 0.0);
    // In the box's shadow, and near enough for the floor to be in the upper band there
    // (N.L > 1/2): in the lowest band a shadow changes nothing, by design.
    let floor_shadow = Vec3::new(-0.8, 0.0, 0.0);
    let (with, view) = shadowed_floor_with(&[], None, Some((lamp, None)));
    let (without, _) = shadowed_floor_with(&[], None, Some((lamp, Some(no_shadows))));
    with.save_png(out_path("toon_point_shadow")).unwrap();
    without
        .save_png(out_path("toon_point_shadow_strength_0"))
        .unwrap();
    let (a, b) = (
        luma(&with, view, floor_shadow),
        luma(&without, view, floor_shadow),
    );
    assert!(
        a < 0.8 * b,
        "point light: shadowed floor {a} with shadows, {b} without"
    );
}

/// The highlight and the rim light: a red highlight reddens the middle of a sphere lit
/// from the eye (where the half vector is the normal), a blue rim blues the pixels just
/// inside its silhouette, and neither shows anywhere without them (`None`).
#[test]
fn highlight_and_rim_show_where_they_belong() {
    let light = || vec![(Vec3::new(0.0, 0.0, 5.0), None)];
    // Dim enough that the lit middle stays below white, so red can show on it.
    let render = |shading| lit_sphere_with(shading, light(), 500.0);
    let plain = render(black_floor(3));
    let highlighted = render(ToonShading {
        specular: Some(ToonHighlight {
            color: Color::srgb(1.0, 0.0, 0.0),
            size: 0.1,
        }),
        ..black_floor(3)
    });
    let rimmed = render(ToonShading {
        rim: Some(ToonRim {
            color: Color::srgb(0.0, 0.0, 1.0),
            width: 0.3,
        }),
        ..black_floor(3)
    });
    highlighted.save_png(out_path("toon_highlight")).unwrap();
    rimmed.save_png(out_path("toon_rim")).unwrap();
    let middle = SIZE / 2;
    let rgb = |frame: &Frame, x: u32| {
        let p = frame.pixel(x, middle.y);
        IVec3::new(p[0] as i32, p[1] as i32, p[2] as i32)
    };
    // The last sphere pixel of the middle row, and two pixels inside it.
    let edge = (middle.x..SIZE.x)
        .take_while(|&x| !is_background(&plain.pixel(x, middle.y)))
        .last()
        .expect("the sphere covers the middle");
    let inside = edge - 2;
    let (plain_middle, plain_edge) = (rgb(&plain, middle.x), rgb(&plain, inside));
    println!(
        "middle {plain_middle} -> highlighted {}; rim pixel {plain_edge} -> {}",
        rgb(&highlighted, middle.x),
        rgb(&rimmed, inside)
    );
    assert!(
        plain_middle.x < 250,
        "the lit middle is not below white: {plain_middle}"
    );
    let reddening = |c: IVec3| c.x - c.y;
    let blueing = |c: IVec3| c.z - c.y;
    assert!(reddening(rgb(&highlighted, middle.x)) > reddening(plain_middle) + 20);
    assert!(blueing(rgb(&rimmed, inside)) > blueing(plain_edge) + 20);
    // Each stays where it belongs: no highlight at the rim, no rim in the middle.
    assert!(reddening(rgb(&highlighted, inside)) <= reddening(plain_edge) + 2);
    assert!(blueing(rgb(&rimmed, middle.x)) <= blueing(plain_middle) + 2);
}

/// A camera's prepasses (which `Ssao` and `Outlines` pull in) leave toon shading as it
/// is: without MSAA Bevy's fragment would load the normal from the prepass, whose
/// derivatives reach into other surfaces at edges, so the band, highlight and rim ramps
/// (their width follows `fwidth(N)`) light up along the box's edges (91/255 before the
/// fix). The light is placed so that the highlight lies on the box's top and the floor
/// beside it, and the rim's edge crosses the floor behind it: each shows in the frame.
/// With MSAA (where Bevy never loads the prepass normal) as a control.
#[test]
fn prepasses_leave_toon_shading_as_it_is() {
    let view = View::new(Vec3::new(3.0, 3.4, 3.8), Vec3::new(0.0, 0.3, 0.0));
    // The box top's direction to the eye mirrored about its normal: the highlight's
    // half vector is the top's normal there.
    let to_eye = (view.eye - Vec3::Y).normalize();
    let to_light = Vec3::new(-to_eye.x, to_eye.y, -to_eye.z);
    let highlight = ToonHighlight {
        size: 0.15,
        ..default()
    };
    let rim = ToonRim {
        width: 0.5,
        ..default()
    };
    let render =
        |specular: Option<ToonHighlight>, rim: Option<ToonRim>, msaa: Msaa, prepasses: bool| {
            let shading = ToonShading {
                specular,
                rim,
                ..default()
            };
            render_scene(
                UVec2::new(240, 240),
                view,
                true,
                |world| {
                    spawn_toon_box_on_floor(world, shading);
                    world.spawn((
                        DirectionalLight {
                            illuminance: 2_000.0,
                            ..default()
                        },
                        Transform::from_translation(to_light * 4.0).looking_at(Vec3::ZERO, Vec3::Y),
                    ));
                },
                |camera| {
                    test_camera(camera);
                    camera.insert(msaa);
                    if prepasses {
                        camera.insert((DepthPrepass, NormalPrepass));
                    }
                },
            )
        };
    let plain = render(None, None, Msaa::Off, false);
    let highlighted = render(Some(highlight), None, Msaa::Off, false);
    let rimmed = render(None, Some(rim), Msaa::Off, false);
    let (highlight_shows, rim_shows) = (
        max_difference(&plain, &highlighted),
        max_difference(&plain, &rimmed),
    );
    assert!(
        highlight_shows > 40 && rim_shows > 40,
        "the highlight ({highlight_shows}/255) and the rim ({rim_shows}/255) show in the frame"
    );
    for msaa in [Msaa::Off, Msaa::Sample4] {
        let both = |prepasses| render(Some(highlight), Some(rim), msaa, prepasses);
        let (without, with_prepasses) = (both(false), both(true));
        with_prepasses
            .save_png(out_path(&format!("toon_with_prepasses_{}", msaa.samples())))
            .unwrap();
        let difference = max_difference(&without, &with_prepasses);
        assert!(
            difference <= 1,
            "{} samples: the prepasses change toon shading by {difference}/255",
            msaa.samples()
        );
    }
}
