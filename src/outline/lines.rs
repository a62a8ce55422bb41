//! The outline passes of one view: `Outlines` extracted and validated, its uniform,
//! textures and bind groups, and the three fullscreen passes.

use bevy::{
    asset::{embedded_asset, load_embedded_asset},
    core_pipeline::{FullscreenShader, prepass::ViewPrepassTextures, schedule::Core3d},
    ecs::query::QueryItem,
    prelude::*,
    render::{
        Render, RenderApp, RenderStartup, RenderSystems,
        camera::ExtractedCamera,
        diagnostic::RecordDiagnostics,
        extract_component::{ExtractComponent, ExtractComponentPlugin},
        render_resource::{binding_types::uniform_buffer, *},
        renderer::{RenderContext, RenderDevice, RenderQueue, ViewQuery},
        sync_component::SyncComponent,
        texture::{CachedTexture, TextureCache},
        view::{Msaa, ViewTarget, ViewUniformOffset, ViewUniforms},
    },
};

use super::settings::{OutlineSettingsUniform, Outlines};
use crate::NprSystems;
use crate::fullscreen::{
    FullscreenPass, draw_fullscreen, draw_over_view, render_target_texture, texture_bind_group,
    texture_layout,
};
use crate::prepass::{StageUniform, view_layout};
use crate::validation::{Sanitize, disable_msaa, msaa_on, warn_invalid};

/// Edge flags (silhouette, ridge, valley): 8 bits are plenty for 0 or 1.
const EDGES_FORMAT: TextureFormat = TextureFormat::Rgba8Unorm;
/// Per-class horizontal distances in pixels, up to 33: exact in 16-bit floats.
const DISTANCE_FORMAT: TextureFormat = TextureFormat::Rgba16Float;

pub(crate) struct OutlineLinesPlugin;

impl Plugin for OutlineLinesPlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "outline.wgsl");
        app.add_plugins(ExtractComponentPlugin::<Outlines>::default())
            .add_systems(
                PostUpdate,
                (disable_msaa::<Outlines>, warn_invalid::<Outlines>),
            );
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .init_resource::<SpecializedRenderPipelines<OutlinePipelines>>()
            .add_systems(RenderStartup, init_outline_pipelines)
            .add_systems(
                Render,
                (
                    prepare_outline_pipelines.in_set(RenderSystems::Prepare),
                    prepare_outline_resources.in_set(RenderSystems::PrepareResources),
                    prepare_outline_bind_groups.in_set(RenderSystems::PrepareBindGroups),
                ),
            )
            .add_systems(Core3d, outline_node.in_set(NprSystems::Outline));
    }
}

/// The validated settings of one view in GPU form.
#[derive(Component, Clone, Copy)]
pub struct ExtractedOutlines(OutlineSettingsUniform);

// The render-world components below are `pub` because `SyncComponent::Target` names
// them, but this module is private to the crate: they are not part of the API.
impl SyncComponent for Outlines {
    /// Everything the outline stage keeps on a view goes when `Outlines` does.
    type Target = (
        ExtractedOutlines,
        OutlineUniform,
        OutlineTextures,
        OutlineBindGroups,
        OutlineLinesPipelineId,
    );
}

impl ExtractComponent for Outlines {
    type QueryData = (&'static Outlines, &'static Camera, Option<&'static Msaa>);
    type QueryFilter = ();
    type Out = ExtractedOutlines;

    /// Nothing on a camera whose MSAA was turned back on after `disable_msaa` ran.
    fn extract_component(
        (outlines, camera, msaa): QueryItem<'_, '_, Self::QueryData>,
    ) -> Option<ExtractedOutlines> {
        if msaa_on(msaa) {
            return None;
        }
        let scale_factor = camera.target_scaling_factor().unwrap_or(1.0);
        Some(ExtractedOutlines(OutlineSettingsUniform::new(
            &outlines.sanitized().0,
            scale_factor,
        )))
    }
}

fn outline_view_layout() -> BindGroupLayoutDescriptor {
    view_layout(
        "npr_outline_view_layout",
        Some(uniform_buffer::<OutlineSettingsUniform>(false)),
    )
}

#[derive(Resource)]
struct OutlinePipelines {
    /// (view, input texture): the edge pass reads no texture of ours.
    pass: FullscreenPass,
    edges: CachedRenderPipelineId,
    horizontal: CachedRenderPipelineId,
}

fn init_outline_pipelines(
    mut commands: Commands,
    fullscreen: Res<FullscreenShader>,
    asset_server: Res<AssetServer>,
    pipeline_cache: Res<PipelineCache>,
) {
    let shader = load_embedded_asset!(asset_server.as_ref(), "outline.wgsl");
    let edge_pass = FullscreenPass::new(vec![outline_view_layout()], shader.clone(), &fullscreen);
    let pass = FullscreenPass::new(
        vec![outline_view_layout(), texture_layout()],
        shader,
        &fullscreen,
    );
    let edges = edge_pass.descriptor(
        "npr_outline_edges_pipeline",
        Some("detect_edges"),
        vec![],
        ColorTargetState::from(EDGES_FORMAT),
    );
    let horizontal = pass.descriptor(
        "npr_outline_distance_pipeline",
        Some("horizontal_distance"),
        vec![],
        ColorTargetState::from(DISTANCE_FORMAT),
    );
    commands.insert_resource(OutlinePipelines {
        edges: pipeline_cache.queue_render_pipeline(edges),
        horizontal: pipeline_cache.queue_render_pipeline(horizontal),
        pass,
    });
}

/// The line pass draws onto the main texture, whose format varies (HDR or not).
impl SpecializedRenderPipeline for OutlinePipelines {
    type Key = TextureFormat;

