//! The paper's stage 4: smoothing the noisy AO (the [`AoBlur`] of the camera's
//! `Ssao`): the 4x4 box, or a separable bilateral Gaussian in two passes.

use bevy::{
    asset::embedded_asset,
    core_pipeline::schedule::Core3d,
    prelude::*,
    render::{
        GpuResourceAppExt, Render, RenderApp, RenderSystems,
        diagnostic::RecordDiagnostics,
        render_resource::*,
        renderer::{RenderContext, ViewQuery},
        view::{Msaa, ViewUniformOffset},
    },
    shader::ShaderDefVal,
};

use super::resources::{
    AoBindGroups, AoFloatPrecision, AoTextures, ao_format, ao_shader_defs, ao_view_layout,
    gbuffer_layout,
};
use super::settings::{AoBlur, Ssao};
use crate::fullscreen::fullscreen_pipeline;
use crate::fullscreen::{draw_fullscreen, texture_layout};
use crate::prepass::PrepassKey;
use crate::schedule::NprSystems;

pub(crate) struct BlurPlugin;

impl Plugin for BlurPlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "blur.wgsl");
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .init_resource::<SpecializedRenderPipelines<BlurPipeline>>()
            .init_gpu_resource::<BlurPipeline>()
            .add_systems(
                Render,
                prepare_blur_pipelines.in_set(RenderSystems::Prepare),
            )
            .add_systems(Core3d, blur_node.in_set(NprSystems::Blur));
    }
}

/// One fullscreen pass of a blur. The bilateral passes are specialised on their
/// radius, so their loop has a constant trip count (a loop bounded by a uniform makes
/// Mesa's lavapipe recompile the shader every frame; see `OutlinePass`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum BlurPass {
    Box,
    Horizontal { radius: u32 },
    Vertical { radius: u32 },
}

impl BlurPass {
    /// The passes `blur` runs, in order.
    fn of(blur: AoBlur) -> Vec<BlurPass> {
        match blur {
            AoBlur::None => vec![],
            AoBlur::Box => vec![BlurPass::Box],
            AoBlur::Bilateral { radius, .. } => vec![
                BlurPass::Horizontal { radius },
                BlurPass::Vertical { radius },
            ],
        }
    }
}

fullscreen_pipeline!(BlurPipeline, "blur.wgsl");

impl SpecializedRenderPipeline for BlurPipeline {
    /// The pass, how the prepass is bound, and the AO textures' format.
    type Key = (BlurPass, PrepassKey, TextureFormat);

    fn specialize(&self, (pass, key, format): Self::Key) -> RenderPipelineDescriptor {
        let (label, def, radius) = match pass {
            BlurPass::Box => ("npr_box_blur_pipeline", "BOX", 0),
            BlurPass::Horizontal { radius } => ("npr_bilateral_h_pipeline", "HORIZONTAL", radius),
            BlurPass::Vertical { radius } => ("npr_bilateral_v_pipeline", "VERTICAL", radius),
        };
        let mut defs = ao_shader_defs();
        defs.push(def.into());
        defs.push(ShaderDefVal::Int("BLUR_RADIUS".into(), radius as i32));
        self.0.descriptor(
            label,
            None,
            // (view, G-buffer, AO input)
            vec![ao_view_layout(key), gbuffer_layout(), texture_layout()],
            key,
            defs,
            ColorTargetState::from(format),
        )
    }
}

/// The pipelines of one view's blur passes, in order (none without a blur).
#[derive(Component)]
pub struct BlurPipelineIds(Vec<CachedRenderPipelineId>);

fn prepare_blur_pipelines(
    mut commands: Commands,
    pipeline_cache: Res<PipelineCache>,
    mut pipelines: ResMut<SpecializedRenderPipelines<BlurPipeline>>,
    pipeline: Res<BlurPipeline>,
    views: Query<(Entity, &Ssao, Option<&Msaa>, Has<AoFloatPrecision>)>,
) {
    for (entity, ssao, msaa, float_precision) in &views {
        let (key, format) = (PrepassKey::of(msaa), ao_format(float_precision));
        let ids = BlurPass::of(ssao.blur)
            .into_iter()
            .map(|pass| pipelines.specialize(&pipeline_cache, &pipeline, (pass, key, format)))
            .collect();
        commands.entity(entity).insert(BlurPipelineIds(ids));
    }
}

fn blur_node(
    view: ViewQuery<(
        &BlurPipelineIds,
        &AoTextures,
        &AoBindGroups,
        &ViewUniformOffset,
    )>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (ids, textures, bind_groups, view_offset) = view.into_inner();
    let Some(blurred) = &textures.blurred_ao else {
        return;
    };
    // (input, output) per pass: box raw -> blurred; bilateral raw -> scratch -> blurred.
    let stages = match (&textures.blur_scratch, &bind_groups.blur_scratch) {
        (Some(scratch), Some(scratch_group)) => {
            vec![(&bind_groups.blur_input, scratch), (scratch_group, blurred)]
        }
        _ => vec![(&bind_groups.blur_input, blurred)],
    };
    if ids.0.len() != stages.len() {
        return;
    }
    let Some(pipelines) = ids
        .0
        .iter()
        .map(|&id| pipeline_cache.get_render_pipeline(id))
        .collect::<Option<Vec<_>>>()
    else {
        return;
    };
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let span = diagnostics.time_span(ctx.command_encoder(), "npr/blur");
    for (pipeline, (input, output)) in pipelines.into_iter().zip(stages) {
        draw_fullscreen(
            ctx.command_encoder(),
            "npr_blur",
            &output.default_view,
            pipeline,
            &[
                (&bind_groups.view, &[view_offset.offset][..]),
                (&bind_groups.gbuffer, &[]),
                (input, &[]),
            ],
        );
    }
    span.end(ctx.command_encoder());
}
