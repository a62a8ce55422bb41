//! The paper's stage 4: smoothing the noisy AO.

use bevy::{
    asset::{embedded_asset, load_embedded_asset},
    core_pipeline::{
        FullscreenShader,
        schedule::{Core3d, Core3dSystems},
    },
    prelude::*,
    render::{
        RenderApp, RenderStartup,
        diagnostic::RecordDiagnostics,
        render_resource::*,
        renderer::{RenderContext, ViewQuery},
        view::ViewUniformOffset,
    },
};

use crate::view::{
    AO_FORMAT, AoBindGroups, AoTextures, ExtractedNpr, NprViewBindGroup, NprViewLayouts,
    draw_fullscreen, fullscreen_pipeline,
};

/// How the noisy SSAO is smoothed before it is applied. Part of
/// [`Ssao`](crate::ssao::Ssao).
#[derive(Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Default, Debug, Clone, PartialEq)]
pub enum AoBlur {
    /// No blur: the 4x4 noise pattern stays visible. Cheapest; for debugging and for
    /// very high sample counts.
    None,
    /// The paper's blur: the mean of the 4x4 pixels matching the 4x4 noise tile, which
    /// cancels the rotation pattern exactly. One pass of 16 reads; bleeds across
    /// silhouettes by up to 2 pixels.
    Box,
    /// Separable depth- and normal-aware Gaussian: two passes of `2 * radius + 1` reads.
    /// Weights fall off with depth and normal differences, so AO does not bleed across
    /// silhouettes or creases.
    Bilateral {
        /// Half-width of the kernel in AO pixels, `1..=16`.
        radius: u32,
        /// Depth tolerance relative to the centre's depth (0.05 = 5 %): neighbours this
        /// much nearer or farther weigh `e^-0.5`. Relative, so it works at any scale.
        depth_sigma: f32,
        /// Tolerance on the difference of unit normals, `|n_a - n_b|` (0 to 2).
        normal_sigma: f32,
    },
}

/// The box blur, as in every [`Ssao`](crate::ssao::Ssao) preset: on the measured
/// front of speed against accuracy, where the bilateral blur never was.
impl Default for AoBlur {
    fn default() -> Self {
        AoBlur::Box
    }
}

impl AoBlur {
    /// The bilateral blur with settings that keep silhouettes within a pixel on the
    /// test scenes: radius 4, 5 % depth tolerance, normal tolerance 0.4.
    pub const fn bilateral() -> Self {
        AoBlur::Bilateral {
            radius: 4,
            depth_sigma: 0.05,
            normal_sigma: 0.4,
        }
    }

    /// Largest supported bilateral radius.
    pub const MAX_RADIUS: u32 = 16;

    /// These settings within their valid ranges, and the names of fields that changed.
    pub fn sanitized(self) -> (Self, Vec<&'static str>) {
        let AoBlur::Bilateral {
            radius,
            depth_sigma,
            normal_sigma,
        } = self
        else {
            return (self, Vec::new());
        };
        let mut fixed = Vec::new();
        let radius = if (1..=Self::MAX_RADIUS).contains(&radius) {
            radius
        } else {
            fixed.push("blur.radius");
            radius.clamp(1, Self::MAX_RADIUS)
        };
        let mut positive = |value: f32, name| {
            if value.is_finite() && value > 0.0 {
                value
            } else {
                fixed.push(name);
                1e-3
            }
        };
        let depth_sigma = positive(depth_sigma, "blur.depth_sigma");
        let normal_sigma = positive(normal_sigma, "blur.normal_sigma");
        (
            AoBlur::Bilateral {
                radius,
                depth_sigma,
                normal_sigma,
            },
            fixed,
        )
    }
}

pub(crate) struct BlurPlugin;

impl Plugin for BlurPlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "blur.wgsl");
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .add_systems(
                RenderStartup,
                init_blur_pipelines.after(crate::view::init_layouts),
            )
            .add_systems(
                Core3d,
                blur_node
                    .after(crate::ssao::ssao_node)
                    .before(Core3dSystems::MainPass),
            );
    }
}

#[derive(Resource)]
struct BlurPipelines {
    box_blur: CachedRenderPipelineId,
    horizontal: CachedRenderPipelineId,
    vertical: CachedRenderPipelineId,
}

fn init_blur_pipelines(
    mut commands: Commands,
    layouts: Res<NprViewLayouts>,
    fullscreen: Res<FullscreenShader>,
    asset_server: Res<AssetServer>,
    pipeline_cache: Res<PipelineCache>,
) {
    let shader = load_embedded_asset!(asset_server.as_ref(), "blur.wgsl");
    let queue = |label, def: &str| {
        pipeline_cache.queue_render_pipeline(fullscreen_pipeline(
            label,
            vec![
                layouts.view.clone(),
                layouts.texture.clone(),
                layouts.texture.clone(),
            ],
            &fullscreen,
            shader.clone(),
            vec![def.into()],
            ColorTargetState::from(AO_FORMAT),
        ))
    };
    commands.insert_resource(BlurPipelines {
        box_blur: queue("npr_box_blur_pipeline", "BOX"),
        horizontal: queue("npr_bilateral_h_pipeline", "HORIZONTAL"),
        vertical: queue("npr_bilateral_v_pipeline", "VERTICAL"),
    });
}

fn blur_node(
    view: ViewQuery<(
        &ExtractedNpr,
        &AoTextures,
        &NprViewBindGroup,
        &AoBindGroups,
        &ViewUniformOffset,
    )>,
    pipelines: Res<BlurPipelines>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (npr, textures, view_group, bind_groups, view_offset) = view.into_inner();
    let Some(ssao) = npr.ssao else {
        return;
    };
    let Some(blurred) = &textures.blurred_ao else {
        return;
    };
    // (pipeline, input, output) per pass.
    let passes = match (ssao.blur, &textures.blur_scratch, &bind_groups.blur_scratch) {
        (AoBlur::Box, _, _) => vec![(pipelines.box_blur, &bind_groups.raw_ao, blurred)],
        (AoBlur::Bilateral { .. }, Some(scratch), Some(scratch_group)) => vec![
            (pipelines.horizontal, &bind_groups.raw_ao, scratch),
            (pipelines.vertical, scratch_group, blurred),
        ],
        _ => return,
    };
    let Some(passes) = passes
        .into_iter()
        .map(|(id, input, output)| Some((pipeline_cache.get_render_pipeline(id)?, input, output)))
        .collect::<Option<Vec<_>>>()
    else {
        return;
    };
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let span = diagnostics.time_span(ctx.command_encoder(), "npr/blur");
    for (pipeline, input, output) in passes {
        draw_fullscreen(
            ctx.command_encoder(),
            "npr_blur",
            &output.default_view,
            pipeline,
            &[
                (&view_group.0, &[view_offset.offset][..]),
                (&bind_groups.gbuffer, &[]),
                (input, &[]),
            ],
        );
    }
    span.end(ctx.command_encoder());
}
