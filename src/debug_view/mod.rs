//! Per-camera debug view: draw one of the NPR buffers instead of the scene.

use bevy::{
    asset::{embedded_asset, load_embedded_asset},
    core_pipeline::{FullscreenShader, prepass::ViewPrepassTextures, schedule::Core3d},
    ecs::query::QueryItem,
    pbr::{ScreenSpaceAmbientOcclusion, ScreenSpaceAmbientOcclusionResources},
    prelude::*,
    render::{
        Render, RenderApp, RenderStartup, RenderSystems,
        camera::ExtractedCamera,
        extract_component::{ExtractComponent, ExtractComponentPlugin},
        render_resource::*,
        renderer::{RenderContext, RenderDevice, ViewQuery},
        sync_component::SyncComponent,
        view::{Msaa, ViewTarget, ViewUniformOffset, ViewUniforms},
    },
};

use crate::NprSystems;
use crate::ao::{
    AoResolution, Ssao,
    resources::{AoBindGroups, AoFloatPrecision, ao_shader_defs, ao_view_layout, gbuffer_layout},
};
use crate::fullscreen::{FullscreenPass, draw_over_view, texture_bind_group, texture_layout};
use crate::outline::{Outlines, lines::OutlineBindGroups};
use crate::prepass::{PrepassKey, view_bind_group, view_layout};

/// Draws one of the camera's NPR buffers to its target instead of the scene (after
/// tonemapping and upscaling, straight into the camera's output, so the values are
/// shown as they are). `Depth`, `Normals`, `RawAo` and `BlurredAo` need
/// [`Ssao`] on the same camera, `Edges` needs [`Outlines`], `BevySsao` Bevy's
/// [`ScreenSpaceAmbientOcclusion`]; without it the scene is drawn, with one warning.
/// `Off` (the default) costs nothing.
///
/// On an 8-bit sRGB target the buffer's value `v` is stored as the byte
/// `round(255 * v)`, so screenshots of `RawAo` and `BlurredAo` are the AO values
/// themselves. On a float target (`Rgba32Float`, `Rgba16Float`) the raw values are
/// written unclamped: linear depth in world units (the sky is
/// [`SKY_DEPTH`](crate::prepass::SKY_DEPTH)), unit normals, AO; a NaN stays a NaN.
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
    /// SSAO after the blur (and the temporal accumulation): what is multiplied into the
    /// colour, at half resolution upsampled depth-aware as the composite does.
    BlurredAo,
    /// Detected edges: silhouettes red, ridges green, valleys blue, before widening.
    Edges,
    /// Bevy's own SSAO result (white = unoccluded), on a camera with Bevy's
    /// [`ScreenSpaceAmbientOcclusion`] instead of [`Ssao`]: to compare the two on the
    /// same scene.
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

    /// The AO chain's views: drawn from the AO textures.
    fn reads_ao(self) -> bool {
        matches!(
            self,
            NprDebugView::Depth
                | NprDebugView::Normals
                | NprDebugView::RawAo
                | NprDebugView::BlurredAo
        )
    }

    /// Whether a camera with these components has the buffer this view shows.
    fn has_source(self, ssao: bool, outlines: bool, bevy_ssao: bool) -> bool {
        match self {
            NprDebugView::Off => false,
            NprDebugView::Edges => outlines,
            NprDebugView::BevySsao => bevy_ssao,
            _ => ssao,
        }
    }
}

pub(crate) struct DebugViewPlugin;

impl Plugin for DebugViewPlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "debug_view.wgsl");
        app.register_type::<NprDebugView>()
            .add_plugins(ExtractComponentPlugin::<NprDebugView>::default())
            .add_systems(PostUpdate, warn_debug_view_without_source);
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .init_resource::<SpecializedRenderPipelines<DebugViewPipeline>>()
            .add_systems(RenderStartup, init_debug_view_pipeline)
            .add_systems(
                Render,
                (
                    ask_for_float_ao.in_set(RenderSystems::Queue),
                    prepare_debug_view_pipelines.in_set(RenderSystems::Prepare),
                ),
            )
            .add_systems(Core3d, debug_view_node.in_set(NprSystems::DebugView));
    }
}

/// What the debug view needs to know of the camera's other components.
type DebugViewSources = (
    &'static NprDebugView,
    Has<Ssao>,
    Has<Outlines>,
    Has<ScreenSpaceAmbientOcclusion>,
);

