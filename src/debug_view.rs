//! Per-camera debug view: draw one of the NPR buffers instead of the scene.

use bevy::{
    asset::{embedded_asset, load_embedded_asset},
    core_pipeline::{
        FullscreenShader,
        schedule::{Core3d, Core3dSystems},
        upscaling::upscaling,
    },
    pbr::ScreenSpaceAmbientOcclusionResources,
    prelude::*,
    render::{
        Render, RenderApp, RenderStartup, RenderSystems,
        camera::ExtractedCamera,
        render_resource::*,
        renderer::{RenderContext, RenderDevice, ViewQuery},
        view::{ViewTarget, ViewUniformOffset},
    },
};

use crate::outline::OutlineBindGroups;
use crate::view::{
    AoBindGroups, ExtractedNpr, NprViewBindGroup, NprViewLayouts, draw_over_view,
    fullscreen_pipeline, texture_bind_group,
};

/// Draws one of the camera's NPR buffers to its target instead of the scene (after
/// tonemapping, so the values are shown as they are). `Depth`, `Normals`, `RawAo` and
/// `BlurredAo` need [`Ssao`](crate::ssao::Ssao) on the same camera, `Edges` needs
/// [`Outlines`](crate::outline::Outlines); without it the scene is drawn, with one
/// warning. `Off` (the default) costs nothing.
///
/// The buffer's value `v` is stored as the byte `round(255 * v)` in an 8-bit sRGB
/// target, so screenshots of `RawAo` and `BlurredAo` are the AO values themselves.
#[derive(Component, Reflect, Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[reflect(Component, Default, Debug, Clone, PartialEq, Hash)]
pub enum NprDebugView {
    /// The scene, as rendered.
    #[default]
    Off,
    /// Linear view depth: 1 at the camera, 0.5 at 16 AO radii, black sky.
    Depth,
    /// World-space normals as `n * 0.5 + 0.5`.
    Normals,
    /// SSAO before the blur (white = unoccluded).
    RawAo,
    /// SSAO after the blur: what is multiplied into the colour.
    BlurredAo,
    /// Detected edges: silhouettes red, ridges green, valleys blue, before widening.
    Edges,
    /// Bevy's own SSAO result (white = unoccluded), on a camera with Bevy's
    /// [`ScreenSpaceAmbientOcclusion`](bevy::pbr::ScreenSpaceAmbientOcclusion) instead
    /// of [`Ssao`](crate::ssao::Ssao): to compare the two on the same scene.
    BevySsao,
}

impl NprDebugView {
    /// Every view, in declaration order (for menus and command-line options).
    pub const ALL: [NprDebugView; 7] = [
        NprDebugView::Off,
        NprDebugView::Depth,
        NprDebugView::Normals,
        NprDebugView::RawAo,
        NprDebugView::BlurredAo,
        NprDebugView::Edges,
        NprDebugView::BevySsao,
    ];
}

pub(crate) struct DebugViewPlugin;

impl Plugin for DebugViewPlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "debug_view.wgsl");
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .init_resource::<SpecializedRenderPipelines<DebugViewPipeline>>()
            .add_systems(
                RenderStartup,
                init_debug_view_pipeline.after(crate::view::init_layouts),
            )
            .add_systems(
                Render,
                prepare_debug_view_pipelines.in_set(RenderSystems::Prepare),
            )
            .add_systems(
                Core3d,
                debug_view_node
                    .after(Core3dSystems::PostProcess)
                    .before(upscaling),
            );
    }
}

#[derive(Resource)]
pub(crate) struct DebugViewPipeline {
    layouts: NprViewLayouts,
    shader: Handle<Shader>,
    fullscreen: FullscreenShader,
}

fn init_debug_view_pipeline(
    mut commands: Commands,
    layouts: Res<NprViewLayouts>,
    fullscreen: Res<FullscreenShader>,
    asset_server: Res<AssetServer>,
) {
    commands.insert_resource(DebugViewPipeline {
        layouts: layouts.clone(),
        shader: load_embedded_asset!(asset_server.as_ref(), "debug_view.wgsl"),
        fullscreen: fullscreen.clone(),
    });
}

impl SpecializedRenderPipeline for DebugViewPipeline {
    type Key = (NprDebugView, TextureFormat);

