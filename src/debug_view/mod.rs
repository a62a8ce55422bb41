//! Per-camera debug view: draw one of the NPR buffers instead of the scene.
//!
//! The debug view knows no stage. A stage that has buffers to show says so twice: in
//! the main world, which views its component serves (`serve_debug_views`, for the
//! warning when a camera asks for a buffer it does not have), and in the render world,
//! by inserting a `DebugSource` on each view whose [`NprDebugView`] it serves, in
//! `DebugSources`: its fragment shader, shader defs, layouts and bind groups. This
//! module specialises a pipeline from that and draws it over the camera's output.
//! Adding a stage's view touches that stage only (and the enum's variant).

use bevy::{
    asset::{embedded_asset, load_embedded_asset},
    core_pipeline::{FullscreenShader, prepass::ViewPrepassTextures, schedule::Core3d},
    ecs::{component::ComponentId, query::QueryItem, system::SystemParam},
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
    shader::ShaderDefVal,
};

use crate::fullscreen::{FullscreenPass, draw_over_view, texture_bind_group, texture_layout};
use crate::prepass::{PrepassKey, view_bind_group, view_layout};
use crate::schedule::NprSystems;

/// Draws one of the camera's NPR buffers to its target instead of the scene (after
/// tonemapping and upscaling, straight into the camera's output, so the values are
/// shown as they are). `Depth`, `Normals`, `RawAo` and `BlurredAo` need
/// [`Ssao`](crate::ao::Ssao) on the same camera, `Edges` needs
/// [`Outlines`](crate::outline::Outlines), `BevySsao` Bevy's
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
    /// [`ScreenSpaceAmbientOcclusion`] instead of [`Ssao`](crate::ao::Ssao): to compare
    /// the two on the same scene.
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

/// Main world: which component serves which views (registered by the stages).
#[derive(Resource, Default)]
struct DebugViewServers(Vec<(NprDebugView, ComponentId, &'static str)>);

/// Registers that a camera with `C` can show `views` (`C` inserts their
/// [`DebugSource`]s in the render world): a camera asking for one of them without `C`
/// is warned about.
pub(crate) fn serve_debug_views<C: Component>(app: &mut App, views: &[NprDebugView]) {
    let id = app.world_mut().register_component::<C>();
    let name = crate::validation::short_type_name::<C>();
    app.init_resource::<DebugViewServers>()
        .world_mut()
        .resource_mut::<DebugViewServers>()
        .0
        .extend(views.iter().map(|&view| (view, id, name)));
}

/// Where stages insert their [`DebugSource`]s (in `RenderSystems::PrepareBindGroups`).
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub(crate) struct DebugSources;

/// Whether the output takes raw floats: the debug view writes the buffers' values
/// there as they are.
pub(crate) fn is_float_target(format: TextureFormat) -> bool {
    matches!(
        format,
        TextureFormat::Rgba32Float | TextureFormat::Rgba16Float
    )
}

/// Group 0 of a debug view that needs only the view and its prepass: its layout.
fn plain_view_layout(key: PrepassKey) -> BindGroupLayoutDescriptor {
    view_layout("npr_debug_view_layout", None, key)
}

/// What a debug source of one texture over the plain view (group 0 the view and its
/// prepass, group 1 a [`texture_layout`] group) is made with.
#[derive(SystemParam)]
pub(crate) struct TextureSources<'w> {
    render_device: Res<'w, RenderDevice>,
    pipeline_cache: Res<'w, PipelineCache>,
    view_uniforms: Res<'w, ViewUniforms>,
}

impl TextureSources<'_> {
    /// A [`texture_layout`] group of `texture`.
    pub fn texture_group(&self, label: &'static str, texture: &TextureView) -> BindGroup {
        texture_bind_group(&self.render_device, &self.pipeline_cache, label, texture)
    }

    /// The source drawing `view` with `shader` from `texture` (a [`texture_layout`]
    /// group); `None` while the view's uniforms or prepass are not ready.
    pub fn source(
        &self,
        view: NprDebugView,
        shader: Handle<Shader>,
        texture: BindGroup,
        prepass: &ViewPrepassTextures,
        msaa: Option<&Msaa>,
    ) -> Option<DebugSource> {
        let layout = plain_view_layout(PrepassKey::of(msaa));
        let view_group = view_bind_group(
            "npr_debug_view_bind_group",
            &self.render_device,
            &self.pipeline_cache,
            &layout,
            &self.view_uniforms,
            prepass,
            None,
        )?;
        Some(DebugSource {
            view,
            shader,
            defs: vec![],
            layouts: vec![layout, texture_layout()],
            groups: vec![view_group, texture],
        })
    }
}

