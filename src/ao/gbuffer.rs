//! The paper's stage 1: normals and depth as textures. Bevy's `DepthPrepass` and
//! `NormalPrepass` render them; this pass gathers them at the AO resolution into one
//! `Rgba32Float` texture (world normal, linear view depth) that the later passes read
//! with one fetch per tap.

use bevy::{
    asset::{embedded_asset, load_embedded_asset},
    core_pipeline::{FullscreenShader, schedule::Core3d},
    prelude::*,
    render::{
        RenderApp, RenderStartup,
        diagnostic::RecordDiagnostics,
        render_resource::*,
        renderer::{RenderContext, ViewQuery},
        view::ViewUniformOffset,
    },
};

use super::resources::{AoBindGroups, AoTextures, GBUFFER_FORMAT, ao_shader_defs, ao_view_layout};
use crate::NprSystems;
use crate::fullscreen::{FullscreenPass, draw_fullscreen};

pub(crate) struct GBufferPlugin;

impl Plugin for GBufferPlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "gbuffer.wgsl");
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .add_systems(RenderStartup, init_gbuffer_pipeline)
            .add_systems(Core3d, gbuffer_node.in_set(NprSystems::GBuffer));
    }
}

#[derive(Resource)]
struct GBufferPipeline(CachedRenderPipelineId);

fn init_gbuffer_pipeline(
    mut commands: Commands,
    fullscreen: Res<FullscreenShader>,
    asset_server: Res<AssetServer>,
    pipeline_cache: Res<PipelineCache>,
) {
    let pass = FullscreenPass::new(
        vec![ao_view_layout()],
        load_embedded_asset!(asset_server.as_ref(), "gbuffer.wgsl"),
        &fullscreen,
    );
    let descriptor = pass.descriptor(
        "npr_gbuffer_pipeline",
        None,
        ao_shader_defs(),
        ColorTargetState::from(GBUFFER_FORMAT),
    );
    commands.insert_resource(GBufferPipeline(
        pipeline_cache.queue_render_pipeline(descriptor),
    ));
}

fn gbuffer_node(
    view: ViewQuery<(&AoTextures, &AoBindGroups, &ViewUniformOffset)>,
    pipeline: Res<GBufferPipeline>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (textures, bind_groups, view_offset) = view.into_inner();
    let Some(pipeline) = pipeline_cache.get_render_pipeline(pipeline.0) else {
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
