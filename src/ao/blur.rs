//! The paper's stage 4: smoothing the noisy AO (the [`AoBlur`] of the camera's
//! `Ssao`): the 4x4 box, or a separable bilateral Gaussian in two passes.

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

use super::resources::{AO_FORMAT, AoBindGroups, AoTextures, ao_shader_defs, ao_view_layout};
use super::settings::{AoBlur, Ssao};
use crate::NprSystems;
use crate::fullscreen::{FullscreenPass, draw_fullscreen, texture_layout};

pub(crate) struct BlurPlugin;

impl Plugin for BlurPlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "blur.wgsl");
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .add_systems(RenderStartup, init_blur_pipelines)
            .add_systems(Core3d, blur_node.in_set(NprSystems::Blur));
    }
}

#[derive(Resource)]
struct BlurPipelines {
    box_blur: CachedRenderPipelineId,
    horizontal: CachedRenderPipelineId,
    vertical: CachedRenderPipelineId,
}

fn init_blur_pipelines(
    mut commands: Commands,
    fullscreen: Res<FullscreenShader>,
    asset_server: Res<AssetServer>,
    pipeline_cache: Res<PipelineCache>,
) {
    // (view, G-buffer, AO input)
    let pass = FullscreenPass::new(
        vec![ao_view_layout(), texture_layout(), texture_layout()],
        load_embedded_asset!(asset_server.as_ref(), "blur.wgsl"),
        &fullscreen,
    );
    let queue = |label, def: &str| {
        let mut defs = ao_shader_defs();
        defs.push(def.into());
        pipeline_cache.queue_render_pipeline(pass.descriptor(
            label,
            None,
            defs,
            ColorTargetState::from(AO_FORMAT),
        ))
    };
    commands.insert_resource(BlurPipelines {
        box_blur: queue("npr_box_blur_pipeline", "BOX"),
        horizontal: queue("npr_bilateral_h_pipeline", "HORIZONTAL"),
        vertical: queue("npr_bilateral_v_pipeline", "VERTICAL"),
    });
}

fn blur_node(
    view: ViewQuery<(&Ssao, &AoTextures, &AoBindGroups, &ViewUniformOffset)>,
    pipelines: Res<BlurPipelines>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (ssao, textures, bind_groups, view_offset) = view.into_inner();
    let Some(blurred) = &textures.blurred_ao else {
        return;
    };
    // (pipeline, input, output) per pass.
    let passes = match (ssao.blur, &textures.blur_scratch, &bind_groups.blur_scratch) {
        (AoBlur::Box, _, _) => vec![(pipelines.box_blur, &bind_groups.raw_ao, blurred)],
        (AoBlur::Bilateral { .. }, Some(scratch), Some(scratch_group)) => vec![
            (pipelines.horizontal, &bind_groups.raw_ao, scratch),
            (pipelines.vertical, scratch_group, blurred),
        ],
        _ => return,
    };
    let Some(passes) = passes
        .into_iter()
        .map(|(id, input, output)| Some((pipeline_cache.get_render_pipeline(id)?, input, output)))
        .collect::<Option<Vec<_>>>()
    else {
        return;
    };
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let span = diagnostics.time_span(ctx.command_encoder(), "npr/blur");
    for (pipeline, input, output) in passes {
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
