//! How the AO meets toon bands (`Ssao::apply`): multiplied in, darkening only light
//! that is not direct (`AmbientOnly`), or lowering whole bands (`BandShift`); other
//! materials multiplied whatever the mode; and a camera that does not ask for it
//! after one that does; switching modes, and two apps at once.

use bevy::{
    core_pipeline::prepass::{DepthPrepass, NormalPrepass},
    diagnostic::DiagnosticsStore,
    prelude::*,
    render::{diagnostic::RenderDiagnosticsPlugin, view::Msaa},
};
use bevy_npr_ssao::{
    headless::{Frame, HeadlessRenderer},
    memory::NprMemory,
    prelude::*,
};

use crate::common::*;
use crate::toon::{black_floor, is_background, spawn_toon_box_on_floor, test_camera, toon};

pub(crate) const SIZE: UVec2 = UVec2::new(240, 240);
/// The size of its AO at half resolution (`Ssao::default`).
pub(crate) const HALF_SIZE: UVec2 = UVec2::new(120, 120);
/// A square viewport away from the target's origin, for a camera that sees the crease
/// scene through it.
pub(crate) const VIEWPORT_AT: UVec2 = UVec2::new(50, 40);
pub(crate) const VIEWPORT_SIZE: UVec2 = UVec2::new(160, 160);

/// Seen from the +x, +z side: the box's +x and +z faces and the floor at both.
pub(crate) fn crease_view() -> View {
    View::new(Vec3::new(3.0, 3.4, 3.8), Vec3::new(0.0, 0.3, 0.0))
}

/// The light comes from +x and -z: the crease at the box's +x face is sun-lit, the one
/// at its +z face lies in the box's shadow.
const TOWARDS_LIGHT: Vec3 = Vec3::new(2.0, 2.0, -1.5);
/// Floor points just beside the box's +x face (sun-lit) and +z face (shadowed).
pub(crate) const SUNLIT_CREASE: Vec3 = Vec3::new(0.56, 0.0, -0.1);
const SHADOWED_CREASE: Vec3 = Vec3::new(-0.1, 0.0, 0.56);

fn sun(world: &mut World) {
    world.spawn((
        DirectionalLight {
            illuminance: 2_000.0,
            shadow_maps_enabled: true,
            ..default()
        },
        Transform::from_translation(TOWARDS_LIGHT).looking_at(Vec3::ZERO, Vec3::Y),
    ));
}

/// The white toon box on its floor (3 bands, the default grey-blue ambient) under the
/// sun, with `extra` spawned beside them, seen through `crease_view` by the test camera
/// with `camera_extra`.
pub(crate) fn render_creases(
    extra: impl FnOnce(&mut World),
    camera_extra: impl FnOnce(&mut EntityWorldMut),
) -> Frame {
    let _gpu = gpu_lock();
    render_or_panic(&mut crease_renderer(extra, false, |camera| {
        test_camera(camera);
        camera_extra(camera);
    }))
}

/// The crease scene with `ssao` (none: no AO) on a camera with `msaa`.
fn toon_creases(ssao: Option<Ssao>, msaa: Msaa) -> Frame {
    render_creases(
        |_| {},
        move |camera| {
            camera.insert(msaa);
            if let Some(ssao) = ssao {
                camera.insert(ssao);
            }
        },
    )
}

/// Mean sRGB bytes of the 3x3 pixels around a floor point.
pub(crate) fn bytes_at(frame: &Frame, point: Vec3) -> Vec3 {
    let pixel = crease_view().project(point, SIZE);
    let mut sum = Vec3::ZERO;
    for y in pixel.y - 1..=pixel.y + 1 {
        for x in pixel.x - 1..=pixel.x + 1 {
            let [r, g, b, _] = frame.pixel(x, y);
            sum += Vec3::new(r as f32, g as f32, b as f32);
        }
    }
    sum / 9.0
}

fn ambient_only(tint: Color) -> Ssao {
    Ssao {
        apply: AoApply::AmbientOnly,
        tint,
        ..default()
    }
}