pub(crate) struct DebugViewPlugin;

impl Plugin for DebugViewPlugin {
    fn build(&self, app: &mut App) {
        bevy::shader::load_shader_library!(app, "output.wgsl");
        embedded_asset!(app, "bevy_ssao.wgsl");
        app.register_type::<NprDebugView>()
            .init_resource::<DebugViewServers>()
            .add_plugins(ExtractComponentPlugin::<NprDebugView>::default())
            .add_systems(PostUpdate, warn_debug_view_without_source);
        // Bevy's SSAO is no stage of ours: its view is served here.
        serve_debug_views::<ScreenSpaceAmbientOcclusion>(app, &[NprDebugView::BevySsao]);
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .init_resource::<SpecializedRenderPipelines<DebugViewPipeline>>()
            .add_systems(RenderStartup, init_debug_view_pipeline)
            .add_systems(
                Render,
                (
                    forget_debug_sources.in_set(RenderSystems::PrepareResources),
                    bevy_ssao_debug_source
                        .in_set(DebugSources)
                        .in_set(RenderSystems::PrepareBindGroups),
                    prepare_debug_view_pipelines
                        .after(DebugSources)
                        .in_set(RenderSystems::PrepareBindGroups),
                ),
            )
            .add_systems(Core3d, debug_view_node.in_set(NprSystems::DebugView));
    }
}

impl SyncComponent for NprDebugView {
    /// The view's pipeline and source go with it.
    type Target = (NprDebugView, DebugViewPipelineId, DebugSource);
}

impl ExtractComponent for NprDebugView {
    type QueryData = &'static NprDebugView;
    type QueryFilter = With<Camera>;
    type Out = NprDebugView;

    /// `Off` extracts as nothing; a view no stage of the camera serves draws nothing
    /// (no stage inserts its source).
    fn extract_component(view: QueryItem<'_, '_, Self::QueryData>) -> Option<NprDebugView> {
        (*view != NprDebugView::Off).then_some(*view)
    }
}

fn warn_debug_view_without_source(
    cameras: Query<(Entity, &NprDebugView, EntityRef), Changed<NprDebugView>>,
    servers: Res<DebugViewServers>,
) {
    for (entity, view, components) in &cameras {
        if *view == NprDebugView::Off {
            continue;
        }
        let servers: Vec<_> = servers.0.iter().filter(|(v, ..)| *v == *view).collect();
        if !servers.iter().any(|(_, id, _)| components.contains_id(*id)) {
            let needed: Vec<&str> = servers.iter().map(|(.., name)| *name).collect();
            warn!(
                "camera {entity}: NprDebugView::{:?} shows a buffer of a stage this camera \
                 does not run (it needs {}); the scene is drawn instead",
                *view,
                needed.join(" or ")
            );
        }
    }
}

#[derive(Resource)]
struct DebugViewPipeline(FullscreenShader);

fn init_debug_view_pipeline(mut commands: Commands, fullscreen: Res<FullscreenShader>) {
    commands.insert_resource(DebugViewPipeline(fullscreen.clone()));
}

/// What a view's debug pipeline is specialised on: its source's shader, defs and
/// layouts, the format of the camera's output texture, how the prepass is bound.
#[derive(Clone, PartialEq, Eq, Hash)]
struct DebugViewKey {
    shader: Handle<Shader>,
    defs: Vec<ShaderDefVal>,
    layouts: Vec<BindGroupLayoutDescriptor>,
    format: TextureFormat,
    prepass: PrepassKey,
}

impl SpecializedRenderPipeline for DebugViewPipeline {
    type Key = DebugViewKey;

    fn specialize(&self, key: DebugViewKey) -> RenderPipelineDescriptor {
        let mut defs = key.defs;
        if key.format.is_srgb() {
            defs.push("SRGB_TARGET".into());
        }
        if is_float_target(key.format) {
            defs.push("RAW_VALUES".into());
        }
        FullscreenPass::new(key.shader, &self.0).descriptor(
            "npr_debug_view_pipeline",
            None,
            key.layouts,
            key.prepass,
            defs,
            ColorTargetState::from(key.format),
        )
    }
}

