//! The outline stage's render node: a view's edge pass, the horizontal distances for
//! wide lines, the suggestive contours, and the lines over the view, in that order
//! (`lines.rs` prepares what they draw with).

use bevy::{
    core_pipeline::schedule::Core3d,
    prelude::*,
    render::{
        RenderApp,
        camera::ExtractedCamera,
        diagnostic::RecordDiagnostics,
        render_resource::*,
        renderer::{RenderContext, ViewQuery},
        texture::CachedTexture,
        view::{ViewTarget, ViewUniformOffset},
    },
};

use super::lines::{OutlineBindGroups, OutlinePipelineIds, OutlineTextures};
use crate::fullscreen::{draw_fullscreen, draw_over_view};
use crate::schedule::NprSystems;

pub(super) struct OutlineNodePlugin;

impl Plugin for OutlineNodePlugin {
    fn build(&self, app: &mut App) {
        if let Some(render_app) = app.get_sub_app_mut(RenderApp) {
            render_app.add_systems(Core3d, outline_node.in_set(NprSystems::Outline));
        }
    }
}

/// A pass's pipeline, its output texture and that output as the next pass's input.
type PassDraw<'a> = (&'a RenderPipeline, &'a CachedTexture, &'a BindGroup);

/// The suggestive contours' facing, flag and line pipelines, the facing and flag
/// textures, and those as inputs.
type SuggestiveDraw<'a> = (
    [&'a RenderPipeline; 3],
    &'a [CachedTexture; 2],
    &'a [BindGroup; 2],
);

/// The horizontal-distance pass, if the lines take it (`Ok(None)`: they do not;
/// `Err`: it is not ready, so no line is drawn this frame).
fn distance_pass<'a>(
    ids: &OutlinePipelineIds,
    textures: &'a OutlineTextures,
    bind_groups: &'a OutlineBindGroups,
    pipeline: impl Fn(CachedRenderPipelineId) -> Option<&'a RenderPipeline>,
) -> Result<Option<PassDraw<'a>>, ()> {
    let Some(id) = ids.distance else {
        return Ok(None);
    };
    match (
        pipeline(id),
        textures.distance.as_ref(),
        bind_groups.distance.as_ref(),
    ) {
        (Some(pipeline), Some(texture), Some(group)) => Ok(Some((pipeline, texture, group))),
        _ => Err(()),
    }
}

/// The suggestive contours' passes, once they are ready (still compiling just after
/// they are switched on: the other lines are drawn meanwhile).
fn suggestive_passes<'a>(
    ids: &OutlinePipelineIds,
    textures: &'a OutlineTextures,
    bind_groups: &'a OutlineBindGroups,
    pipeline: impl Fn(CachedRenderPipelineId) -> Option<&'a RenderPipeline>,
) -> Option<SuggestiveDraw<'a>> {
    let [facing, flags, lines] = ids.suggestive?;
    Some((
        [pipeline(facing)?, pipeline(flags)?, pipeline(lines)?],
        textures.suggestive.as_ref()?,
        bind_groups.suggestive.as_ref()?,
    ))
}

/// The suggestive contours: every pixel's facing ratio, the flags, and their lines over
/// the view.
fn draw_suggestive(
    ctx: &mut RenderContext,
    ([facing, flags, lines], [facing_texture, flags_texture], [facing_group, flags_group]): SuggestiveDraw,
    view_group: (&BindGroup, &[u32]),
    target: &ViewTarget,
    camera: &ExtractedCamera,
) {
    draw_fullscreen(
        ctx.command_encoder(),
        "npr_outline_facing",
        &facing_texture.default_view,
        facing,
        &[view_group],
    );
    draw_fullscreen(
        ctx.command_encoder(),
        "npr_outline_suggestive",
        &flags_texture.default_view,
        flags,
        &[view_group, (facing_group, &[])],
    );
    draw_over_view(
        ctx,
        "npr_outline_suggestive_lines",
        target.get_unsampled_color_attachment(),
        camera.viewport.as_ref(),
        lines,
        &[view_group, (flags_group, &[])],
    );
}

fn outline_node(
    view: ViewQuery<(
        &ExtractedCamera,
        &ViewTarget,
        &OutlineTextures,
        &OutlineBindGroups,
        &OutlinePipelineIds,
        &ViewUniformOffset,
    )>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (camera, target, textures, bind_groups, ids, view_offset) = view.into_inner();
    let pipeline = |id| pipeline_cache.get_render_pipeline(id);
    let (Some(edges), Some(lines)) = (pipeline(ids.edges), pipeline(ids.lines)) else {
        return;
    };
    let Ok(distance) = distance_pass(ids, textures, bind_groups, pipeline) else {
        return;
    };
    let suggestive = suggestive_passes(ids, textures, bind_groups, pipeline);
    let view_group = (&bind_groups.view, &[view_offset.offset][..]);
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let span = diagnostics.time_span(ctx.command_encoder(), "npr/outline");
    // The pipeline and the bind group agree on the mask: both come from this frame's
    // `EntityMaskViews`.
    let edge_groups = match &bind_groups.entity_mask {
        Some(mask) => vec![view_group, (mask, &[][..])],
        None => vec![view_group],
    };
    draw_fullscreen(
        ctx.command_encoder(),
        "npr_outline_edges",
        &textures.edges.default_view,
        edges,
        &edge_groups,
    );
    let lines_input = match distance {
        Some((distance, texture, group)) => {
            draw_fullscreen(
                ctx.command_encoder(),
                "npr_outline_distance",
                &texture.default_view,
                distance,
                &[view_group, (&bind_groups.edges, &[])],
            );
            group
        }
        None => &bind_groups.edges,
    };
    // Onto the resolved image: with MSAA the lines are drawn once per pixel, already
    // anti-aliased by their coverage ramp. Suggestive contours first, under the others.
    if let Some(suggestive) = suggestive {
        draw_suggestive(&mut ctx, suggestive, view_group, target, camera);
    }
    draw_over_view(
        &mut ctx,
        "npr_outline_lines",
        target.get_unsampled_color_attachment(),
        camera.viewport.as_ref(),
        lines,
        &[view_group, (lines_input, &[])],
    );
    span.end(ctx.command_encoder());
}
