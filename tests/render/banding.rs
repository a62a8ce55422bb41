//! Stage 5's other bandings: a ramp image in place of uniform bands, and the summed
//! light of several lights banded as one (`ToonBanding::Summed`).

use bevy::{
    asset::RenderAssetUsages,
    prelude::*,
    render::render_resource::{Extent3d, TextureDimension, TextureFormat},
};
use bevy_npr_ssao::{headless::Frame, prelude::*};

use crate::common::*;
use crate::toon::{
    SIZE, black_floor, is_background, levels, lit_sphere, lit_sphere_with, spawn_toon_box_on_floor,
};

/// A `width`x1 image of `texels` (RGBA bytes) in `format`.
fn ramp_image(world: &mut World, format: TextureFormat, texels: &[[u8; 4]]) -> Handle<Image> {
    let image = Image::new(
        Extent3d {
            width: texels.len() as u32,
            height: 1,
            depth_or_array_layers: 1,
        },
        TextureDimension::D2,
        texels.concat(),
        format,
        RenderAssetUsages::default(),
    );
    world.resource_mut::<Assets<Image>>().add(image)
}

/// The light comes from the upper left: the lower right of the sphere is unlit.
const UPPER_LEFT: Vec3 = Vec3::new(-1.0, 1.0, 1.0);

/// The sphere under one light with a material whose ramp is built by `ramp` in the
/// scene's world.
fn ramped_sphere(ramp: impl FnOnce(&mut World) -> Handle<Image> + Send + Sync + 'static) -> Frame {
    let view = View::new(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO);
    render_scene(
        SIZE,
        view,
        true,
        move |world| {
            let ramp = ramp(world);
            let sphere = world
                .resource_mut::<Assets<Mesh>>()
                .add(Sphere::new(1.2).mesh().ico(6).unwrap());
            let material = crate::toon::toon(
                world,
                Color::WHITE,
                ToonShading {
                    ramp: Some(ramp),
                    ..black_floor(3)
                },
            );
            world.spawn((Mesh3d(sphere), material));
            world.spawn((
                DirectionalLight {
                    illuminance: 2_000.0,
                    ..default()
                },
                Transform::from_translation(UPPER_LEFT).looking_at(Vec3::ZERO, Vec3::Y),
            ));
        },
        crate::toon::test_camera,
    )
}

#[test]
fn a_three_colour_ramp_gives_those_three_colours_on_a_lit_sphere() {
    let frame = ramped_sphere(|world| {
        ramp_image(
            world,
            TextureFormat::Rgba8UnormSrgb,
            &[[255, 0, 0, 255], [0, 255, 0, 255], [0, 0, 255, 255]],
        )
    });
    frame.save_png(out_path("toon_ramp_three_colours")).unwrap();
    // Per pure colour (one channel lit, the others 0): pixel count, sum of x, and the
    // lit channel's values.
    let mut pure = [
        (0u32, 0u64, Vec::new()),
        (0, 0, Vec::new()),
        (0, 0, Vec::new()),
    ];
    let (mut sphere, mut mixed) = (0u32, 0u32);
    for y in 0..SIZE.y {
        for x in 0..SIZE.x {
            let p = frame.pixel(x, y);
            if is_background(&p) {
                continue;
            }
            sphere += 1;
            let lit: Vec<usize> = (0..3).filter(|&c| p[c] > 2).collect();
            match lit[..] {
                [c] => {
                    pure[c].0 += 1;
                    pure[c].1 += x as u64;
                    pure[c].2.push(p[c]);
                }
                _ => mixed += 1,
            }
        }
    }
    for (c, (count, _, _)) in pure.iter().enumerate() {
        assert!(
            *count * 20 >= sphere,
            "ramp colour {c}: {count} of {sphere} sphere pixels"
        );
    }
    // Only the anti-aliased seams between texels mix two colours.
    assert!(
        mixed * 100 <= sphere * 6,
        "{mixed} of {sphere} pixels are not one of the ramp's colours"
    );
    // Each colour is its texel under the same light: one byte value throughout.
    let values: Vec<(u8, u8)> = pure
        .iter()
        .map(|(_, _, v)| (*v.iter().min().unwrap(), *v.iter().max().unwrap()))
        .collect();
    let all: Vec<u8> = values.iter().flat_map(|&(lo, hi)| [lo, hi]).collect();
    // Not saturated, or every colour would read 255 whatever the ramp.
    assert!(*all.iter().max().unwrap() < 250, "{values:?}");
    assert!(
        all.iter().max().unwrap() - all.iter().min().unwrap() <= 2,
        "the three colours are not equally bright: {values:?}"
    );
    // The first texel is the unlit side (lower right), the last faces the light.
    let mean_x = |c: usize| pure[c].1 as f32 / pure[c].0 as f32;
    assert!(
        mean_x(2) < mean_x(1) && mean_x(1) < mean_x(0),
        "ramp order across the sphere: {:?}",
        [mean_x(0), mean_x(1), mean_x(2)]
    );
}