/// `AmbientOnly`: a sun-lit crease is as bright as without AO (within 2/255) while the
/// same kind of crease in shadow darkens; the multiply darkens both. With MSAA too.
#[test]
fn ambient_only_keeps_a_sunlit_crease_and_darkens_a_shadowed_one() {
    for (msaa, name) in [(Msaa::Off, "off"), (Msaa::Sample4, "msaa4")] {
        let without = toon_creases(None, msaa);
        let multiplied = toon_creases(Some(Ssao::default()), msaa);
        let ambient = toon_creases(Some(ambient_only(Color::BLACK)), msaa);
        ambient
            .save_png(out_path(&format!("ao_apply_ambient_only_{name}")))
            .unwrap();
        multiplied
            .save_png(out_path(&format!("ao_apply_multiply_{name}")))
            .unwrap();
        let [lit_without, lit_multiplied, lit_ambient] =
            [&without, &multiplied, &ambient].map(|f| bytes_at(f, SUNLIT_CREASE));
        let [shade_without, shade_multiplied, shade_ambient] =
            [&without, &multiplied, &ambient].map(|f| bytes_at(f, SHADOWED_CREASE));
        println!(
            "{name}: sun-lit crease {lit_without} / multiply {lit_multiplied} / ambient-only \
             {lit_ambient}; shadowed {shade_without} / {shade_multiplied} / {shade_ambient}"
        );
        // The sun-lit crease is where the AO is: the multiply darkens it.
        assert!(
            lit_multiplied.element_sum() + 3.0 * 8.0 < lit_without.element_sum(),
            "{name}: the AO does not darken the sun-lit crease"
        );
        assert!(
            (lit_ambient - lit_without).abs().max_element() <= 2.0,
            "{name}: ambient-only changed the sun-lit crease: {lit_without} -> {lit_ambient}"
        );
        assert!(
            shade_ambient.element_sum() + 3.0 * 4.0 < shade_without.element_sum(),
            "{name}: ambient-only left the shadowed crease at {shade_ambient} ({shade_without} \
             without AO)"
        );
    }
}

/// With a tint, ambient-only occlusion darkens towards it: the shadowed crease turns
/// blue, the sun-lit one stays as without AO.
#[test]
fn ambient_only_darkens_towards_the_tint() {
    let without = toon_creases(None, Msaa::Off);
    let plain = toon_creases(Some(ambient_only(Color::BLACK)), Msaa::Off);
    let tinted = toon_creases(Some(ambient_only(Color::srgb(0.1, 0.25, 0.9))), Msaa::Off);
    tinted
        .save_png(out_path("ao_apply_ambient_only_tint"))
        .unwrap();
    let blueness = |c: Vec3| c.z / c.element_sum().max(1e-6);
    let (plain_shade, tinted_shade) = (
        bytes_at(&plain, SHADOWED_CREASE),
        bytes_at(&tinted, SHADOWED_CREASE),
    );
    println!("shadowed crease {plain_shade} -> {tinted_shade}");
    assert!(
        blueness(tinted_shade) > blueness(plain_shade) + 0.05,
        "tinted {tinted_shade} vs {plain_shade}"
    );
    let (lit_without, lit_tinted) = (
        bytes_at(&without, SUNLIT_CREASE),
        bytes_at(&tinted, SUNLIT_CREASE),
    );
    assert!(
        (lit_tinted - lit_without).abs().max_element() <= 2.0,
        "the tint reached the sun-lit crease: {lit_without} -> {lit_tinted}"
    );
}

/// A white toon sphere resting on a white toon floor, black ambient, 3 bands, under a
/// shadow-casting light from the upper left (`sphere_view`): every pixel's colour is a
/// band of it.
fn sphere_view() -> View {
    View::new(Vec3::new(0.0, 1.6, 4.0), Vec3::new(0.0, 0.7, 0.0))
}

fn sphere_on_floor(ssao: Option<Ssao>) -> Frame {
    render_scene(
        SIZE,
        sphere_view(),
        true,
        |world| {
            let sphere = world
                .resource_mut::<Assets<Mesh>>()
                .add(Sphere::new(1.0).mesh().ico(6).unwrap());
            let floor = world
                .resource_mut::<Assets<Mesh>>()
                .add(Plane3d::default().mesh().size(12.0, 12.0));
            let material = toon(world, Color::WHITE, black_floor(3));
            world.spawn((Mesh3d(floor), material.clone()));
            world.spawn((Mesh3d(sphere), material, Transform::from_xyz(0.0, 1.0, 0.0)));
            world.spawn((
                DirectionalLight {
                    illuminance: 2_000.0,
                    shadow_maps_enabled: true,
                    ..default()
                },
                Transform::from_xyz(-1.0, 2.5, 1.5).looking_at(Vec3::ZERO, Vec3::Y),
            ));
        },
        move |camera| {
            test_camera(camera);
            if let Some(ssao) = ssao {
                camera.insert(ssao);
            }
        },
    )
}

