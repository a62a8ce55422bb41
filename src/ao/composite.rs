//! The AO part of the paper's stage 5: the blurred AO multiplied into the lit colour of
//! opaque geometry, after Bevy's opaque main pass and before transparent geometry.
//!
//! A multiplicative blend (`colour = destination * ao`) writes straight onto the main
//! texture: no copy of the colour target, and it works with any opaque material.

use bevy::{
    asset::{embedded_asset, load_embedded_asset},
    core_pipeline::{FullscreenShader, schedule::Core3d},
    prelude::*,
    render::{
        Render, RenderApp, RenderStartup, RenderSystems,
        camera::ExtractedCamera,
        diagnostic::RecordDiagnostics,
        render_resource::*,
        renderer::{RenderContext, ViewQuery},
        view::{Msaa, ViewTarget, ViewUniformOffset},
    },
};

use super::resources::{AoBindGroups, ao_shader_defs, ao_view_layout, gbuffer_layout};
use super::settings::{AoResolution, Ssao};
use crate::NprSystems;
use crate::fullscreen::{FullscreenPass, draw_over_view, texture_layout};
use crate::prepass::PrepassKey;

pub(crate) struct CompositePlugin;

impl Plugin for CompositePlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "composite.wgsl");
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .init_resource::<SpecializedRenderPipelines<CompositePipeline>>()
            .add_systems(RenderStartup, init_composite_pipeline)
            .add_systems(
                Render,
                prepare_composite_pipelines.in_set(RenderSystems::Prepare),
            )
            .add_systems(Core3d, composite_node.in_set(NprSystems::Composite));
    }
}

#[derive(Resource)]
struct CompositePipeline(FullscreenPass);

fn init_composite_pipeline(
    mut commands: Commands,
    fullscreen: Res<FullscreenShader>,
    asset_server: Res<AssetServer>,
) {
    commands.insert_resource(CompositePipeline(FullscreenPass::new(
        load_embedded_asset!(asset_server.as_ref(), "composite.wgsl"),
        &fullscreen,
    )));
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
struct CompositeKey {
    format: TextureFormat,
    resolution: AoResolution,
    /// The main texture's samples: with MSAA the AO is multiplied into every sample,
    /// so edges keep their coverage when the main texture is resolved.
    samples: u32,
}

impl SpecializedRenderPipeline for CompositePipeline {
    type Key = CompositeKey;

    fn specialize(&self, key: CompositeKey) -> RenderPipelineDescriptor {
        let mut defs = ao_shader_defs();
        if key.resolution == AoResolution::Half {
            defs.push("HALF_RESOLUTION".into());
        }
        let prepass = PrepassKey {
            multisampled: key.samples > 1,
        };
        let mut descriptor = self.0.descriptor(
            "npr_composite_pipeline",
            None,
            // (view, G-buffer, final AO)
            vec![ao_view_layout(prepass), gbuffer_layout(), texture_layout()],
            prepass,
            defs,
            ColorTargetState {
                format: key.format,
                blend: Some(MULTIPLY),
                write_mask: ColorWrites::ALL,
            },
        );
        // The fragment shader runs once per pixel and its result is blended into every
        // covered sample.
        descriptor.multisample.count = key.samples;
        descriptor
    }
}

#[derive(Component)]
struct CompositePipelineId(CachedRenderPipelineId);

fn prepare_composite_pipelines(
    mut commands: Commands,
    pipeline_cache: Res<PipelineCache>,
    mut pipelines: ResMut<SpecializedRenderPipelines<CompositePipeline>>,
    pipeline: Res<CompositePipeline>,
    views: Query<(Entity, &Ssao, &ViewTarget, Option<&Msaa>)>,
    stale: Query<Entity, (With<CompositePipelineId>, Without<Ssao>)>,
) {
    for entity in &stale {
        commands.entity(entity).remove::<CompositePipelineId>();
    }
    for (entity, ssao, target, msaa) in &views {
        let key = CompositeKey {
            format: target.main_texture_format(),
            resolution: ssao.resolution,
            samples: msaa.map_or(1, Msaa::samples),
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
        &AoBindGroups,
        &ViewUniformOffset,
    )>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (camera, target, pipeline_id, bind_groups, view_offset) = view.into_inner();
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
            (&bind_groups.view, &[view_offset.offset]),
            (&bind_groups.gbuffer, &[]),
            (&bind_groups.final_ao, &[]),
        ],
    );
    span.end(ctx.command_encoder());
}
