//! The per-view state of the AO chain: `Ssao` extracted and validated, the AO
//! uniform (mirrored by `resources.wgsl`), the textures at the AO resolution and the
//! bind groups every AO pass reads them through.

use std::collections::HashMap;

use bevy::{
    core_pipeline::prepass::ViewPrepassTextures,
    ecs::query::QueryItem,
    prelude::*,
    render::{
        Render, RenderApp, RenderSystems,
        camera::ExtractedCamera,
        extract_component::{ExtractComponent, ExtractComponentPlugin},
        render_resource::{
            binding_types::{texture_2d, uniform_buffer},
            *,
        },
        renderer::{RenderDevice, RenderQueue},
        texture::{CachedTexture, TextureCache},
        view::{Msaa, ViewUniforms},
    },
    shader::ShaderDefVal,
};

use super::{
    kernel,
    method::AoMethod,
    settings::{AoBlur, Ssao},
    temporal_settings::TemporalAo,
};
use crate::fullscreen::{render_target_texture, texture_bind_group};
use crate::memory::{NprTexture, StageTextures, report_view_textures};
use crate::prepass::{PrepassKey, StageUniform, view_layout};
use crate::validation::{Sanitize, validate};

/// The G-buffer at AO resolution: linear view depth (distance in front of the camera,
/// world units) as the bits of a 32-bit float in `x`, the world-space unit normal
/// octahedral-encoded in two 16-bit snorms in `y` (`pack2x16snorm`; about 0.003 degrees
/// lost). 8 bytes a pixel: every AO and blur tap reads this texture, and halving it from
/// 16 bytes (normal and depth as four floats) made the AO passes 2-14 % cheaper
/// (`ao_cost`, statue, 512 and 1024 pixels square, two rounds). Reading Bevy's prepass
/// directly instead, with no copy pass, was no cheaper at half resolution and 6-10 %
/// dearer at full (`Ssao::ultra()` at 1024: each tap linearises a device depth). 32-bit
/// depth so kilometre scenes
/// keep centimetre precision (16-bit floats keep 11 bits: half a metre at a kilometre).
/// An unsigned-integer texture: WebGL2 can render into `Rg32Uint` without extensions.
pub(crate) const GBUFFER_FORMAT: TextureFormat = TextureFormat::Rg32Uint;
/// Ambient visibility in `[0, 1]`; 8 bits are plenty for a multiplier.
pub(crate) const AO_FORMAT: TextureFormat = TextureFormat::R8Unorm;
/// The AO of a view marked [`AoFloatPrecision`]: 32-bit floats keep a NaN a NaN.
pub(crate) const AO_FLOAT_FORMAT: TextureFormat = TextureFormat::R32Float;

/// On a view whose debug view reads the AO back as floats: its AO textures are
/// [`AO_FLOAT_FORMAT`] instead of [`AO_FORMAT`], so that a NaN or an out-of-range value
/// the passes produce reaches the read-back (an 8-bit texture would store 0 or 1).
#[derive(Component)]
pub struct AoFloatPrecision;

/// The format of a view's AO textures.
pub(crate) fn ao_format(float_precision: bool) -> TextureFormat {
    if float_precision {
        AO_FLOAT_FORMAT
    } else {
        AO_FORMAT
    }
}

pub(crate) struct AoResourcesPlugin;

impl Plugin for AoResourcesPlugin {
    fn build(&self, app: &mut App) {
        bevy::shader::load_shader_library!(app, "resources.wgsl");
        bevy::shader::load_shader_library!(app, "upsample.wgsl");
        app.add_plugins(ExtractComponentPlugin::<Ssao>::default());
        validate::<Ssao>(app);
        report_view_textures::<AoTextures>(app);
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app.add_systems(
            Render,
            (
                prepare_ao_resources.in_set(RenderSystems::PrepareResources),
                prepare_ao_bind_groups
                    .in_set(RenderSystems::PrepareBindGroups)
                    .in_set(AoBindGroupsPrepared),
            ),
        );
    }
}

// The render-world components below are `pub` because `SyncComponent::Target` names
// them (`ao/mod.rs`), but this module is private to the crate: they are not part of
// the API.