/// Green bytes of the scene's pixels (the background left out).
fn greens(frame: &Frame) -> Vec<u8> {
    let mut out = Vec::new();
    for y in 0..frame.size.y {
        for x in 0..frame.size.x {
            let p = frame.pixel(x, y);
            if !is_background(&p) {
                out.push(p[1]);
            }
        }
    }
    out
}

/// The levels of a frame without AO: green bytes that at least 1 % of the pixels have.
fn band_levels(frame: &Frame) -> Vec<u8> {
    let values = greens(frame);
    let mut histogram = [0usize; 256];
    for &g in &values {
        histogram[g as usize] += 1;
    }
    (0..=255u8)
        .filter(|&g| histogram[g as usize] * 100 >= values.len())
        .collect()
}

/// Fraction of the scene's pixels within 2 of one of `levels`.
fn on_levels(frame: &Frame, levels: &[u8]) -> f32 {
    let values = greens(frame);
    let on = values
        .iter()
        .filter(|&&g| levels.iter().any(|&l| g.abs_diff(l) <= 2))
        .count();
    on as f32 / values.len() as f32
}

/// `BandShift`: occlusion lowers pixels by whole bands, so the frame keeps the band
/// colours of the frame without AO (a few anti-aliased seams aside), and the crease
/// where the sphere meets the floor is darker. The multiply, for comparison, fills
/// the crease with colours between bands.
#[test]
fn band_shift_gives_only_band_colours() {
    let without = sphere_on_floor(None);
    let shifted = sphere_on_floor(Some(Ssao {
        apply: AoApply::BandShift,
        ..default()
    }));
    let multiplied = sphere_on_floor(Some(Ssao::default()));
    without
        .save_png(out_path("ao_apply_bands_without"))
        .unwrap();
    shifted.save_png(out_path("ao_apply_band_shift")).unwrap();
    let levels = band_levels(&without);
    let (shifted_on, multiplied_on) = (
        on_levels(&shifted, &levels),
        on_levels(&multiplied, &levels),
    );
    let changed = greens(&shifted)
        .iter()
        .zip(greens(&without))
        .filter(|(a, b)| a.abs_diff(*b) > 2)
        .count();
    println!(
        "levels without AO {levels:?}, with the shift {:?}; on those levels: band shift \
         {shifted_on:.4}, multiply {multiplied_on:.4}; pixels the shift changed: {changed}",
        band_levels(&shifted)
    );
    // Unlit, the floor's lit level, the sphere's three (one may be the floor's).
    assert!(
        (3..=5).contains(&levels.len()),
        "the frame without AO has levels {levels:?}"
    );
    assert!(
        changed > 100,
        "the band shift changed only {changed} pixels"
    );
    // Open floor, far from the sphere, is not occluded: not lowered.
    let open = sphere_view().project(Vec3::new(2.5, 0.0, 1.5), SIZE);
    assert_eq!(
        shifted.pixel(open.x, open.y),
        without.pixel(open.x, open.y),
        "open floor lowered"
    );
    // Counted: every level that 1 % of the shifted frame's pixels have is a band level.
    let shifted_levels = band_levels(&shifted);
    assert!(
        shifted_levels
            .iter()
            .all(|&l| levels.iter().any(|&band| l.abs_diff(band) <= 2)),
        "band shift levels {shifted_levels:?}, bands {levels:?}"
    );
    assert!(
        shifted_on > 0.97,
        "band shift: {shifted_on} of the pixels on band levels"
    );
    assert!(
        multiplied_on < shifted_on - 0.01,
        "the multiply ({multiplied_on}) keeps to the bands as well as the shift"
    );
}

