//! Where [`AoApply`] has toon materials apply the AO themselves
//! ([`AoApply::AmbientOnly`], [`AoApply::BandShift`]): the camera's AO is drawn, by the
//! composite pipeline without its blend, into the material AO texture
//! (`crate::material_ao`) that `ToonMaterial` reads in the main pass, and the
//! composite then skips toon pixels. This module sizes the texture and draws (or
//! clears) it per camera.

use std::sync::atomic::Ordering;

use bevy::{
    camera::Viewport,
    core_pipeline::schedule::Core3d,
    prelude::*,
    render::{
        Extract, ExtractSchedule, RenderApp,
        camera::ExtractedCamera,
        diagnostic::RecordDiagnostics,
        render_resource::*,
        renderer::{RenderContext, RenderDevice, RenderQueue, ViewQuery},
        view::ViewUniformOffset,
    },
};

use super::composite::MaterialAoPipelineId;
use super::resources::AoBindGroups;
use super::settings::{AoApply, Ssao};
use crate::fullscreen::{cleared_to_white, draw_over_view};
use crate::material_ao::{MaterialAo, MaterialAoSizing};
use crate::schedule::NprSystems;

pub(crate) struct MaterialAoPassPlugin;

impl Plugin for MaterialAoPassPlugin {
    fn build(&self, app: &mut App) {
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .add_systems(ExtractSchedule, size_material_ao.in_set(MaterialAoSizing))
            .add_systems(Core3d, material_ao_node.in_set(NprSystems::MaterialAo));
    }
}

/// Sizes the [`MaterialAo`] texture for the cameras that need it, reallocating it (and
/// so marking the resource changed) only when its size changes.
fn size_material_ao(
    cameras: Extract<Query<(&Camera, &Ssao)>>,
    mut material_ao: ResMut<MaterialAo>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
) {
    let needed = cameras
        .iter()
        .filter(|(camera, ssao)| camera.is_active && ssao.apply != AoApply::Multiply)
        .filter_map(|(camera, _)| camera.physical_target_size())
        .reduce(UVec2::max);
    // Read through `Res`-like access first: only a reallocation marks it changed.
    if let Some(size) = material_ao.new_size(needed) {
        material_ao.reallocate(&device, &queue, size);
    }
}

/// What a view that draws its AO for its toon materials has.
type MaterialAoInputs = (
    &'static MaterialAoPipelineId,
    &'static AoBindGroups,
    &'static ViewUniformOffset,
);

/// A 3D camera whose toon materials apply its AO draws it into the material AO texture
/// over its viewport (the rest cleared to white); any other clears it to white, unless
/// it already is.
fn material_ao_node(
    view: ViewQuery<(&ExtractedCamera, Option<MaterialAoInputs>)>,
    material_ao: Res<MaterialAo>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (camera, inputs) = view.into_inner();
    let attachment = cleared_to_white(&material_ao.view);
    let drawn = inputs.and_then(|(id, bind_groups, view_offset)| {
        Some((
            pipeline_cache.get_render_pipeline(id.0)?,
            bind_groups,
            view_offset,
        ))
    });
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let Some((pipeline, bind_groups, view_offset)) = drawn else {
        // No AO of this camera's for its toon meshes: they read white. Cameras record
        // their passes in the order the GPU runs them, so the flag follows the texture.
        if !material_ao.white.swap(true, Ordering::Relaxed) {
            let span = diagnostics.time_span(ctx.command_encoder(), "npr/material_ao_clear");
            ctx.begin_tracked_render_pass(RenderPassDescriptor {
                label: Some("npr_material_ao_clear"),
                color_attachments: &[Some(attachment)],
                ..default()
            });
            span.end(ctx.command_encoder());
        }
        return;
    };
    material_ao.white.store(false, Ordering::Relaxed);
    // The camera's viewport, or its whole target: the texture may be larger (it fits
    // the largest camera), and the rest of it stays cleared.
    let viewport = camera.viewport.clone().or_else(|| {
        camera.physical_target_size.map(|size| Viewport {
            physical_size: size,
            ..default()
        })
    });
    let span = diagnostics.time_span(ctx.command_encoder(), "npr/material_ao");
    draw_over_view(
        &mut ctx,
        "npr_material_ao",
        attachment,
        viewport.as_ref(),
        pipeline,
        &[
            (&bind_groups.view, &[view_offset.offset]),
            (&bind_groups.gbuffer, &[]),
            (&bind_groups.final_ao, &[]),
        ],
    );
    span.end(ctx.command_encoder());
}