    fn specialize(&self, (mode, format): Self::Key) -> RenderPipelineDescriptor {
        let defs = match mode {
            NprDebugView::Depth => vec!["DEPTH".into()],
            NprDebugView::Normals => vec!["NORMALS".into()],
            NprDebugView::Edges => vec!["EDGES".into()],
            NprDebugView::BevySsao => vec!["BEVY_SSAO".into()],
            _ => vec![],
        };
        // Edges: (view, edges); Bevy's SSAO: (view, its AO); the others: (view,
        // G-buffer, AO).
        let texture_groups = match mode {
            NprDebugView::Edges | NprDebugView::BevySsao => 1,
            _ => 2,
        };
        let mut layout = vec![self.layouts.view.clone()];
        layout.extend(std::iter::repeat_n(
            self.layouts.texture.clone(),
            texture_groups,
        ));
        fullscreen_pipeline(
            "npr_debug_view_pipeline",
            layout,
            &self.fullscreen,
            self.shader.clone(),
            defs,
            ColorTargetState::from(format),
        )
    }
}

#[derive(Component)]
pub(crate) struct DebugViewPipelineId(CachedRenderPipelineId);

fn prepare_debug_view_pipelines(
    mut commands: Commands,
    pipeline_cache: Res<PipelineCache>,
    mut pipelines: ResMut<SpecializedRenderPipelines<DebugViewPipeline>>,
    pipeline: Res<DebugViewPipeline>,
    views: Query<(Entity, &ExtractedNpr, &ViewTarget)>,
) {
    for (entity, npr, target) in &views {
        if npr.debug_view == NprDebugView::Off {
            commands.entity(entity).remove::<DebugViewPipelineId>();
            continue;
        }
        let key = (npr.debug_view, target.main_texture_format());
        let id = pipelines.specialize(&pipeline_cache, &pipeline, key);
        commands.entity(entity).insert(DebugViewPipelineId(id));
    }
}

/// What the debug view reads of the current view.
type DebugViewQuery<'w, 's> = ViewQuery<
    'w,
    's,
    (
        &'static ExtractedCamera,
        &'static ExtractedNpr,
        &'static ViewTarget,
        &'static DebugViewPipelineId,
        &'static NprViewBindGroup,
        Option<&'static AoBindGroups>,
        Option<&'static OutlineBindGroups>,
        Option<&'static ScreenSpaceAmbientOcclusionResources>,
        &'static ViewUniformOffset,
    ),
>;

fn debug_view_node(
    view: DebugViewQuery,
    pipeline_cache: Res<PipelineCache>,
    debug_pipeline: Res<DebugViewPipeline>,
    render_device: Res<RenderDevice>,
    mut ctx: RenderContext,
) {
    let (camera, npr, target, pipeline_id, view_group, ao, outlines, bevy_ssao, view_offset) =
        view.into_inner();
    let Some(pipeline) = pipeline_cache.get_render_pipeline(pipeline_id.0) else {
        return;
    };
    // Bevy's AO texture is re-created with the view; a debug view can afford a new
    // bind group per frame.
    let bevy_ssao_group = bevy_ssao
        .filter(|_| npr.debug_view == NprDebugView::BevySsao)
        .map(|resources| {
            texture_bind_group(
                &render_device,
                &pipeline_cache,
                &debug_pipeline.layouts,
                "npr_bevy_ssao_bind_group",
                &resources.screen_space_ambient_occlusion_texture,
            )
        });
    let view_group = (&view_group.0, &[view_offset.offset][..]);
    let groups = match (npr.debug_view, ao, outlines) {
        (NprDebugView::Edges, _, Some(outlines)) => vec![view_group, (&outlines.edges, &[])],
        (NprDebugView::BevySsao, ..) => match &bevy_ssao_group {
            Some(group) => vec![view_group, (group, &[])],
            None => return,
        },
        (NprDebugView::RawAo, Some(ao), _) => {
            vec![view_group, (&ao.gbuffer, &[]), (&ao.raw_ao, &[])]
        }
        (NprDebugView::Edges, ..) | (_, None, _) => return,
        (_, Some(ao), _) => vec![view_group, (&ao.gbuffer, &[]), (&ao.final_ao, &[])],
    };
    draw_over_view(
        &mut ctx,
        "npr_debug_view",
        target.get_unsampled_color_attachment(),
        camera.viewport.as_ref(),
        pipeline,
        &groups,
    );
}