impl ExtractComponent for Ssao {
    type QueryData = &'static Ssao;
    type QueryFilter = With<Camera>;
    type Out = Ssao;

    /// The validated settings (warned about in the main world).
    fn extract_component(ssao: QueryItem<'_, '_, Self::QueryData>) -> Option<Ssao> {
        Some(ssao.sanitized().0)
    }
}

/// Shader defs of every pass that imports `resources.wgsl`: the sizes of its arrays.
pub(crate) fn ao_shader_defs() -> Vec<ShaderDefVal> {
    vec![
        ShaderDefVal::UInt("MAX_SAMPLES".into(), AoMethod::MAX_SAMPLES),
        ShaderDefVal::UInt("NOISE_TILE".into(), kernel::NOISE_TILE as u32),
        ShaderDefVal::UInt("NOISE_TEXELS".into(), kernel::NOISE_TEXELS as u32),
    ]
}

/// Per-view constants of the AO passes. Field order and types match `AoSettings` in
/// `resources.wgsl`.
#[derive(ShaderType, Clone)]
pub struct AoSettingsUniform {
    ao_size: Vec2,
    /// Full-resolution pixels per AO pixel.
    ao_divisor: f32,
    radius: f32,
    intensity: f32,
    bias: f32,
    /// [`Ssao::thickness`], in radii.
    thickness: f32,
    blur_spatial_sigma: f32,
    depth_sigma: f32,
    normal_sigma: f32,
    /// [`Ssao::tint`], linear RGB (alpha unused).
    tint: Vec4,
    noise: [Vec4; kernel::NOISE_TEXELS],
    kernel: [Vec4; AoMethod::MAX_SAMPLES as usize],
}

/// Frames a view with [`TemporalAo`] has rendered: which phase of the kernel and noise
/// its SSAO pass uses this frame.
#[derive(Component, Default)]
pub struct AoPhase {
    pub frame: u32,
}

impl AoPhase {
    /// This frame's phase of [`TemporalAo::KERNEL_PHASES`].
    fn phase(&self) -> u32 {
        self.frame % TemporalAo::KERNEL_PHASES
    }
}

/// The smallest spatial sigma of the bilateral blur, in AO pixels: radius 1 then
/// still weighs its neighbours `e^-2` instead of almost nothing.
const MIN_SPATIAL_SIGMA: f32 = 0.5;

impl AoSettingsUniform {
    fn new(
        ssao: &Ssao,
        ao_size: UVec2,
        kernel: [Vec4; AoMethod::MAX_SAMPLES as usize],
        noise: [Vec4; kernel::NOISE_TEXELS],
    ) -> Self {
        let (blur_radius, depth_sigma, normal_sigma) = match ssao.blur {
            AoBlur::Bilateral {
                radius,
                depth_sigma,
                normal_sigma,
            } => (radius, depth_sigma, normal_sigma),
            // Read only by the bilateral passes.
            AoBlur::None | AoBlur::Box => (0, 1.0, 1.0),
        };
        Self {
            ao_size: ao_size.as_vec2(),
            ao_divisor: ssao.resolution.divisor() as f32,
            radius: ssao.radius,
            intensity: ssao.intensity,
            bias: ssao.bias,
            thickness: ssao.thickness,
            // The kernel ends at two sigmas.
            blur_spatial_sigma: (blur_radius as f32 * 0.5).max(MIN_SPATIAL_SIGMA),
            depth_sigma,
            normal_sigma,
            tint: ssao.tint.to_linear().to_vec4(),
            noise,
            kernel,
        }
    }
}

/// The AO uniform buffer of one view, rewritten each frame (4 KiB).
pub(super) type AoUniform = StageUniform<AoSettingsUniform>;

/// The AO textures of one view, allocated only for what its settings ask for.
#[derive(Component)]
pub struct AoTextures {
    /// Normals and linear depth, see [`GBUFFER_FORMAT`].
    pub gbuffer: CachedTexture,
    pub raw_ao: CachedTexture,
    /// Intermediate of the separable bilateral blur.
    pub blur_scratch: Option<CachedTexture>,
    /// `None` when the blur is off: the raw AO is applied directly.
    pub blurred_ao: Option<CachedTexture>,
    /// The raw AO blended with its history, with [`TemporalAo`] only.
    pub temporal_ao: Option<CachedTexture>,
}

