//! The paper's stage 3: screen-space ambient occlusion, one fullscreen pass into the
//! raw AO texture, by the camera's [`AoMethod`]: the paper's hemisphere sampling
//! (`ssao.wgsl`) or horizon marching (`horizon.wgsl`).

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
use super::settings::{AoMethod, Ssao};
use crate::fullscreen::{FullscreenPass, draw_fullscreen};
use crate::prepass::PrepassKey;
use crate::schedule::NprSystems;

pub(crate) struct SsaoPlugin;

impl Plugin for SsaoPlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "ssao.wgsl");
        embedded_asset!(app, "horizon.wgsl");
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

/// One fullscreen pass per estimator.
#[derive(Resource)]
struct SsaoPipeline {
    hemisphere: FullscreenPass,
    horizon: FullscreenPass,
}

/// What the SSAO shader is specialised on: its estimator with the counts baked in, so
/// the loops have constant trip counts (a uniform bound makes lavapipe recompile the
/// shader every frame), how the prepass is bound, and the AO texture's format.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct SsaoKey {
    method: AoMethod,
    prepass: PrepassKey,
    format: TextureFormat,
}

fn init_ssao_pipeline(
    mut commands: Commands,
    fullscreen: Res<FullscreenShader>,
    asset_server: Res<AssetServer>,
) {
    commands.insert_resource(SsaoPipeline {
        hemisphere: FullscreenPass::new(
            load_embedded_asset!(asset_server.as_ref(), "ssao.wgsl"),
            &fullscreen,
        ),
        horizon: FullscreenPass::new(
            load_embedded_asset!(asset_server.as_ref(), "horizon.wgsl"),
            &fullscreen,
        ),
    });
}

impl SpecializedRenderPipeline for SsaoPipeline {
    type Key = SsaoKey;

    fn specialize(&self, key: SsaoKey) -> RenderPipelineDescriptor {
        let mut defs = ao_shader_defs();
        let pass = match key.method {
            AoMethod::Hemisphere { samples } => {
                defs.push(ShaderDefVal::UInt("SAMPLE_COUNT".into(), samples));
                &self.hemisphere
            }
            AoMethod::Horizon { directions, steps } => {
                defs.push(ShaderDefVal::UInt("DIRECTIONS".into(), directions));
                defs.push(ShaderDefVal::UInt("STEPS".into(), steps));
                &self.horizon
            }
        };
        pass.descriptor(
            "npr_ssao_pipeline",
            None,
            vec![ao_view_layout(key.prepass), gbuffer_layout()],
            key.prepass,
            defs,
            ColorTargetState::from(key.format),
        )
    }
}

/// Render-world id of the SSAO pipeline of one view.
#[derive(Component)]
pub struct SsaoPipelineId(CachedRenderPipelineId);

fn prepare_ssao_pipelines(
    mut commands: Commands,
    pipeline_cache: Res<PipelineCache>,
    mut pipelines: ResMut<SpecializedRenderPipelines<SsaoPipeline>>,
    pipeline: Res<SsaoPipeline>,
    views: Query<(Entity, &Ssao, Option<&Msaa>, Has<AoFloatPrecision>)>,
) {
    for (entity, ssao, msaa, float_precision) in &views {
        let key = SsaoKey {
            method: ssao.method,
            prepass: PrepassKey::of(msaa),
            format: ao_format(float_precision),
        };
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