impl SyncComponent for NprDebugView {
    /// The view's pipeline goes with it.
    type Target = (NprDebugView, DebugViewPipelineId);
}

impl ExtractComponent for NprDebugView {
    type QueryData = DebugViewSources;
    type QueryFilter = With<Camera>;
    type Out = NprDebugView;

    /// `Off`, and views of buffers the camera does not have, extract as nothing.
    fn extract_component(
        (view, ssao, outlines, bevy_ssao): QueryItem<'_, '_, Self::QueryData>,
    ) -> Option<NprDebugView> {
        view.has_source(ssao, outlines, bevy_ssao).then_some(*view)
    }
}

fn warn_debug_view_without_source(
    cameras: Query<(Entity, DebugViewSources), Changed<NprDebugView>>,
) {
    for (entity, (view, ssao, outlines, bevy_ssao)) in &cameras {
        if *view != NprDebugView::Off && !view.has_source(ssao, outlines, bevy_ssao) {
            warn!(
                "camera {entity}: NprDebugView::{view:?} shows a buffer of a stage this \
                 camera does not run (Ssao for AO, depth and normals; Outlines for edges; \
                 Bevy's ScreenSpaceAmbientOcclusion for BevySsao); the scene is drawn \
                 instead"
            );
        }
    }
}

#[derive(Resource)]
struct DebugViewPipeline(FullscreenPass);

fn init_debug_view_pipeline(
    mut commands: Commands,
    fullscreen: Res<FullscreenShader>,
    asset_server: Res<AssetServer>,
) {
    commands.insert_resource(DebugViewPipeline(FullscreenPass::new(
        load_embedded_asset!(asset_server.as_ref(), "debug_view.wgsl"),
        &fullscreen,
    )));
}

fn plain_view_layout(key: PrepassKey) -> BindGroupLayoutDescriptor {
    view_layout("npr_debug_view_layout", None, key)
}

impl SpecializedRenderPipeline for DebugViewPipeline {
    /// The view, the format of the camera's output texture, how the prepass is bound,
    /// and whether the AO is at half resolution (upsampled as the composite does).
    type Key = (NprDebugView, TextureFormat, PrepassKey, bool);

    fn specialize(&self, (mode, format, key, half): Self::Key) -> RenderPipelineDescriptor {
        let mut defs = match mode {
            NprDebugView::Depth => vec!["DEPTH".into()],
            NprDebugView::Normals => vec!["NORMALS".into()],
            NprDebugView::Edges => vec!["EDGES".into()],
            NprDebugView::BevySsao => vec!["BEVY_SSAO".into()],
            NprDebugView::BlurredAo => vec!["APPLIED_AO".into()],
            NprDebugView::Off | NprDebugView::RawAo => vec![],
        };
        if half {
            defs.push("HALF_RESOLUTION".into());
        }
        if format.is_srgb() {
            defs.push("SRGB_TARGET".into());
        }
        if is_float_target(format) {
            defs.push("RAW_VALUES".into());
        }
        let layout = if mode.reads_ao() {
            defs.extend(ao_shader_defs());
            // (AO view, G-buffer, AO)
            vec![ao_view_layout(key), gbuffer_layout(), texture_layout()]
        } else {
            // (view, edges or Bevy's AO)
            vec![plain_view_layout(key), texture_layout()]
        };
        self.0.descriptor(
            "npr_debug_view_pipeline",
            None,
            layout,
            key,
            defs,
            ColorTargetState::from(format),
        )
    }
}

/// Whether the output takes raw floats: the debug view writes the buffers' values
/// there as they are.
fn is_float_target(format: TextureFormat) -> bool {
    matches!(
        format,
        TextureFormat::Rgba32Float | TextureFormat::Rgba16Float
    )
}

/// An AO view on a float target asks the AO chain for float AO textures, so that the
/// values read back are the passes' own, NaN included.
fn ask_for_float_ao(
    mut commands: Commands,
    views: Query<(
        Entity,
        Option<&NprDebugView>,
        &ViewTarget,
        Has<AoFloatPrecision>,
    )>,
) {
    for (entity, mode, target, asked) in &views {
        let wants = mode.is_some_and(|m| m.reads_ao())
            && target
                .out_texture_view_format()
                .is_some_and(is_float_target);
        match (wants, asked) {
            (true, false) => {
                commands.entity(entity).insert(AoFloatPrecision);
            }
            (false, true) => {
                commands.entity(entity).remove::<AoFloatPrecision>();
            }
            _ => {}
        }
    }
}