    fn specialize(&self, format: TextureFormat) -> RenderPipelineDescriptor {
        self.pass.descriptor(
            "npr_outline_lines_pipeline",
            Some("draw_lines"),
            vec![],
            ColorTargetState {
                format,
                blend: Some(BlendState::PREMULTIPLIED_ALPHA_BLENDING),
                write_mask: ColorWrites::ALL,
            },
        )
    }
}

#[derive(Component)]
pub struct OutlineLinesPipelineId(CachedRenderPipelineId);

fn prepare_outline_pipelines(
    mut commands: Commands,
    pipeline_cache: Res<PipelineCache>,
    mut pipelines: ResMut<SpecializedRenderPipelines<OutlinePipelines>>,
    pipeline: Res<OutlinePipelines>,
    views: Query<(Entity, &ViewTarget), With<ExtractedOutlines>>,
) {
    for (entity, target) in &views {
        let id = pipelines.specialize(&pipeline_cache, &pipeline, target.main_texture_format());
        commands.entity(entity).insert(OutlineLinesPipelineId(id));
    }
}

/// The outline uniform buffer of one view.
type OutlineUniform = StageUniform<OutlineSettingsUniform>;

/// The outline textures of one view with `Outlines`, at the viewport's size.
#[derive(Component)]
pub struct OutlineTextures {
    edges: CachedTexture,
    distance: CachedTexture,
}

fn prepare_outline_resources(
    mut commands: Commands,
    mut texture_cache: ResMut<TextureCache>,
    render_device: Res<RenderDevice>,
    render_queue: Res<RenderQueue>,
    mut views: Query<(
        Entity,
        &ExtractedCamera,
        &ExtractedOutlines,
        Option<&mut OutlineUniform>,
    )>,
) {
    for (entity, camera, outlines, uniform) in &mut views {
        let Some(size) = camera.physical_viewport_size else {
            continue;
        };
        let mut texture = |label, format| {
            render_target_texture(&mut texture_cache, &render_device, label, size, format)
        };
        let textures = OutlineTextures {
            edges: texture("npr_outline_edges", EDGES_FORMAT),
            distance: texture("npr_outline_distance", DISTANCE_FORMAT),
        };
        let mut entity = commands.entity(entity);
        entity.insert(textures);
        let label = "npr_outline_settings";
        OutlineUniform::write(
            uniform,
            &mut entity,
            label,
            outlines.0,
            &render_device,
            &render_queue,
        );
    }
}

/// Group 0 of the outline passes, and the edge flags and horizontal distances as
/// pass inputs.
#[derive(Component)]
pub struct OutlineBindGroups {
    view: BindGroup,
    pub edges: BindGroup,
    distance: BindGroup,
}

fn prepare_outline_bind_groups(
    mut commands: Commands,
    render_device: Res<RenderDevice>,
    pipeline_cache: Res<PipelineCache>,
    view_uniforms: Res<ViewUniforms>,
    views: Query<(
        Entity,
        &OutlineUniform,
        &OutlineTextures,
        &ViewPrepassTextures,
    )>,
) {
    let layout = outline_view_layout();
    for (entity, uniform, textures, prepass) in &views {
        let Some(view) = uniform.view_bind_group(
            "npr_outline_view_bind_group",
            &render_device,
            &pipeline_cache,
            &layout,
            &view_uniforms,
            prepass,
        ) else {
            continue;
        };
        let single = |label, texture: &CachedTexture| {
            texture_bind_group(
                &render_device,
                &pipeline_cache,
                label,
                &texture.default_view,
            )
        };
        commands.entity(entity).insert(OutlineBindGroups {
            view,
            edges: single("npr_outline_edges_bind_group", &textures.edges),
            distance: single("npr_outline_distance_bind_group", &textures.distance),
        });
    }
}

fn outline_node(
    view: ViewQuery<(
        &ExtractedCamera,
        &ViewTarget,
        &OutlineTextures,
        &OutlineBindGroups,
        &OutlineLinesPipelineId,
        &ViewUniformOffset,
    )>,
    pipelines: Res<OutlinePipelines>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (camera, target, textures, bind_groups, lines_id, view_offset) = view.into_inner();
    let (Some(edges), Some(horizontal), Some(lines)) = (
        pipeline_cache.get_render_pipeline(pipelines.edges),
        pipeline_cache.get_render_pipeline(pipelines.horizontal),
        pipeline_cache.get_render_pipeline(lines_id.0),
    ) else {
        return;
    };
    let view_group = (&bind_groups.view, &[view_offset.offset][..]);
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let span = diagnostics.time_span(ctx.command_encoder(), "npr/outline");
    draw_fullscreen(
        ctx.command_encoder(),
        "npr_outline_edges",
        &textures.edges.default_view,
        edges,
        &[view_group],
    );
    draw_fullscreen(
        ctx.command_encoder(),
        "npr_outline_distance",
        &textures.distance.default_view,
        horizontal,
        &[view_group, (&bind_groups.edges, &[])],
    );
    draw_over_view(
        &mut ctx,
        "npr_outline_lines",
        target.get_color_attachment(),
        camera.viewport.as_ref(),
        lines,
        &[view_group, (&bind_groups.distance, &[])],
    );
    span.end(ctx.command_encoder());
}