/// Materials other than toon have their colour multiplied whatever `Ssao::apply` says:
/// a StandardMaterial crease under `AmbientOnly` is as dark as under `Multiply`.
#[test]
fn other_materials_are_multiplied_under_every_mode() {
    let view = View::new(Vec3::new(3.0, 2.5, 3.8), Vec3::new(0.0, 0.3, 0.0));
    let render = |ssao: Option<Ssao>| {
        render_scene(
            SIZE,
            view,
            true,
            |world| spawn_box_on_plane(world, 1.0, true),
            move |camera| {
                test_camera(camera);
                if let Some(ssao) = ssao {
                    camera.insert(ssao);
                }
            },
        )
    };
    let without = render(None);
    let multiplied = render(Some(Ssao::default()));
    let ambient = render(Some(ambient_only(Color::BLACK)));
    let crease = view.project(Vec3::new(0.56, 0.0, -0.1), SIZE);
    let [without, multiplied, ambient] =
        [&without, &multiplied, &ambient].map(|f| mean_rgb(f, crease, 1));
    println!("StandardMaterial crease: {without} / multiply {multiplied} / ambient-only {ambient}");
    assert!(multiplied.element_sum() < without.element_sum() * 0.9);
    assert!(
        (ambient - multiplied).abs().max_element() < 1.0 / 255.0,
        "{ambient} vs {multiplied}"
    );
}

/// The crease scene seen by a camera with `ssao`, drawn over what a first camera
/// (ambient-only AO, seen from `first_eye`) drew into the same target just before.
fn after_another_camera(first_eye: Vec3, ssao: Option<Ssao>) -> Frame {
    render_creases(
        |_| {},
        move |camera| {
            if let Some(ssao) = ssao {
                camera.insert(ssao);
            }
            let first = View::new(first_eye, crease_view().look_at);
            spawn_camera_before(
                camera,
                (
                    first.transform(),
                    first.projection(),
                    ambient_only(Color::BLACK),
                    Msaa::Off,
                ),
            );
        },
    )
}

/// The material AO is one texture for every camera: a camera without AO drawing after
/// one with ambient-only AO must not darken its toon meshes with the other's AO, and a
/// second ambient-only camera with another view must see its own.
#[test]
fn cameras_after_one_with_material_ao_read_their_own() {
    let eye = crease_view().eye;
    let without = toon_creases(None, Msaa::Off);
    let after = after_another_camera(eye, None);
    let (shade_without, shade_after) = (
        bytes_at(&without, SHADOWED_CREASE),
        bytes_at(&after, SHADOWED_CREASE),
    );
    assert!(
        (shade_after - shade_without).abs().max_element() <= 1.0,
        "the second camera's shadowed crease {shade_after}, without AO {shade_without}"
    );
    let alone = toon_creases(Some(ambient_only(Color::BLACK)), Msaa::Off);
    let mirrored = Vec3::new(-eye.x, eye.y, -eye.z);
    let second = after_another_camera(mirrored, Some(ambient_only(Color::BLACK)));
    let difference = max_difference(&alone, &second);
    assert!(
        difference <= 1,
        "an ambient-only camera after another (another view) differs from it alone by \
         {difference}/255"
    );
}

/// A blended toon mesh draws after the AO, as with the multiply: under `AmbientOnly`
/// it must not read the AO of the surface behind it. A half-transparent quad with a
/// bright ambient, in the box's shadow in front of the shadowed crease, looks the same
/// under both modes (the crease behind it does: in full shadow both darken it alike).
#[test]
fn blended_toon_meshes_take_no_material_ao() {
    let render = |ssao: Ssao| {
        render_creases(
            |world| {
                let quad = world
                    .resource_mut::<Assets<Mesh>>()
                    .add(Rectangle::new(1.0, 0.4));
                let glass = world
                    .resource_mut::<Assets<ToonMaterial>>()
                    .add(ToonMaterial {
                        base: StandardMaterial {
                            base_color: Color::srgba(0.9, 0.9, 0.9, 0.5),
                            alpha_mode: AlphaMode::Blend,
                            ..default()
                        },
                        extension: ToonShading {
                            shadow_color: Color::WHITE,
                            ..default()
                        },
                    });
                world.spawn((
                    Mesh3d(quad),
                    MeshMaterial3d(glass),
                    Transform::from_xyz(0.0, 0.2, 0.8),
                ));
            },
            move |camera| {
                camera.insert(ssao);
            },
        )
    };
    let multiplied = render(Ssao::default());
    let ambient = render(ambient_only(Color::BLACK));
    ambient
        .save_png(out_path("ao_apply_blended_ambient_only"))
        .unwrap();
    // Where the camera sees the shadowed crease through the quad.
    let (through_multiplied, through_ambient) = (
        bytes_at(&multiplied, SHADOWED_CREASE),
        bytes_at(&ambient, SHADOWED_CREASE),
    );
    println!("through the quad: multiply {through_multiplied}, ambient-only {through_ambient}");
    assert!(
        (through_ambient - through_multiplied).abs().max_element() <= 2.0,
        "the blended quad took the AO: {through_multiplied} -> {through_ambient}"
    );
}