impl StageTextures for AoTextures {
    fn textures(&self) -> Vec<NprTexture> {
        let optional = [
            ("npr_blur_scratch", &self.blur_scratch),
            ("npr_blurred_ao", &self.blurred_ao),
            ("npr_temporal_ao", &self.temporal_ao),
        ];
        [("npr_gbuffer", &self.gbuffer), ("npr_raw_ao", &self.raw_ao)]
            .into_iter()
            .chain(
                optional
                    .into_iter()
                    .filter_map(|(label, t)| Some((label, t.as_ref()?))),
            )
            .map(|(label, texture)| NprTexture::of(label, &texture.texture))
            .collect()
    }
}

impl AoTextures {
    /// The AO the blur smooths: the accumulated AO with [`TemporalAo`], else the raw.
    pub fn blur_input(&self) -> &CachedTexture {
        self.temporal_ao.as_ref().unwrap_or(&self.raw_ao)
    }

    /// The AO the composite applies.
    pub fn final_ao(&self) -> &CachedTexture {
        self.blurred_ao.as_ref().unwrap_or(self.blur_input())
    }
}

/// The kernel padded to the uniform's array, generated once per sample count and
/// phase (two cameras with different counts do not regenerate it every frame).
type KernelCache = HashMap<(u32, Option<u32>), [Vec4; AoMethod::MAX_SAMPLES as usize]>;

/// The kernel of `samples` points (none for the horizon method, which reads no
/// kernel); with a temporal `phase`, that phase's of [`TemporalAo::KERNEL_PHASES`].
fn padded_kernel(
    cache: &mut KernelCache,
    samples: u32,
    phase: Option<u32>,
) -> [Vec4; AoMethod::MAX_SAMPLES as usize] {
    *cache.entry((samples, phase)).or_insert_with(|| {
        let points = match phase {
            _ if samples == 0 => Vec::new(),
            Some(phase) => kernel::phase_kernel(samples, phase, TemporalAo::KERNEL_PHASES),
            None => kernel::hemisphere_kernel(samples),
        };
        let mut padded = [Vec4::ZERO; AoMethod::MAX_SAMPLES as usize];
        for (slot, point) in padded.iter_mut().zip(points) {
            *slot = point.extend(0.0);
        }
        padded
    })
}

/// The hemisphere method's sample count; 0 for the horizon method.
fn hemisphere_samples(method: AoMethod) -> u32 {
    match method {
        AoMethod::Hemisphere { samples } => samples,
        AoMethod::Horizon { .. } => 0,
    }
}

/// What `prepare_ao_resources` reads and writes of a view.
type AoViewItem = (
    Entity,
    &'static ExtractedCamera,
    &'static Ssao,
    Option<&'static mut AoUniform>,
    Has<AoFloatPrecision>,
    Option<&'static TemporalAo>,
    Option<&'static mut AoPhase>,
);