/// Sources are handed over anew every frame: one a stage no longer inserts (its
/// component removed, the view switched) is gone.
fn forget_debug_sources(mut commands: Commands, views: Query<Entity, With<DebugSource>>) {
    for entity in &views {
        commands.entity(entity).remove::<DebugSource>();
    }
}

/// Bevy's SSAO texture on a view with `BevySsao`.
fn bevy_ssao_debug_source(
    mut commands: Commands,
    sources: TextureSources,
    views: Query<(
        Entity,
        &NprDebugView,
        &ScreenSpaceAmbientOcclusionResources,
        &ViewPrepassTextures,
        Option<&Msaa>,
    )>,
    asset_server: Res<AssetServer>,
) {
    for (entity, view, bevy_ssao, prepass, msaa) in &views {
        if *view != NprDebugView::BevySsao {
            continue;
        }
        let texture = sources.texture_group(
            "npr_bevy_ssao_bind_group",
            &bevy_ssao
                .screen_space_ambient_occlusion_texture
                .default_view,
        );
        let shader = load_embedded_asset!(asset_server.as_ref(), "bevy_ssao.wgsl");
        if let Some(source) = sources.source(*view, shader, texture, prepass, msaa) {
            commands.entity(entity).insert(source);
        }
    }
}

/// Render-world state of a view: `pub` because `SyncComponent::Target` names it, in a
/// private module so that it is not part of the API.
mod view_state {
    use bevy::{
        prelude::*,
        render::render_resource::{BindGroup, BindGroupLayoutDescriptor, CachedRenderPipelineId},
        shader::ShaderDefVal,
    };

    use super::NprDebugView;

    /// The view's debug-view pipeline.
    #[derive(Component)]
    pub struct DebugViewPipelineId(pub(super) CachedRenderPipelineId);

    /// What a stage hands the debug view for one view, inserted (every frame, in
    /// [`DebugSources`](super::DebugSources)) on views whose [`NprDebugView`] it
    /// serves. Group 0 is the view's (bound with its view-uniform offset).
    #[derive(Component)]
    pub struct DebugSource {
        /// The view this draws; a source left for another view is not drawn.
        pub view: NprDebugView,
        /// The fragment shader (`fragment`), which imports `bevy_npr_ssao::debug_view`
        /// for `output`; `SRGB_TARGET` and `RAW_VALUES` are defined as the output needs.
        pub shader: Handle<Shader>,
        /// The stage's own shader defs.
        pub defs: Vec<ShaderDefVal>,
        /// The layouts of the groups, group 0 the view's.
        pub layouts: Vec<BindGroupLayoutDescriptor>,
        /// The groups, in the order of `layouts`.
        pub groups: Vec<BindGroup>,
    }
}
pub(crate) use view_state::DebugSource;
use view_state::DebugViewPipelineId;

fn prepare_debug_view_pipelines(
    mut commands: Commands,
    pipeline_cache: Res<PipelineCache>,
    mut pipelines: ResMut<SpecializedRenderPipelines<DebugViewPipeline>>,
    pipeline: Res<DebugViewPipeline>,
    views: Query<(Entity, &DebugSource, &ViewTarget, Option<&Msaa>)>,
) {
    for (entity, source, target, msaa) in &views {
        let Some(format) = target.out_texture_view_format() else {
            continue;
        };
        let key = DebugViewKey {
            shader: source.shader.clone(),
            defs: source.defs.clone(),
            layouts: source.layouts.clone(),
            format,
            prepass: PrepassKey::of(msaa),
        };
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
        &'static DebugSource,
        &'static ViewUniformOffset,
    ),
>;

fn debug_view_node(
    view: DebugViewQuery,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (camera, mode, target, pipeline_id, source, view_offset) = view.into_inner();
    let (Some(pipeline), Some(attachment)) = (
        pipeline_cache.get_render_pipeline(pipeline_id.0),
        target.out_texture_color_attachment(None),
    ) else {
        return;
    };
    if source.view != *mode {
        return;
    }
    let offset = [view_offset.offset];
    let groups: Vec<(&BindGroup, &[u32])> = source
        .groups
        .iter()
        .enumerate()
        .map(|(index, group)| (group, if index == 0 { &offset[..] } else { &[] }))
        .collect();
    draw_over_view(
        &mut ctx,
        "npr_debug_view",
        attachment,
        camera.viewport.as_ref(),
        pipeline,
        &groups,
    );
}
