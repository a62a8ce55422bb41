//! Per-light toon settings, and the mapping from light entities to the index the
//! toon shader sees each light at.

use crate::validation::{Fixes, Sanitize, warn_when_invalid};
use bevy::{
    pbr::{
        ExtractedDirectionalLight, ExtractedPointLight, GlobalClusterableObjectMeta,
        MAX_DIRECTIONAL_LIGHTS,
    },
    prelude::*,
    render::{
        Render, RenderApp, RenderStartup, RenderSystems,
        extract_component::{ExtractComponent, ExtractComponentPlugin},
        render_resource::{Buffer, ShaderType, UniformBuffer},
        renderer::{RenderDevice, RenderQueue},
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
        let (s, _) = settings.copied().unwrap_or_default().sanitized();
        let bands = s.bands.map_or(0.0, |b| b as f32);
        [s.banded as u32 as f32, bands, s.shadow_strength, 0.0]
    }
}

/// A band override clamps to `1..=16`; a shadow strength that is not a number falls
/// back to 1, one out of range clamps to `0..=1`.
impl Sanitize for ToonLight {
    fn sanitized(&self) -> (Self, Vec<&'static str>) {
        let (mut out, mut fixes) = (*self, Fixes::default());
        if let Some(bands) = &mut out.bands {
            fixes.count("bands", bands, 1, super::ToonShading::MAX_BANDS);
        }
        let strength = &mut out.shadow_strength;
        fixes.float(
            "shadow_strength",
            strength,
            0.0,
            1.0,
            ToonLight::default().shadow_strength,
        );
        (out, fixes.0)
    }
}

/// Slots of directional lights, in the order Bevy uploads them.
const DIRECTIONAL_SLOTS: usize = MAX_DIRECTIONAL_LIGHTS;
/// Slots of clustered (point and spot) lights, by their clusterable-object index;
/// lights beyond this use the defaults. More than the 204 clustered lights Bevy binds
/// on WebGL2-class devices, and small enough for their 16 KiB uniform limit.
const CLUSTERED_SLOTS: usize = 256;
const SLOTS: usize = DIRECTIONAL_SLOTS + CLUSTERED_SLOTS;

/// `toon.wgsl`'s view of the table's size: where the clustered lights' slots begin,
/// and how many slots there are.
pub(crate) fn shader_defs() -> [bevy::shader::ShaderDefVal; 2] {
    use bevy::shader::ShaderDefVal::UInt;
    [
        UInt("TOON_DIRECTIONAL_SLOTS".into(), DIRECTIONAL_SLOTS as u32),
        UInt("TOON_LIGHT_SLOTS".into(), SLOTS as u32),
    ]
}

/// GPU layout of the table; matches `ToonLights` in `toon.wgsl`. Each slot is
/// (banded, bands or 0 for the material's, shadow strength, 0): directional lights
/// first, by index, then clustered lights by their index in Bevy's clustered-light
/// array.
#[derive(ShaderType)]
pub struct ToonLightSlots {
    slots: [Vec4; SLOTS],
}

/// The uniform buffer every [`ToonMaterial`](super::ToonMaterial) reads light settings
/// from, rewritten every frame. One for all materials, so a light's settings are
/// uploaded once, not once per material.
#[derive(Resource)]
pub struct ToonLightTable(UniformBuffer<ToonLightSlots>);

impl ToonLightTable {
    pub(crate) fn buffer(&self) -> &Buffer {
        self.0.buffer().expect("written at startup")
    }
}

pub(crate) struct ToonLightPlugin;

impl Plugin for ToonLightPlugin {
    fn build(&self, app: &mut App) {
        app.register_type::<ToonLight>()
            .add_plugins(ExtractComponentPlugin::<ToonLight>::default());
        warn_when_invalid::<ToonLight>(app);
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .add_systems(RenderStartup, init_toon_light_table)
            .add_systems(
                Render,
                write_toon_lights
                    .in_set(RenderSystems::PrepareResources)
                    .after(bevy::pbr::prepare_lights),
            );
    }
}

fn slots_with(entries: [[f32; 4]; SLOTS]) -> ToonLightSlots {
    ToonLightSlots {
        slots: entries.map(Vec4::from_array),
    }
}

fn init_toon_light_table(
    mut commands: Commands,
    render_device: Res<RenderDevice>,
    render_queue: Res<RenderQueue>,
) {
    let mut buffer = UniformBuffer::from(slots_with([ToonLight::encode(None); SLOTS]));
    buffer.set_label(Some("toon_lights"));
    // Written now so that materials prepared before the first frame's lights can bind it.
    buffer.write_buffer(&render_device, &render_queue);
    commands.insert_resource(ToonLightTable(buffer));
}

/// Builds the per-index settings. Directional lights are ordered as Bevy's
/// `prepare_lights` orders them (volumetric, then shadow-mapped, then by entity);
/// clustered lights use Bevy's own entity -> index map, so the mapping stays right when
/// lights are added, removed or reordered.
fn write_toon_lights(
    mut table: ResMut<ToonLightTable>,
    render_device: Res<RenderDevice>,
    render_queue: Res<RenderQueue>,
    directional: Query<(Entity, &ExtractedDirectionalLight, Option<&ToonLight>)>,
    clustered: Query<(Entity, &ToonLight), With<ExtractedPointLight>>,
    meta: Res<GlobalClusterableObjectMeta>,
    mut written: Local<Option<Box<[[f32; 4]; SLOTS]>>>,
) {
    let mut entries = [ToonLight::encode(None); SLOTS];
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
    // Uploaded only when a light's settings or order changed: a scene without toon
    // lights, or with still ones, pays nothing per frame. The buffer keeps its size,
    // so the materials' bind groups stay valid.
    if written.as_deref() == Some(&entries) {
        return;
    }
    table.0.set(slots_with(entries));
    table.0.write_buffer(&render_device, &render_queue);
    *written = Some(Box::new(entries));
}