/// Render-world state of a view: `pub` because `SyncComponent::Target` names it, in a
/// private module so that it is not part of the API.
mod view_state {
    use bevy::{prelude::*, render::render_resource::CachedRenderPipelineId};

    /// The view's debug-view pipeline.
    #[derive(Component)]
    pub struct DebugViewPipelineId(pub(super) CachedRenderPipelineId);
}
use view_state::DebugViewPipelineId;

/// What a view's debug-view pipeline is specialised on.
type DebugViewPipelineItem = (
    Entity,
    &'static NprDebugView,
    &'static ViewTarget,
    Option<&'static Msaa>,
    Option<&'static Ssao>,
);

fn prepare_debug_view_pipelines(
    mut commands: Commands,
    pipeline_cache: Res<PipelineCache>,
    mut pipelines: ResMut<SpecializedRenderPipelines<DebugViewPipeline>>,
    pipeline: Res<DebugViewPipeline>,
    views: Query<DebugViewPipelineItem>,
) {
    for (entity, mode, target, msaa, ssao) in &views {
        let Some(format) = target.out_texture_view_format() else {
            continue;
        };
        let half = ssao.is_some_and(|s| s.resolution == AoResolution::Half);
        let key = (*mode, format, PrepassKey::of(msaa), half);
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
        &'static NprDebugView,
        &'static ViewTarget,
        &'static DebugViewPipelineId,
        &'static ViewPrepassTextures,
        Option<&'static AoBindGroups>,
        Option<&'static OutlineBindGroups>,
        Option<&'static ScreenSpaceAmbientOcclusionResources>,
        &'static ViewUniformOffset,
        Option<&'static Msaa>,
    ),
>;

fn debug_view_node(
    view: DebugViewQuery,
    pipeline_cache: Res<PipelineCache>,
    render_device: Res<RenderDevice>,
    view_uniforms: Res<ViewUniforms>,
    mut ctx: RenderContext,
) {
    let (camera, mode, target, pipeline_id, prepass, ao, outlines, bevy_ssao, view_offset, msaa) =
        view.into_inner();
    let (Some(pipeline), Some(attachment)) = (
        pipeline_cache.get_render_pipeline(pipeline_id.0),
        target.out_texture_color_attachment(None),
    ) else {
        return;
    };
    let offset = [view_offset.offset];
    // Edges and Bevy's AO need only the view; a debug view can afford new bind groups
    // per frame (Bevy's AO texture is re-created with the view anyway).
    let plain_view = || {
        view_bind_group(
            "npr_debug_view_bind_group",
            &render_device,
            &pipeline_cache,
            &plain_view_layout(PrepassKey::of(msaa)),
            &view_uniforms,
            prepass,
            None,
        )
    };
    let (view_group, input_group);
    let groups: Vec<(&BindGroup, &[u32])> = match (mode, ao, outlines, bevy_ssao) {
        (NprDebugView::RawAo, Some(ao), ..) => {
            vec![(&ao.view, &offset), (&ao.gbuffer, &[]), (&ao.raw_ao, &[])]
        }
        (mode, Some(ao), ..) if mode.reads_ao() => {
            vec![(&ao.view, &offset), (&ao.gbuffer, &[]), (&ao.final_ao, &[])]
        }
        (NprDebugView::Edges, _, Some(outlines), _) => {
            let Some(group) = plain_view() else {
                return;
            };
            view_group = group;
            vec![(&view_group, &offset), (&outlines.edges, &[])]
        }
        (NprDebugView::BevySsao, .., Some(bevy_ssao)) => {
            let Some(group) = plain_view() else {
                return;
            };
            view_group = group;
            input_group = texture_bind_group(
                &render_device,
                &pipeline_cache,
                "npr_bevy_ssao_bind_group",
                &bevy_ssao
                    .screen_space_ambient_occlusion_texture
                    .default_view,
            );
            vec![(&view_group, &offset), (&input_group, &[])]
        }
        _ => return,
    };
    draw_over_view(
        &mut ctx,
        "npr_debug_view",
        attachment,
        camera.viewport.as_ref(),
        pipeline,
        &groups,
    );
}