/// Textures and uniform in one system, so the uniform describes the textures of the
/// same frame (the AO size changes with the viewport and the resolution setting).
fn prepare_ao_resources(
    mut commands: Commands,
    mut texture_cache: ResMut<TextureCache>,
    render_device: Res<RenderDevice>,
    render_queue: Res<RenderQueue>,
    mut views: Query<AoViewItem>,
    mut kernels: Local<KernelCache>,
) {
    for (entity, camera, ssao, uniform, float_precision, temporal, phase) in &mut views {
        let Some(viewport) = camera.physical_viewport_size else {
            continue;
        };
        let ao_size = ssao.resolution.texture_size(viewport);
        let mut texture = |label: &'static str, format: TextureFormat| {
            render_target_texture(&mut texture_cache, &render_device, label, ao_size, format)
        };
        let format = ao_format(float_precision);
        let textures = AoTextures {
            gbuffer: texture("npr_gbuffer", GBUFFER_FORMAT),
            raw_ao: texture("npr_raw_ao", format),
            blur_scratch: matches!(ssao.blur, AoBlur::Bilateral { .. })
                .then(|| texture("npr_blur_scratch", format)),
            blurred_ao: (ssao.blur != AoBlur::None).then(|| texture("npr_blurred_ao", format)),
            temporal_ao: temporal
                .is_some()
                .then(|| texture("npr_temporal_ao", format)),
        };
        let mut entity = commands.entity(entity);
        // With accumulation the kernel and noise turn every frame; without, they stay
        // put, so a still camera renders the same frame bit for bit.
        let phase = match (temporal, phase) {
            (None, _) => None,
            (Some(_), Some(mut phase)) => {
                phase.frame = phase.frame.wrapping_add(1);
                Some(phase.phase())
            }
            (Some(_), None) => {
                entity.insert(AoPhase::default());
                Some(0)
            }
        };
        let noise = match phase {
            Some(phase) => kernel::phase_noise(phase, TemporalAo::KERNEL_PHASES),
            None => kernel::rotation_noise(),
        };
        let value = AoSettingsUniform::new(
            ssao,
            ao_size,
            padded_kernel(&mut kernels, hemisphere_samples(ssao.method), phase),
            noise,
        );
        entity.insert(textures);
        let label = "npr_ao_settings";
        AoUniform::write(
            uniform,
            &mut entity,
            label,
            value,
            &render_device,
            &render_queue,
        );
    }
}

/// The layout of the G-buffer as an input of the later passes (group 1).
pub(crate) fn gbuffer_layout() -> BindGroupLayoutDescriptor {
    BindGroupLayoutDescriptor::new(
        "npr_gbuffer_layout",
        &BindGroupLayoutEntries::single(
            ShaderStages::FRAGMENT,
            texture_2d(TextureSampleType::Uint),
        ),
    )
}

/// Group 0 of every AO pass: the view, the prepass and the AO settings.
pub(crate) fn ao_view_layout(key: PrepassKey) -> BindGroupLayoutDescriptor {
    view_layout(
        "npr_ao_view_layout",
        Some(uniform_buffer::<AoSettingsUniform>(false)),
        key,
    )
}

/// Where the AO bind groups of the views are made (for what reads them the same frame).
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub(crate) struct AoBindGroupsPrepared;

/// The bind groups of one view's AO passes: group 0, and each AO texture as the
/// input of a later pass.
#[derive(Component)]
pub struct AoBindGroups {
    pub view: BindGroup,
    pub gbuffer: BindGroup,
    pub raw_ao: BindGroup,
    /// [`AoTextures::blur_input`] as the blur's input.
    pub blur_input: BindGroup,
    pub blur_scratch: Option<BindGroup>,
    pub final_ao: BindGroup,
}

fn prepare_ao_bind_groups(
    mut commands: Commands,
    render_device: Res<RenderDevice>,
    pipeline_cache: Res<PipelineCache>,
    view_uniforms: Res<ViewUniforms>,
    views: Query<(
        Entity,
        &AoUniform,
        &AoTextures,
        &ViewPrepassTextures,
        Option<&Msaa>,
    )>,
) {
    for (entity, uniform, textures, prepass, msaa) in &views {
        let Some(view) = uniform.view_bind_group(
            "npr_ao_view_bind_group",
            &render_device,
            &pipeline_cache,
            &ao_view_layout(PrepassKey::of(msaa)),
            &view_uniforms,
            prepass,
        ) else {
            continue;
        };
        let single = |label, texture: &CachedTexture| {
            texture_bind_group(
                &render_device,
                &pipeline_cache,
                label,
                &texture.default_view,
            )
        };
        commands.entity(entity).insert(AoBindGroups {
            view,
            gbuffer: render_device.create_bind_group(
                "npr_gbuffer_bind_group",
                &pipeline_cache.get_bind_group_layout(&gbuffer_layout()),
                &BindGroupEntries::single(&textures.gbuffer.default_view),
            ),
            raw_ao: single("npr_raw_ao_bind_group", &textures.raw_ao),
            blur_input: single("npr_blur_input_bind_group", textures.blur_input()),
            blur_scratch: textures
                .blur_scratch
                .as_ref()
                .map(|t| single("npr_blur_scratch_bind_group", t)),
            final_ao: single("npr_final_ao_bind_group", textures.final_ao()),
        });
    }
}
