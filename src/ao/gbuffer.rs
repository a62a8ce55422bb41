//! The paper's stage 1: normals and depth as textures. Bevy's `DepthPrepass` and
//! `NormalPrepass` render them; this pass gathers them at the AO resolution into one
//! 64-bit texture (linear view depth as a 32-bit float, the normal in two 16-bit
//! numbers, see `GBUFFER_FORMAT`) that the later passes read with one fetch per tap.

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
};

use super::resources::{AoBindGroups, AoTextures, GBUFFER_FORMAT, ao_shader_defs, ao_view_layout};
use super::settings::Ssao;
use crate::fullscreen::draw_fullscreen;
use crate::fullscreen::fullscreen_pipeline;
use crate::prepass::PrepassKey;
use crate::schedule::NprSystems;

pub(crate) struct GBufferPlugin;

impl Plugin for GBufferPlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "gbuffer.wgsl");
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .init_resource::<SpecializedRenderPipelines<GBufferPipeline>>()
            .init_gpu_resource::<GBufferPipeline>()
            .add_systems(
                Render,
                prepare_gbuffer_pipelines.in_set(RenderSystems::Prepare),
            )
            .add_systems(Core3d, gbuffer_node.in_set(NprSystems::GBuffer));
    }
}

fullscreen_pipeline!(GBufferPipeline, "gbuffer.wgsl");

impl SpecializedRenderPipeline for GBufferPipeline {
    type Key = PrepassKey;

    fn specialize(&self, key: PrepassKey) -> RenderPipelineDescriptor {
        self.0.descriptor(
            "npr_gbuffer_pipeline",
            None,
            vec![ao_view_layout(key)],
            key,
            ao_shader_defs(),
            ColorTargetState::from(GBUFFER_FORMAT),
        )
    }
}

#[derive(Component)]
pub struct GBufferPipelineId(CachedRenderPipelineId);

fn prepare_gbuffer_pipelines(
    mut commands: Commands,
    pipeline_cache: Res<PipelineCache>,
    mut pipelines: ResMut<SpecializedRenderPipelines<GBufferPipeline>>,
    pipeline: Res<GBufferPipeline>,
    views: Query<(Entity, Option<&Msaa>), With<Ssao>>,
) {
    for (entity, msaa) in &views {
        let id = pipelines.specialize(&pipeline_cache, &pipeline, PrepassKey::of(msaa));
        commands.entity(entity).insert(GBufferPipelineId(id));
    }
}

fn gbuffer_node(
    view: ViewQuery<(
        &GBufferPipelineId,
        &AoTextures,
        &AoBindGroups,
        &ViewUniformOffset,
    )>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (pipeline_id, textures, bind_groups, view_offset) = view.into_inner();
    let Some(pipeline) = pipeline_cache.get_render_pipeline(pipeline_id.0) else {
        return;
    };
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let span = diagnostics.time_span(ctx.command_encoder(), "npr/gbuffer");
    draw_fullscreen(
        ctx.command_encoder(),
        "npr_gbuffer",
        &textures.gbuffer.default_view,
        pipeline,
        &[(&bind_groups.view, &[view_offset.offset])],
    );
    span.end(ctx.command_encoder());
}
