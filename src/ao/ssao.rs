//! The paper's stage 3: hemisphere-sampled screen-space ambient occlusion, one
//! fullscreen pass into the raw AO texture.

use bevy::{
    asset::{embedded_asset, load_embedded_asset},
    core_pipeline::{FullscreenShader, schedule::Core3d},
    prelude::*,
    render::{
        Render, RenderApp, RenderStartup, RenderSystems,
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
use super::settings::Ssao;
use crate::NprSystems;
use crate::fullscreen::{FullscreenPass, draw_fullscreen};
use crate::prepass::PrepassKey;

pub(crate) struct SsaoPlugin;

impl Plugin for SsaoPlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "ssao.wgsl");
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .init_resource::<SpecializedRenderPipelines<SsaoPipeline>>()
            .add_systems(RenderStartup, init_ssao_pipeline)
            .add_systems(
                Render,
                prepare_ssao_pipelines.in_set(RenderSystems::Prepare),
            )
            .add_systems(Core3d, ssao_node.in_set(NprSystems::Ssao));
    }
}

#[derive(Resource)]
struct SsaoPipeline(FullscreenPass);

fn init_ssao_pipeline(
    mut commands: Commands,
    fullscreen: Res<FullscreenShader>,
    asset_server: Res<AssetServer>,
) {
    commands.insert_resource(SsaoPipeline(FullscreenPass::new(
        load_embedded_asset!(asset_server.as_ref(), "ssao.wgsl"),
        &fullscreen,
    )));
}

impl SpecializedRenderPipeline for SsaoPipeline {
    /// The sample count, baked into the shader so the loop has a constant trip count,
    /// how the prepass is bound, and the AO texture's format.
    type Key = (u32, PrepassKey, TextureFormat);

    fn specialize(&self, (samples, key, format): Self::Key) -> RenderPipelineDescriptor {
        let mut defs = ao_shader_defs();
        defs.push(ShaderDefVal::UInt("SAMPLE_COUNT".into(), samples));
        self.0.descriptor(
            "npr_ssao_pipeline",
            None,
            vec![ao_view_layout(key), gbuffer_layout()],
            key,
            defs,
            ColorTargetState::from(format),
        )
    }
}

/// Render-world id of the SSAO pipeline of one view.
#[derive(Component)]
struct SsaoPipelineId(CachedRenderPipelineId);

fn prepare_ssao_pipelines(
    mut commands: Commands,
    pipeline_cache: Res<PipelineCache>,
    mut pipelines: ResMut<SpecializedRenderPipelines<SsaoPipeline>>,
    pipeline: Res<SsaoPipeline>,
    views: Query<(Entity, &Ssao, Option<&Msaa>, Has<AoFloatPrecision>)>,
    stale: Query<Entity, (With<SsaoPipelineId>, Without<Ssao>)>,
) {
    for entity in &stale {
        commands.entity(entity).remove::<SsaoPipelineId>();
    }
    for (entity, ssao, msaa, float_precision) in &views {
        let key = (
            ssao.samples,
            PrepassKey::of(msaa),
            ao_format(float_precision),
        );
        let id = pipelines.specialize(&pipeline_cache, &pipeline, key);
        commands.entity(entity).insert(SsaoPipelineId(id));
    }
}

fn ssao_node(
    view: ViewQuery<(
        &SsaoPipelineId,
        &AoTextures,
        &AoBindGroups,
        &ViewUniformOffset,
    )>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (pipeline_id, textures, ao_groups, view_offset) = view.into_inner();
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
            (&ao_groups.view, &[view_offset.offset]),
            (&ao_groups.gbuffer, &[]),
        ],
    );
    span.end(ctx.command_encoder());
}
