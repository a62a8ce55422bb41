//! The AO part of the paper's stage 5: the blurred AO multiplied into the lit colour of
//! opaque geometry, after Bevy's opaque main pass and before transparent geometry.
//!
//! A multiplicative blend (`colour = destination * ao`) writes straight onto the main
//! texture: no copy of the colour target, and it works with any opaque material.

use bevy::{
    asset::{embedded_asset, load_embedded_asset},
    core_pipeline::{
        FullscreenShader,
        core_3d::{main_opaque_pass_3d, main_transparent_pass_3d},
        schedule::Core3d,
    },
    prelude::*,
    render::{
        Render, RenderApp, RenderStartup, RenderSystems,
        camera::ExtractedCamera,
        diagnostic::RecordDiagnostics,
        render_resource::*,
        renderer::{RenderContext, ViewQuery},
        view::{ViewTarget, ViewUniformOffset},
    },
};

use crate::ssao::AoResolution;
use crate::view::{
    AoBindGroups, ExtractedNpr, NprViewBindGroup, NprViewLayouts, draw_over_view,
    fullscreen_pipeline,
};

pub(crate) struct CompositePlugin;

impl Plugin for CompositePlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "composite.wgsl");
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .init_resource::<SpecializedRenderPipelines<CompositePipeline>>()
            .add_systems(
                RenderStartup,
                init_composite_pipeline.after(crate::view::init_layouts),
            )
            .add_systems(
                Render,
                prepare_composite_pipelines.in_set(RenderSystems::Prepare),
            )
            .add_systems(
                Core3d,
                composite_node
                    .after(main_opaque_pass_3d)
                    .before(main_transparent_pass_3d),
            );
    }
}

#[derive(Resource)]
pub(crate) struct CompositePipeline {
    layouts: NprViewLayouts,
    shader: Handle<Shader>,
    fullscreen: FullscreenShader,
}

fn init_composite_pipeline(
    mut commands: Commands,
    layouts: Res<NprViewLayouts>,
    fullscreen: Res<FullscreenShader>,
    asset_server: Res<AssetServer>,
) {
    commands.insert_resource(CompositePipeline {
        layouts: layouts.clone(),
        shader: load_embedded_asset!(asset_server.as_ref(), "composite.wgsl"),
        fullscreen: fullscreen.clone(),
    });
}

/// `colour = destination * source` on RGB; alpha kept.
const MULTIPLY: BlendState = BlendState {
    color: BlendComponent {
        src_factor: BlendFactor::Zero,
        dst_factor: BlendFactor::Src,
        operation: BlendOperation::Add,
    },
    alpha: BlendComponent {
        src_factor: BlendFactor::Zero,
        dst_factor: BlendFactor::One,
        operation: BlendOperation::Add,
    },
};

#[derive(Clone, PartialEq, Eq, Hash)]
pub(crate) struct CompositeKey {
    format: TextureFormat,
    resolution: AoResolution,
}

impl SpecializedRenderPipeline for CompositePipeline {
    type Key = CompositeKey;

    fn specialize(&self, key: CompositeKey) -> RenderPipelineDescriptor {
        let defs = match key.resolution {
            AoResolution::Full => vec![],
            AoResolution::Half => vec!["HALF_RESOLUTION".into()],
        };
        fullscreen_pipeline(
            "npr_composite_pipeline",
            vec![
                self.layouts.view.clone(),
                self.layouts.texture.clone(),
                self.layouts.texture.clone(),
            ],
            &self.fullscreen,
            self.shader.clone(),
            defs,
            ColorTargetState {
                format: key.format,
                blend: Some(MULTIPLY),
                write_mask: ColorWrites::ALL,
            },
        )
    }
}

#[derive(Component)]
pub(crate) struct CompositePipelineId(CachedRenderPipelineId);

fn prepare_composite_pipelines(
    mut commands: Commands,
    pipeline_cache: Res<PipelineCache>,
    mut pipelines: ResMut<SpecializedRenderPipelines<CompositePipeline>>,
    pipeline: Res<CompositePipeline>,
    views: Query<(Entity, &ExtractedNpr, &ViewTarget)>,
) {
    for (entity, npr, target) in &views {
        let Some(ssao) = npr.ssao else {
            continue;
        };
        let key = CompositeKey {
            format: target.main_texture_format(),
            resolution: ssao.resolution,
        };
        let id = pipelines.specialize(&pipeline_cache, &pipeline, key);
        commands.entity(entity).insert(CompositePipelineId(id));
    }
}

fn composite_node(
    view: ViewQuery<(
        &ExtractedCamera,
        &ViewTarget,
        &CompositePipelineId,
        &NprViewBindGroup,
        &AoBindGroups,
        &ViewUniformOffset,
    )>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (camera, target, pipeline_id, view_group, bind_groups, view_offset) = view.into_inner();
    let Some(pipeline) = pipeline_cache.get_render_pipeline(pipeline_id.0) else {
        return;
    };
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let span = diagnostics.time_span(ctx.command_encoder(), "npr/composite");
    draw_over_view(
        &mut ctx,
        "npr_composite",
        target.get_color_attachment(),
        camera.viewport.as_ref(),
        pipeline,
        &[
            (&view_group.0, &[view_offset.offset]),
            (&bind_groups.gbuffer, &[]),
            (&bind_groups.final_ao, &[]),
        ],
    );
    span.end(ctx.command_encoder());
}
