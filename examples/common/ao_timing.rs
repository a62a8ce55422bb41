//! Switching a camera between our SSAO and Bevy's, and timing the AO passes on the
//! GPU: shared by `tradeoff` and `ao_cost`.

use bevy::{
    pbr::{ScreenSpaceAmbientOcclusion, ScreenSpaceAmbientOcclusionQualityLevel},
    prelude::*,
};
use bevy_npr_ssao::{headless::HeadlessRenderer, prelude::*};

/// The render time spans of our AO passes up to the blurred AO (the composite that
/// applies it is left out, as Bevy's use of its AO inside the lit pass is).
pub const OUR_AO_SPANS: [&str; 4] = ["npr/gbuffer", "npr/ssao", "npr/temporal", "npr/blur"];
/// The render time span of Bevy's SSAO.
pub const BEVY_AO_SPANS: [&str; 1] = ["ssao"];

/// Our `ssao` on the camera (with `TemporalAo::default()` when `temporal`), Bevy's off.
pub fn use_ours(camera: &mut EntityWorldMut, ssao: Ssao, temporal: bool) {
    camera.remove::<ScreenSpaceAmbientOcclusion>();
    camera.insert(ssao);
    if temporal {
        camera.insert(TemporalAo::default());
    } else {
        camera.remove::<TemporalAo>();
    }
}

/// Bevy's SSAO at `quality` on the camera, ours off.
pub fn use_bevy(camera: &mut EntityWorldMut, quality: ScreenSpaceAmbientOcclusionQualityLevel) {
    camera.remove::<(Ssao, TemporalAo)>();
    camera.insert(ScreenSpaceAmbientOcclusion {
        quality_level: quality,
        ..default()
    });
}

/// Runs `frames` frames (after forgetting earlier timings) and returns the sum of the
/// mean GPU milliseconds of `spans` over them.
pub fn time_ao_passes(renderer: &mut HeadlessRenderer, frames: u32, spans: &[&str]) -> f64 {
    renderer.clear_timings();
    for _ in 0..frames {
        renderer.update().unwrap_or_else(|e| panic!("{e}"));
    }
    renderer
        .gpu_timings()
        .into_iter()
        .filter(|(span, _)| spans.contains(&span.as_str()))
        .map(|(_, ms)| ms)
        .sum()
}
