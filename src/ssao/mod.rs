//! The paper's stage 3: hemisphere-sampled screen-space ambient occlusion.

pub mod kernel;

use bevy::{
    asset::{embedded_asset, load_embedded_asset},
    core_pipeline::{
        FullscreenShader,
        prepass::{DepthPrepass, NormalPrepass},
        schedule::{Core3d, Core3dSystems},
    },
    prelude::*,
    render::{
        Render, RenderApp, RenderStartup, RenderSystems,
        diagnostic::RecordDiagnostics,
        render_resource::*,
        renderer::{RenderContext, ViewQuery},
        view::ViewUniformOffset,
    },
};

use crate::blur::AoBlur;
use crate::view::{
    AoBindGroups, AoTextures, NprViewBindGroup, NprViewLayouts, draw_fullscreen,
    fullscreen_pipeline,
};

/// Screen-space ambient occlusion for a 3D camera, multiplied into the lit colour of
/// opaque geometry (the paper multiplies AO, it does not add it).
///
/// For every pixel, `samples` points are taken in the hemisphere of radius `radius`
/// around the surface normal; a point is occluded when the depth buffer holds a surface
/// in front of it. The noisy result is blurred (see [`AoBlur`]) and applied after the
/// opaque main pass, before transparent geometry, so glass is not darkened.
///
/// Requires [`DepthPrepass`] and [`NormalPrepass`] (added automatically). MSAA is
/// incompatible (the prepass would be multisampled): like Bevy does for deferred
/// rendering, the plugin sets `Msaa::Off` on cameras with `Ssao`, with one warning.
/// Spawn the camera with `Msaa::Off` to silence it.
///
/// # Cost
/// Per frame: one G-buffer pass, one SSAO pass of `samples` depth reads per pixel,
/// one or two blur passes, and one blended fullscreen pass over the colour target.
/// At [`AoResolution::Half`] the first three run on a quarter of the pixels.
/// Textures at the AO resolution: one `Rgba32Float` G-buffer (normal + linear depth)
/// and two or three `R8Unorm` AO textures. Cameras without this component pay nothing.
#[derive(Component, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Component, Default, Debug, Clone, PartialEq)]
#[require(DepthPrepass, NormalPrepass)]
pub struct Ssao {
    /// Radius of the sampled hemisphere, in world units. Occluders farther than this
    /// from the shaded point fade out (the paper's range check, made smooth).
    pub radius: f32,
    /// Exponent applied to the visibility: 0 disables AO, 1 is the raw estimate,
    /// larger values darken creases more.
    pub intensity: f32,
    /// Depth tolerance as a fraction of `radius`: a sample is occluded only when the
    /// depth buffer is in front of it by more than `bias * radius`. Hides self-occlusion
    /// on flat and finely tessellated surfaces; being relative, it means the same at any
    /// scene scale.
    pub bias: f32,
    /// Number of hemisphere samples per pixel, `1..=256`. Cost grows linearly.
    pub samples: u32,
    /// Resolution at which AO is computed.
    pub resolution: AoResolution,
    /// How the noisy AO is smoothed before it is applied.
    pub blur: AoBlur,
}

/// Resolution at which AO is computed, relative to the camera's viewport.
#[derive(Reflect, Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[reflect(Default, Debug, Clone, PartialEq, Hash)]
pub enum AoResolution {
    /// One AO sample per pixel.
    #[default]
    Full,
    /// One AO sample per 2x2 pixels (a quarter of the cost), upsampled depth-aware.
    Half,
}

impl AoResolution {
    /// Full-resolution pixels per AO pixel along each axis.
    pub fn divisor(self) -> u32 {
        match self {
            AoResolution::Full => 1,
            AoResolution::Half => 2,
        }
    }
}

impl Default for Ssao {
    fn default() -> Self {
        Self::high()
    }
}

impl Ssao {
    /// Largest supported sample count (the size of the kernel uniform).
    pub const MAX_SAMPLES: u32 = 256;