/// `AssetEvent::<ToonMaterial>::Modified` seen by the game's world.
#[derive(Resource, Default)]
struct ModifiedToonMaterials(usize);

fn count_modified(
    mut events: MessageReader<AssetEvent<ToonMaterial>>,
    mut count: ResMut<ModifiedToonMaterials>,
) {
    count.0 += events
        .read()
        .filter(|event| matches!(event, AssetEvent::Modified { .. }))
        .count();
}

/// The crease scene's renderer (with time spans), not yet run: the toon box on its
/// floor under the sun, with `extra` spawned beside them; with `floats`, on an
/// `Rgba32Float` target; its camera with `camera_extra`.
pub(crate) fn crease_renderer(
    extra: impl FnOnce(&mut World),
    floats: bool,
    camera_extra: impl FnOnce(&mut EntityWorldMut),
) -> HeadlessRenderer {
    let mut renderer = renderer(SIZE);
    if floats {
        renderer = renderer.with_float_target();
    }
    renderer.app_mut().add_plugins(RenderDiagnosticsPlugin);
    spawn_view(
        &mut renderer,
        true,
        crease_view(),
        |world| {
            spawn_toon_box_on_floor(world, ToonShading::default());
            sun(world);
            extra(world);
        },
        camera_extra,
    );
    renderer
}

/// The crease scene's renderer as the test camera (`test_camera`) with `ssao` sees it.
fn test_crease_renderer(ssao: Option<Ssao>) -> HeadlessRenderer {
    crease_renderer(
        |_| {},
        false,
        move |camera| {
            test_camera(camera);
            if let Some(ssao) = ssao {
                camera.insert(ssao);
            }
        },
    )
}

pub(crate) fn render_or_panic(renderer: &mut HeadlessRenderer) -> Frame {
    renderer
        .render()
        .unwrap_or_else(|e| panic!("headless render failed: {e}"))
}

/// Whether the renderer's next frame runs the composite pass: its time span as the
/// CPU records it (under WebGL2 limits there are no GPU timestamps).
pub(crate) fn composite_runs(renderer: &mut HeadlessRenderer) -> bool {
    renderer.clear_timings();
    renderer
        .render_after(1)
        .unwrap_or_else(|e| panic!("headless render failed: {e}"));
    let store = renderer.app_mut().world().resource::<DiagnosticsStore>();
    let spans: Vec<&str> = store
        .iter()
        .filter(|diagnostic| diagnostic.average().is_some())
        .map(|diagnostic| diagnostic.path().as_str())
        .collect();
    assert!(
        spans.contains(&"render/main_opaque_pass_3d/elapsed_cpu"),
        "the renderer records time spans: {spans:?}"
    );
    spans.contains(&"render/npr/composite/elapsed_cpu")
}

/// The size of the shared material AO texture the renderer's last frame held.
pub(crate) fn material_ao_size(renderer: &mut HeadlessRenderer) -> UVec2 {
    let report = renderer.app_mut().world().resource::<NprMemory>().report();
    report
        .shared
        .iter()
        .find(|t| t.label == "npr_material_ao")
        .expect("the material AO texture is reported")
        .size
}

