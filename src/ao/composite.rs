//! The AO part of the paper's stage 5: the blurred AO multiplied into the lit colour of
//! opaque geometry, after Bevy's opaque main pass and before transparent geometry.
//!
//! A multiplicative blend (`colour = destination * ao`) writes straight onto the main
//! texture: no copy of the colour target, and it works with any opaque material. The
//! same pipeline, without the blend, packs the AO texels that toon materials upsample
//! themselves (`apply.rs`); a camera that has them do so skips their pixels here, or
//! runs no composite at all where it sees no other surface.

use bevy::{
    asset::embedded_asset,
    core_pipeline::schedule::Core3d,
    prelude::*,
    render::{
        GpuResourceAppExt, Render, RenderApp, RenderSystems,
        camera::ExtractedCamera,
        diagnostic::RecordDiagnostics,
        render_resource::*,
        renderer::{RenderContext, ViewQuery},
        view::{Msaa, ViewTarget, ViewUniformOffset},
    },
};

use super::apply::{AoAppliers, MaterialAoDraw};
use super::resources::{AoBindGroups, ao_shader_defs, ao_view_layout, gbuffer_layout};
use super::settings::{AoResolution, Ssao};
use crate::fullscreen::fullscreen_pipeline;
use crate::fullscreen::{draw_over_view, texture_layout};
use crate::material_ao::MATERIAL_AO_FORMAT;
use crate::prepass::PrepassKey;
use crate::schedule::NprSystems;

pub(crate) struct CompositePlugin;

impl Plugin for CompositePlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "composite.wgsl");
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .init_resource::<SpecializedRenderPipelines<CompositePipeline>>()
            .init_gpu_resource::<CompositePipeline>()
            .add_systems(
                Render,
                prepare_composite_pipelines.in_set(RenderSystems::Prepare),
            )
            .add_systems(Core3d, composite_node.in_set(NprSystems::Composite));
    }
}

fullscreen_pipeline!(CompositePipeline, "composite.wgsl");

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

/// What a composite pipeline writes.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
enum CompositeOutput {
    /// The AO (towards the tint) multiplied into the main texture.
    Multiply,
    /// As `Multiply`, except on toon materials' pixels (they apply the AO themselves).
    MultiplyOtherMaterials,
    /// The AO with the G-buffer's depth and normal, texel for texel at the AO's
    /// resolution, into the material AO texture toon materials read and upsample.
    Material,
}

impl CompositeOutput {
    /// Into the main texture, or into the material AO texture.
    fn into_main_texture(self) -> bool {
        matches!(self, Self::Multiply | Self::MultiplyOtherMaterials)
    }
}

#[derive(Clone, PartialEq, Eq, Hash)]
struct CompositeKey {
    format: TextureFormat,
    resolution: AoResolution,
    /// The camera's samples: with MSAA the AO is multiplied into every sample of the
    /// main texture, so edges keep their coverage when the main texture is resolved.
    /// (The material AO texture has one sample; the prepass is read multisampled.)
    samples: u32,
    output: CompositeOutput,
}

impl SpecializedRenderPipeline for CompositePipeline {
    type Key = CompositeKey;

    fn specialize(&self, key: CompositeKey) -> RenderPipelineDescriptor {
        let mut defs = ao_shader_defs();
        if key.resolution == AoResolution::Half {
            defs.push("HALF_RESOLUTION".into());
        }
        match key.output {
            CompositeOutput::Multiply => {}
            CompositeOutput::MultiplyOtherMaterials => defs.push("SKIP_TOON_MATERIALS".into()),
            CompositeOutput::Material => defs.push("MATERIAL_TEXELS".into()),
        }
        let into_main = key.output.into_main_texture();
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
                blend: into_main.then_some(MULTIPLY),
                write_mask: ColorWrites::ALL,
            },
        );
        // The fragment shader runs once per pixel and its result is blended into every
        // covered sample.
        descriptor.multisample.count = if into_main { key.samples } else { 1 };
        descriptor
    }
}

/// A view's composite pipeline, if it runs one ([`AoAppliers::composite`]); for a view
/// whose toon materials apply the AO, also the plain multiply, drawn instead while the
/// material AO pipeline is not ready (so that toon pixels are never left without AO
/// while it compiles).
#[derive(Component)]
pub struct CompositePipelineId {
    composite: Option<CachedRenderPipelineId>,
    until_material_ao: Option<CachedRenderPipelineId>,
}

fn prepare_composite_pipelines(
    mut commands: Commands,
    pipeline_cache: Res<PipelineCache>,
    mut pipelines: ResMut<SpecializedRenderPipelines<CompositePipeline>>,
    pipeline: Res<CompositePipeline>,
    views: Query<(Entity, &Ssao, &AoAppliers, &ViewTarget, Option<&Msaa>)>,
) {
    for (entity, ssao, appliers, target, msaa) in &views {
        let mut specialize = |format, output| {
            let key = CompositeKey {
                format,
                resolution: ssao.resolution,
                samples: msaa.map_or(1, Msaa::samples),
                output,
            };
            pipelines.specialize(&pipeline_cache, &pipeline, key)
        };
        let main_format = target.main_texture_format();
        // With material AO, the composite that skips toon pixels is specialized even on
        // a frame that does not draw it, so that it is ready when a mesh of another
        // material comes into view; and the plain multiply, drawn while the material
        // AO pipeline compiles.
        let skipping_toon = appliers
            .material_mode
            .map(|_| specialize(main_format, CompositeOutput::MultiplyOtherMaterials));
        let ids = CompositePipelineId {
            composite: appliers.composite.then(|| {
                skipping_toon.unwrap_or_else(|| specialize(main_format, CompositeOutput::Multiply))
            }),
            until_material_ao: appliers
                .material_mode
                .map(|_| specialize(main_format, CompositeOutput::Multiply)),
        };
        let mut entity = commands.entity(entity);
        entity.insert(ids);
        match appliers.material_mode {
            Some(mode) => {
                entity.insert(MaterialAoDraw {
                    id: specialize(MATERIAL_AO_FORMAT, CompositeOutput::Material),
                    use_texel: mode.texel(ssao.tint.to_linear(), ssao.resolution.divisor()),
                });
            }
            None => {
                entity.remove::<MaterialAoDraw>();
            }
        }
    }
}

/// A view's composite pipelines, and whether it draws material AO.
type CompositeIds = (
    &'static CompositePipelineId,
    Option<&'static MaterialAoDraw>,
);

fn composite_node(
    view: ViewQuery<(
        &ExtractedCamera,
        &ViewTarget,
        CompositeIds,
        &AoBindGroups,
        &ViewUniformOffset,
    )>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (camera, target, (ids, material_ao), bind_groups, view_offset) = view.into_inner();
    // The material AO pass (earlier this frame) drew only if its pipeline was ready.
    let material_ao_drawn =
        material_ao.is_some_and(|id| pipeline_cache.get_render_pipeline(id.id).is_some());
    let id = match ids.until_material_ao {
        Some(multiply) if !material_ao_drawn => Some(multiply),
        _ => ids.composite,
    };
    let Some(pipeline) = id.and_then(|id| pipeline_cache.get_render_pipeline(id)) else {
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