    /// The presets by name, cheapest first: what the inspector's buttons and the
    /// tradeoff sweep offer.
    pub const PRESETS: [(&'static str, Ssao); 4] = [
        ("low", Self::low()),
        ("medium", Self::medium()),
        ("high", Self::high()),
        ("ultra", Self::ultra()),
    ];

    // The presets are points on the measured Pareto front of GPU time against error
    // (`examples/tradeoff.rs`, docs/tradeoff.md). low (half resolution, box blur, 16
    // samples) is on the front of all three scenes; medium (half, box, 32) on the
    // room's and within timing noise of the others' (the same point timed twice
    // differs by up to 31 %); high and ultra (full, box, 32 and 64) on the statue's
    // and the room's. The bilateral blur costs more and was never on the front: its
    // advantage is at silhouettes, which the measurement masks out; choose it where
    // halos across silhouettes show.

    /// Cheapest: 16 samples at half resolution, the paper's 4x4 box blur.
    pub const fn low() -> Self {
        Self {
            samples: 16,
            resolution: AoResolution::Half,
            ..Self::high()
        }
    }

    /// 32 samples at half resolution, box blur.
    pub const fn medium() -> Self {
        Self {
            samples: 32,
            resolution: AoResolution::Half,
            ..Self::high()
        }
    }

    /// 32 samples at full resolution, box blur. The default.
    pub const fn high() -> Self {
        Self {
            radius: 0.5,
            intensity: 1.5,
            bias: 0.05,
            samples: 32,
            resolution: AoResolution::Full,
            blur: AoBlur::Box,
        }
    }

    /// 64 samples at full resolution, box blur.
    pub const fn ultra() -> Self {
        Self {
            samples: 64,
            ..Self::high()
        }
    }

    /// Returns these settings with every field brought into its valid range, and the
    /// names of the fields that had to change (for a warning).
    pub fn sanitized(&self) -> (Self, Vec<&'static str>) {
        let defaults = Self::high();
        let mut fixed = Vec::new();
        let mut out = *self;
        let mut positive = |value: &mut f32, default: f32, name: &'static str| {
            if !value.is_finite() || *value <= 0.0 {
                *value = default;
                fixed.push(name);
            }
        };
        positive(&mut out.radius, defaults.radius, "radius");
        if !out.intensity.is_finite() || out.intensity < 0.0 {
            out.intensity = defaults.intensity;
            fixed.push("intensity");
        }
        if !out.bias.is_finite() || out.bias < 0.0 {
            out.bias = defaults.bias;
            fixed.push("bias");
        }
        if !(1..=Self::MAX_SAMPLES).contains(&out.samples) {
            out.samples = out.samples.clamp(1, Self::MAX_SAMPLES);
            fixed.push("samples");
        }
        let (blur, blur_fixed) = out.blur.sanitized();
        out.blur = blur;
        fixed.extend(blur_fixed);
        (out, fixed)
    }
}

pub(crate) struct SsaoPlugin;

impl Plugin for SsaoPlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "ssao.wgsl");
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .init_resource::<SpecializedRenderPipelines<SsaoPipeline>>()
            .add_systems(
                RenderStartup,
                init_ssao_pipeline.after(crate::view::init_layouts),
            )
            .add_systems(
                Render,
                prepare_ssao_pipelines.in_set(RenderSystems::Prepare),
            )
            .add_systems(
                Core3d,
                ssao_node
                    .after(crate::gbuffer::gbuffer_node)
                    .before(Core3dSystems::MainPass),
            );
    }
}

#[derive(Resource)]
pub(crate) struct SsaoPipeline {
    layouts: NprViewLayouts,
    shader: Handle<Shader>,
    fullscreen: FullscreenShader,
}

fn init_ssao_pipeline(
    mut commands: Commands,
    layouts: Res<NprViewLayouts>,
    fullscreen: Res<FullscreenShader>,
    asset_server: Res<AssetServer>,
) {
    commands.insert_resource(SsaoPipeline {
        layouts: layouts.clone(),
        shader: load_embedded_asset!(asset_server.as_ref(), "ssao.wgsl"),
        fullscreen: fullscreen.clone(),
    });
}

impl SpecializedRenderPipeline for SsaoPipeline {
    /// The sample count, baked into the shader so the loop has a constant trip count.
    type Key = u32;

    fn specialize(&self, samples: u32) -> RenderPipelineDescriptor {
        fullscreen_pipeline(
            "npr_ssao_pipeline",
            vec![self.layouts.view.clone(), self.layouts.texture.clone()],
            &self.fullscreen,
            self.shader.clone(),
            vec![bevy::shader::ShaderDefVal::UInt(
                "SAMPLE_COUNT".into(),
                samples,
            )],
            ColorTargetState::from(crate::view::AO_FORMAT),
        )
    }
}

/// Render-world id of the SSAO pipeline of one view.
#[derive(Component)]
pub(crate) struct SsaoPipelineId(CachedRenderPipelineId);

fn prepare_ssao_pipelines(
    mut commands: Commands,
    pipeline_cache: Res<PipelineCache>,
    mut pipelines: ResMut<SpecializedRenderPipelines<SsaoPipeline>>,
    pipeline: Res<SsaoPipeline>,
    views: Query<(Entity, &crate::view::ExtractedNpr)>,
) {
    for (entity, npr) in &views {
        let Some(ssao) = npr.ssao else {
            continue;
        };
        let id = pipelines.specialize(&pipeline_cache, &pipeline, ssao.samples);
        commands.entity(entity).insert(SsaoPipelineId(id));
    }
}

pub(crate) fn ssao_node(
    view: ViewQuery<(
        &SsaoPipelineId,
        &AoTextures,
        &NprViewBindGroup,
        &AoBindGroups,
        &ViewUniformOffset,
    )>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (pipeline_id, textures, view_group, ao_groups, view_offset) = view.into_inner();
    let Some(pipeline) = pipeline_cache.get_render_pipeline(pipeline_id.0) else {
        return;
    };
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let span = diagnostics.time_span(ctx.command_encoder(), "npr/ssao");
    draw_fullscreen(
        ctx.command_encoder(),
        "npr_ssao",
        &textures.raw_ao.default_view,
        pipeline,
        &[
            (&view_group.0, &[view_offset.offset][..]),
            (&ao_groups.gbuffer, &[]),
        ],
    );
    span.end(ctx.command_encoder());
}
