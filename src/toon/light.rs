//! Per-light toon settings, and the mapping from light entities to the index the
//! toon shader sees each light at.

use bevy::{
    asset::{RenderAssetUsages, uuid_handle},
    pbr::{
        ExtractedDirectionalLight, ExtractedPointLight, GlobalClusterableObjectMeta,
        MAX_DIRECTIONAL_LIGHTS,
    },
    prelude::*,
    render::{
        Render, RenderApp, RenderSystems,
        extract_component::{ExtractComponent, ExtractComponentPlugin},
        render_asset::RenderAssets,
        renderer::RenderQueue,
        storage::{GpuShaderBuffer, ShaderBuffer},
    },
};

/// Toon settings of one `DirectionalLight`, `PointLight` or `SpotLight`. Lights without
/// it take part in banding with the material's band count and full shadows.
#[derive(Component, ExtractComponent, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Component, Default, Debug, Clone, PartialEq)]
pub struct ToonLight {
    /// Quantise this light's diffuse term into bands (`true`), or add it smoothly
    /// (`false`, e.g. for a soft fill light).
    pub banded: bool,
    /// Band count for this light instead of the material's `bands`, `1..=16`.
    pub bands: Option<u32>,
    /// How much this light's shadows darken, `0..=1`: 0 ignores them, 1 drops
    /// shadowed surfaces to the lowest band.
    pub shadow_strength: f32,
}

impl Default for ToonLight {
    fn default() -> Self {
        Self {
            banded: true,
            bands: None,
            shadow_strength: 1.0,
        }
    }
}

impl ToonLight {
    /// Shader encoding: (banded, bands or 0 for the material's, shadow strength, 0).
    fn encode(settings: Option<&ToonLight>) -> [f32; 4] {
        let s = settings.copied().unwrap_or_default();
        let strength = if s.shadow_strength.is_finite() {
            s.shadow_strength.clamp(0.0, 1.0)
        } else {
            1.0
        };
        let bands = s
            .bands
            .map_or(0.0, |b| b.clamp(1, super::ToonShading::MAX_BANDS) as f32);
        [s.banded as u32 as f32, bands, strength, 0.0]
    }
}

/// Slots of directional lights, in the order Bevy uploads them.
const DIRECTIONAL_SLOTS: usize = MAX_DIRECTIONAL_LIGHTS;

/// `DIRECTIONAL_SLOTS` for `toon.wgsl`, where the clustered lights' slots begin.
pub(crate) fn directional_slots_def() -> bevy::shader::ShaderDefVal {
    bevy::shader::ShaderDefVal::UInt("TOON_DIRECTIONAL_SLOTS".into(), DIRECTIONAL_SLOTS as u32)
}
/// Slots of clustered (point and spot) lights, by their clusterable-object index;
/// lights beyond this use the defaults.
const CLUSTERED_SLOTS: usize = 256;

/// The buffer every [`ToonMaterial`](super::ToonMaterial) reads light settings from:
/// `DIRECTIONAL_SLOTS` entries by directional-light index, then clustered lights by
/// their index in Bevy's clustered-light array.
pub const TOON_LIGHTS_BUFFER: Handle<ShaderBuffer> =
    uuid_handle!("5b1f3e0a-6c1d-4d0e-9a53-9c3f0f7d2b61");

pub(crate) struct ToonLightPlugin;

impl Plugin for ToonLightPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins(ExtractComponentPlugin::<ToonLight>::default());
        let defaults = encode_all(&[ToonLight::encode(None); DIRECTIONAL_SLOTS + CLUSTERED_SLOTS]);
        // Written in the render world every frame; the main world never reads it.
        let buffer = ShaderBuffer::new(&defaults, RenderAssetUsages::RENDER_WORLD);
        let _ = app
            .world_mut()
            .resource_mut::<Assets<ShaderBuffer>>()
            .insert(&TOON_LIGHTS_BUFFER, buffer);
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app.add_systems(
            Render,
            write_toon_lights
                .in_set(RenderSystems::PrepareResources)
                .after(bevy::pbr::prepare_lights),
        );
    }
}

fn encode_all(entries: &[[f32; 4]]) -> Vec<u8> {
    entries
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect()
}

/// Builds the per-index settings. Directional lights are ordered as Bevy's
/// `prepare_lights` orders them (volumetric, then shadow-mapped, then by entity);
/// clustered lights use Bevy's own entity -> index map, so the mapping stays right when
/// lights are added, removed or reordered.
fn write_toon_lights(
    buffers: Res<RenderAssets<GpuShaderBuffer>>,
    queue: Res<RenderQueue>,
    directional: Query<(Entity, &ExtractedDirectionalLight, Option<&ToonLight>)>,
    clustered: Query<(Entity, &ToonLight), With<ExtractedPointLight>>,
    meta: Res<GlobalClusterableObjectMeta>,
) {
    let Some(gpu) = buffers.get(&TOON_LIGHTS_BUFFER) else {
        return;
    };
    let mut entries = vec![ToonLight::encode(None); DIRECTIONAL_SLOTS + CLUSTERED_SLOTS];
    let mut lights: Vec<_> = directional.iter().collect();
    lights.sort_by_key(|(entity, light, _)| (light.volumetric, light.shadow_maps_enabled, *entity));
    for (slot, (_, _, toon)) in entries.iter_mut().zip(lights) {
        *slot = ToonLight::encode(toon);
    }
    for (entity, toon) in &clustered {
        if let Some(&index) = meta.entity_to_index.get(&entity)
            && index < CLUSTERED_SLOTS
        {
            entries[DIRECTIONAL_SLOTS + index] = ToonLight::encode(Some(toon));
        }
    }
    queue.write_buffer(&gpu.buffer, 0, &encode_all(&entries));
}
