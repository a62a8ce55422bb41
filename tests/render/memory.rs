//! What `NprMemory` reports of a camera's textures, against what each stage's
//! documentation says it allocates (written here by hand: formats from the stages'
//! docs, sizes from the target), and that removing the components frees them.

use bevy::prelude::*;
use bevy_npr_ssao::{
    headless::HeadlessRenderer,
    memory::{MemoryReport, NprMemory, NprTexture},
    prelude::*,
};

use crate::common::*;
use crate::toon::spawn_toon_box_on_floor;

const SIZE: UVec2 = UVec2::new(96, 64);
/// The AO textures' size at half resolution.
const HALF: UVec2 = UVec2::new(48, 32);

/// (label, bytes per texel, size) of a texture the docs promise.
type Expected = (&'static str, u64, UVec2);

fn texels(size: UVec2) -> u64 {
    u64::from(size.x) * u64::from(size.y)
}

/// The reported textures as (label, bytes per texel, size), sorted by label.
fn described(textures: &[NprTexture]) -> Vec<Expected> {
    let mut out: Vec<Expected> = textures
        .iter()
        .map(|t| {
            assert_eq!(t.mip_levels, 1, "{}", t.label);
            (t.label, t.bytes() / texels(t.size), t.size)
        })
        .collect();
    out.sort_by_key(|e| e.0);
    out
}

fn sorted(mut expected: Vec<Expected>) -> Vec<Expected> {
    expected.sort_by_key(|e| e.0);
    expected
}

/// The box on its floor (`StandardMaterial`, or with `toon` a `ToonMaterial`) and a
/// camera with `components`, rendered until it settles.
fn settled_camera(components: impl Bundle, toon: bool) -> (HeadlessRenderer, Entity) {
    let mut renderer = renderer(SIZE);
    let mut camera = None;
    spawn_view(
        &mut renderer,
        true,
        View::new(Vec3::new(2.0, 1.6, 2.4), Vec3::new(0.0, 0.3, 0.0)),
        |world| {
            if toon {
                spawn_toon_box_on_floor(world, ToonShading::default());
            } else {
                spawn_box_on_plane(world, 1.0, true);
            }
        },
        |entity| {
            entity.insert(components);
            camera = Some(entity.id());
        },
    );
    renderer.render().expect("renders");
    (renderer, camera.unwrap())
}

/// The last frame's report.
fn report_of(renderer: &mut HeadlessRenderer) -> MemoryReport {
    renderer.app_mut().world().resource::<NprMemory>().report()
}

/// The camera's report once the frame settles, with `components` on it, over the
/// `StandardMaterial` box (`toon`: the toon box).
fn report(components: impl Bundle, toon: bool) -> (MemoryReport, Entity) {
    let _gpu = gpu_lock();
    let (mut renderer, camera) = settled_camera(components, toon);
    (report_of(&mut renderer), camera)
}

/// `Ssao::high()`: at half resolution the G-buffer (`Rg32Uint`, 8 bytes) and the raw
/// and box-blurred AO (`R8Unorm`); `TemporalAo` adds the accumulated AO (`R8Unorm`) and
/// two `Rg32Uint` histories at the AO's size; `Outlines::default()` the edge flags in
/// 2x2 blocks (`R32Uint`, half the target's size; its lines are narrow enough for the
/// direct pass: no distance texture), `Rg32Uint` with a width falloff. Nothing is shared while no camera applies its AO in
/// toon materials (one `Rg32Uint` texel of no occlusion and the `Rgba8Unorm` use
/// texel), even under `AmbientOnly` while the camera sees no toon mesh; a camera that
/// sees only toon meshes has them apply it, under `Multiply` too: its AO texels with
/// their depths and normals (`Rg32Uint`) at the AO's size, half the target's.
#[test]
fn reported_textures_are_the_documented_ones() {
    let ao = vec![
        ("npr_gbuffer", 8, HALF),
        ("npr_raw_ao", 1, HALF),
        ("npr_blurred_ao", 1, HALF),
    ];
    let (high, camera) = report(Ssao::high(), false);
    assert_eq!(described(&high.cameras[&camera]), sorted(ao.clone()));
    assert_eq!(
        high.camera_bytes(camera),
        8 * texels(HALF) + 2 * texels(HALF)
    );
    let unused = [
        ("npr_material_ao", 8, UVec2::ONE),
        ("npr_material_ao_use", 4, UVec2::ONE),
    ];
    assert_eq!(
        described(&high.shared),
        unused,
        "the material AO's white texel"
    );
    let (ambient, _) = report(
        Ssao {
            apply: AoApply::AmbientOnly,
            ..Ssao::high()
        },
        false,
    );
    assert_eq!(
        described(&ambient.shared),
        unused,
        "AmbientOnly with no toon mesh in view"
    );

    let (all, camera) = report(
        (Ssao::high(), TemporalAo::default(), Outlines::default()),
        false,
    );
    let mut everything = ao;
    everything.extend([
        ("npr_temporal_ao", 1, HALF),
        ("npr_ao_history_a", 8, HALF),
        ("npr_ao_history_b", 8, HALF),
        ("npr_outline_edges", 4, HALF),
    ]);
    assert_eq!(described(&all.cameras[&camera]), sorted(everything));
    let per_pixel = all.camera_bytes(camera) as f64 / texels(SIZE) as f64;
    println!("high() + TemporalAo + Outlines::default(): {per_pixel:.2} bytes a pixel");

    // With a width falloff the blocks hold each pixel's width scale too (`Rg32Uint`).
    let (thinning, camera) = report(
        Outlines {
            width_falloff: Some(WidthFalloff::default()),
            ..default()
        },
        false,
    );
    assert_eq!(
        described(&thinning.cameras[&camera]),
        [("npr_outline_edges", 8, HALF)]
    );

    // A camera whose toon materials apply its AO: the shared texture at its AO's size.
    let drawn = [
        ("npr_material_ao", 8, HALF),
        ("npr_material_ao_use", 4, UVec2::ONE),
    ];
    for apply in [AoApply::Multiply, AoApply::AmbientOnly, AoApply::BandShift] {
        let (toon, _) = report(
            Ssao {
                apply,
                ..Ssao::high()
            },
            true,
        );
        assert_eq!(described(&toon.shared), drawn, "{apply:?}");
    }
}

/// Removing the components frees their textures: the camera reports none (that the
/// view keeps none of the stages' components is `lifecycle.rs`'s test).
#[test]
fn removed_components_leave_no_textures() {
    let _gpu = gpu_lock();
    let (mut renderer, camera) = settled_camera(
        (Ssao::high(), TemporalAo::default(), Outlines::default()),
        false,
    );
    assert!(report_of(&mut renderer).camera_bytes(camera) > 0);
    renderer
        .app_mut()
        .world_mut()
        .entity_mut(camera)
        .remove::<(Ssao, TemporalAo, Outlines)>();
    for _ in 0..2 {
        renderer.update().expect("updates");
    }
    assert_eq!(
        report_of(&mut renderer).camera_bytes(camera),
        0,
        "textures left after removal"
    );
}