#[test]
fn an_unusable_ramp_is_ignored_with_a_warning() {
    // An integer image cannot be read as `texture_2d<f32>`: binding it would be a wgpu
    // validation error. The material draws its uniform bands instead.
    let _ = take_warnings();
    let frame = ramped_sphere(|world| {
        ramp_image(
            world,
            TextureFormat::Rgba8Uint,
            &[[1, 0, 0, 1], [0, 1, 0, 1]],
        )
    });
    let warnings = take_warnings();
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("ToonShading::ramp is ignored")),
        "{warnings:#?}"
    );
    assert_eq!(levels(&frame, 0..SIZE.x).len(), 3, "three uniform bands");
}

#[test]
fn summed_banding_gives_bands_levels_under_two_lights() {
    // Two equal lights 60 degrees apart light overlapping halves of the sphere.
    let lights = || {
        vec![
            (Vec3::new(-0.5, 0.3, 1.0), None),
            (Vec3::new(0.5, 0.3, 1.0), None),
        ]
    };
    let per_light = lit_sphere_with(black_floor(3), lights(), 1_000.0);
    per_light
        .save_png(out_path("toon_two_lights_per_light"))
        .unwrap();
    let found = levels(&per_light, 0..SIZE.x);
    assert!(
        found.len() > 3,
        "per light, the overlap adds levels: {found:?}"
    );
    let summed = ToonShading {
        banding: ToonBanding::Summed,
        ..black_floor(3)
    };
    let frame = lit_sphere_with(summed, lights(), 1_000.0);
    frame.save_png(out_path("toon_two_lights_summed")).unwrap();
    let found = levels(&frame, 0..SIZE.x);
    assert_eq!(found.len(), 3, "summed: levels {found:?}");
    // One light alone bands as it does per light: the sum of one is that light.
    let one = vec![(UPPER_LEFT, None)];
    let alone = lit_sphere(
        ToonShading {
            banding: ToonBanding::Summed,
            ..black_floor(3)
        },
        one.clone(),
    );
    let per_light = lit_sphere(black_floor(3), one);
    let worst = alone
        .rgba
        .iter()
        .zip(&per_light.rgba)
        .map(|(a, b)| a.abs_diff(*b))
        .max();
    // (N.L weighted by the light's luminance, then divided by it: an ulp apart.)
    assert!(
        worst <= Some(1),
        "one light, summed vs per light: {worst:?}"
    );
}

/// A white two-band toon floor with a box on it under a shadow-casting sun, seen from
/// above, with `filter`.
fn shadow_edge(filter: ToonShadowFilter) -> Frame {
    let view = View::new(Vec3::new(0.0, 6.0, 0.5), Vec3::ZERO);
    render_scene(
        SIZE,
        view,
        true,
        move |world| {
            spawn_toon_box_on_floor(
                world,
                ToonShading {
                    shadow_filter: filter,
                    ..black_floor(2)
                },
            );
            world.spawn((
                DirectionalLight {
                    illuminance: 2_000.0,
                    shadow_maps_enabled: true,
                    ..default()
                },
                Transform::from_xyz(2.0, 3.0, 1.0).looking_at(Vec3::ZERO, Vec3::Y),
            ));
        },
        crate::toon::test_camera,
    )
}

#[test]
fn hard_shadows_have_a_narrower_edge_than_the_camera_filter() {
    // Two bands: the lit floor is the upper, the shadowed floor the lower; pixels
    // between them are the shadow's soft edge.
    let between = |frame: &Frame| {
        let greys: Vec<u8> = frame.rgba.chunks_exact(4).map(|p| p[1]).collect();
        let (lo, hi) = (*greys.iter().min().unwrap(), *greys.iter().max().unwrap());
        let soft = greys
            .iter()
            .filter(|&&g| g > lo.saturating_add(8) && g < hi.saturating_sub(8))
            .count();
        (lo, hi, soft)
    };
    let hard = shadow_edge(ToonShadowFilter::Hard);
    hard.save_png(out_path("toon_shadow_hard")).unwrap();
    let camera = shadow_edge(ToonShadowFilter::Camera);
    camera.save_png(out_path("toon_shadow_camera")).unwrap();
    let (hard_lo, hard_hi, hard_soft) = between(&hard);
    let (lo, hi, camera_soft) = between(&camera);
    println!("soft-edge pixels: hard {hard_soft}, camera filter {camera_soft}");
    // The same two levels, a shadow in both, and a narrower edge with one sample.
    assert_eq!((hard_lo, hard_hi), (lo, hi));
    assert!(
        hi as u32 > lo as u32 + 50,
        "a visible shadow: levels {lo} and {hi}"
    );
    assert!(
        hard_soft * 3 < camera_soft * 2,
        "soft-edge pixels: hard {hard_soft}, camera filter {camera_soft}"
    );
}