/// The material AO texture is allocated at the size of the camera's AO while a camera
/// with `Ssao` sees toon meshes, whatever its `AoApply` (switching between modes
/// reallocates nothing: the use texel says the mode), grows with it (full resolution),
/// never shrinks while one needs it (half resolution again reads its corner of the
/// larger texture), and drops to one texel of no occlusion while none does. On each
/// reallocation the toon materials bind the new one in the render world: each frame is
/// the one a fresh app with that camera draws, and the game's world sees no
/// `AssetEvent::Modified` for materials it never changed.
#[test]
fn material_ao_reallocation_rebinds_toon_materials_without_asset_events() {
    let ambient = ambient_only(Color::BLACK);
    let full = Ssao {
        resolution: AoResolution::Full,
        ..default()
    };
    let steps = [
        ("multiply", Some(Ssao::default()), HALF_SIZE),
        ("ambient-only", Some(ambient), HALF_SIZE),
        ("no AO", None, UVec2::ONE),
        ("ambient-only again", Some(ambient), HALF_SIZE),
        ("full resolution", Some(full), SIZE),
        ("multiply again", Some(Ssao::default()), SIZE),
    ];
    // Without `Ssao` the camera keeps the prepasses `Ssao` pulled in: so does the
    // fresh one.
    let fresh: Vec<Frame> = steps
        .iter()
        .map(|(_, ssao, _)| {
            let _gpu = gpu_lock();
            let mut renderer = crease_renderer(
                |_| {},
                false,
                |camera| {
                    test_camera(camera);
                    match ssao {
                        Some(ssao) => camera.insert(*ssao),
                        None => camera.insert((DepthPrepass, NormalPrepass)),
                    };
                },
            );
            render_or_panic(&mut renderer)
        })
        .collect();
    // The three cameras draw the shadowed crease differently, so a frame that kept
    // the old texture, mode (or none) is told apart below.
    assert!(max_difference(&fresh[0], &fresh[1]) > 8);
    assert!(max_difference(&fresh[0], &fresh[2]) > 8);
    assert!(max_difference(&fresh[1], &fresh[2]) > 8);

    let _gpu = gpu_lock();
    let mut renderer = test_crease_renderer(Some(Ssao::default()));
    renderer
        .app_mut()
        .init_resource::<ModifiedToonMaterials>()
        .add_systems(Last, count_modified);
    for ((name, ssao, size), expected) in steps.iter().zip(&fresh) {
        let world = renderer.app_mut().world_mut();
        let camera = world
            .query_filtered::<Entity, With<Camera3d>>()
            .single(world)
            .unwrap();
        match ssao {
            Some(ssao) => world.entity_mut(camera).insert(*ssao),
            None => world.entity_mut(camera).remove::<Ssao>(),
        };
        let frame = render_or_panic(&mut renderer);
        if *name == "ambient-only again" {
            frame
                .save_png(out_path("ao_apply_reallocated_ambient_only"))
                .unwrap();
        }

        assert_eq!(material_ao_size(&mut renderer), *size, "{name}");
        let difference = max_difference(&frame, expected);
        assert!(
            difference <= 1,
            "{name}: {difference}/255 from a fresh app with that camera"
        );
    }
    let modified = renderer
        .app_mut()
        .world()
        .resource::<ModifiedToonMaterials>()
        .0;
    assert_eq!(
        modified, 0,
        "AssetEvent::<ToonMaterial>::Modified sent {modified} times"
    );
}

/// Two apps rendering at once in one process, one with ambient-only AO and one with the
/// multiply (both drawn by the toon materials, each app with its own material AO
/// texture), each draw what they draw alone: no state of one reaches the other's
/// materials.
#[test]
fn two_apps_at_once_render_as_each_alone() {
    let alone_ambient = toon_creases(Some(ambient_only(Color::BLACK)), Msaa::Off);
    let alone_multiplied = toon_creases(Some(Ssao::default()), Msaa::Off);
    let _gpu = gpu_lock();
    let (ambient, multiplied) = std::thread::scope(|scope| {
        let ambient = scope
            .spawn(|| render_or_panic(&mut test_crease_renderer(Some(ambient_only(Color::BLACK)))));
        let multiplied =
            scope.spawn(|| render_or_panic(&mut test_crease_renderer(Some(Ssao::default()))));
        (ambient.join().unwrap(), multiplied.join().unwrap())
    });
    for (name, frame, alone) in [
        ("ambient-only", &ambient, &alone_ambient),
        ("multiply", &multiplied, &alone_multiplied),
    ] {
        let difference = max_difference(frame, alone);
        assert!(
            difference <= 1,
            "{name}: {difference}/255 from the same app rendering alone"
        );
    }
}
