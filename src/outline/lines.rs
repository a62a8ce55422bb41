//! What the outline passes of one view draw with: `Outlines` extracted and validated,
//! its pipelines (`pipeline.rs` specialises them), uniform, textures and bind groups.
//! `node.rs` draws its two to six fullscreen passes.

use bevy::{
    asset::embedded_asset,
    core_pipeline::prepass::ViewPrepassTextures,
    ecs::query::QueryItem,
    prelude::*,
    render::{
        GpuResourceAppExt, Render, RenderApp, RenderSystems,
        camera::ExtractedCamera,
        extract_component::{ExtractComponent, ExtractComponentPlugin},
        render_resource::*,
        renderer::{RenderDevice, RenderQueue},
        sync_component::SyncComponent,
        texture::{CachedTexture, TextureCache},
        view::{ExtractedView, Msaa, ViewTarget, ViewUniforms},
    },
};

use super::PerPixelEdgeFlags;
use super::entity::EntityMaskViews;
use super::pipeline::{
    DISTANCE_FORMAT, FACING_FORMAT, LineSource, OutlinePass, OutlinePipeline, SUGGESTIVE_FORMAT,
    edge_blocks_layout, facing_layout, outline_view_layout,
};
use super::settings::{OutlineSettingsUniform, Outlines};
use crate::debug_view::NprDebugView;
use crate::fullscreen::{render_target_texture, texture_bind_group, texture_layout};
use crate::memory::{NprTexture, StageTextures, report_view_textures};
use crate::prepass::{PrepassKey, StageUniform};
use crate::validation::{Sanitize, validate};

pub(crate) struct OutlineLinesPlugin;

impl Plugin for OutlineLinesPlugin {
    fn build(&self, app: &mut App) {
        // The passes' entry points, and the libraries they import (one per group of
        // passes: the shared reads and coverage, the edge flags, the blocked flags'
        // reads, the suggestive contours').
        embedded_asset!(app, "outline.wgsl");
        bevy::shader::load_shader_library!(app, "common.wgsl");
        bevy::shader::load_shader_library!(app, "edges.wgsl");
        bevy::shader::load_shader_library!(app, "blocks.wgsl");
        bevy::shader::load_shader_library!(app, "suggestive.wgsl");
        app.add_plugins(ExtractComponentPlugin::<Outlines>::default());
        validate::<Outlines>(app);
        report_view_textures::<OutlineTextures>(app);
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .init_resource::<SpecializedRenderPipelines<OutlinePipeline>>()
            .init_gpu_resource::<OutlinePipeline>()
            .add_systems(
                Render,
                (
                    prepare_outline_pipelines
                        .in_set(RenderSystems::Prepare)
                        .after(RenderSystems::PrepareResources),
                    prepare_outline_resources.in_set(RenderSystems::PrepareResources),
                    prepare_outline_bind_groups
                        .in_set(RenderSystems::PrepareBindGroups)
                        .in_set(OutlineBindGroupsPrepared),
                ),
            );
    }
}

/// The validated settings of one view in GPU form, whether its ridges and valleys
/// are found as one crease class ([`Outlines::creases_alike`], and no
/// `NprDebugView::Edges`, which shows the classes apart), and what its lines are drawn
/// from.
#[derive(Component, Clone, Copy)]
pub struct ExtractedOutlines {
    settings: OutlineSettingsUniform,
    merged_creases: bool,
    source: LineSource,
}

// The render-world components below are `pub` because `SyncComponent::Target` names
// them, but this module is private to the crate: they are not part of the API.
impl SyncComponent for Outlines {
    /// Everything the outline stage keeps on a view goes when `Outlines` does.
    type Target = (
        ExtractedOutlines,
        OutlineUniform,
        OutlineTextures,
        OutlineBindGroups,
        OutlinePipelineIds,
    );
}

impl ExtractComponent for Outlines {
    type QueryData = (
        &'static Outlines,
        &'static Camera,
        Option<&'static NprDebugView>,
        Has<PerPixelEdgeFlags>,
    );
    type QueryFilter = ();
    type Out = ExtractedOutlines;

    fn extract_component(
        (outlines, camera, debug_view, per_pixel): QueryItem<'_, '_, Self::QueryData>,
    ) -> Option<ExtractedOutlines> {
        let scale_factor = camera.target_scaling_factor().unwrap_or(1.0);
        let outlines = outlines.sanitized().0;
        let shows_edges = debug_view == Some(&NprDebugView::Edges);
        let settings = OutlineSettingsUniform::new(&outlines, scale_factor);
        Some(ExtractedOutlines {
            settings,
            merged_creases: outlines.creases_alike() && !shows_edges,
            source: LineSource::of(&settings, shows_edges || per_pixel),
        })
    }
}

/// The pipelines of one view's outline passes: the horizontal distances only for
/// lines wider than the direct pass draws.
#[derive(Component)]
pub struct OutlinePipelineIds {
    pub(super) edges: CachedRenderPipelineId,
    pub(super) distance: Option<CachedRenderPipelineId>,
    pub(super) lines: CachedRenderPipelineId,
    /// The suggestive contours' facing, flag and line passes, when they are drawn.
    pub(super) suggestive: Option<[CachedRenderPipelineId; 3]>,
}

fn prepare_outline_pipelines(
    mut commands: Commands,
    pipeline_cache: Res<PipelineCache>,
    mut pipelines: ResMut<SpecializedRenderPipelines<OutlinePipeline>>,
    pipeline: Res<OutlinePipeline>,
    views: Query<(
        Entity,
        &ExtractedView,
        &ViewTarget,
        &ExtractedOutlines,
        Option<&Msaa>,
    )>,
    entity_masks: Res<EntityMaskViews>,
) {
    for (entity, view, target, outlines, msaa) in &views {
        let key = PrepassKey::of(msaa);
        let entity_mask = entity_masks.hides_in(view.retained_view_entity);
        let radius = outlines.settings.search_radius();
        let mut specialize = |pass| pipelines.specialize(&pipeline_cache, &pipeline, (pass, key));
        let ids = OutlinePipelineIds {
            edges: specialize(OutlinePass::Edges {
                entity_mask,
                merged_creases: outlines.merged_creases,
                layout: outlines.source.flag_layout(),
            }),
            distance: outlines
                .source
                .needs_distances()
                .then(|| specialize(OutlinePass::Distance { radius })),
            lines: specialize(OutlinePass::Lines {
                format: target.main_texture_format(),
                radius,
                source: outlines.source,
            }),
            suggestive: outlines.settings.suggestive_radius().map(|radius| {
                [
                    specialize(OutlinePass::Facing),
                    specialize(OutlinePass::Suggestive { entity_mask }),
                    specialize(OutlinePass::SuggestiveLines {
                        format: target.main_texture_format(),
                        radius,
                    }),
                ]
            }),
        };
        commands.entity(entity).insert(ids);
    }
}

/// The outline uniform buffer of one view.
type OutlineUniform = StageUniform<OutlineSettingsUniform>;

/// The outline textures of one view with `Outlines`, at the viewport's size (the edge
/// flags in 2x2 blocks at half its size on each axis).
#[derive(Component)]
pub struct OutlineTextures {
    pub(super) edges: CachedTexture,
    /// Only for lines wider than the direct pass draws.
    pub(super) distance: Option<CachedTexture>,
    /// Only with suggestive contours: their facing texture and flags.
    pub(super) suggestive: Option<[CachedTexture; 2]>,
}

impl StageTextures for OutlineTextures {
    fn textures(&self) -> Vec<NprTexture> {
        let mut textures = vec![NprTexture::of("npr_outline_edges", &self.edges.texture)];
        if let Some(distance) = &self.distance {
            textures.push(NprTexture::of("npr_outline_distance", &distance.texture));
        }
        if let Some([facing, flags]) = &self.suggestive {
            textures.push(NprTexture::of("npr_outline_facing", &facing.texture));
            textures.push(NprTexture::of("npr_outline_suggestive", &flags.texture));
        }
        textures
    }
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
        let mut texture_of_size = |label, size, format| {
            render_target_texture(&mut texture_cache, &render_device, label, size, format)
        };
        let (edges_size, edges_format) = outlines.source.edge_texture(size);
        let edges = texture_of_size("npr_outline_edges", edges_size, edges_format);
        let mut texture = |label, format| texture_of_size(label, size, format);
        let textures = OutlineTextures {
            edges,
            // Decided from the settings, as the pipelines are: this system may run
            // before this frame's pipeline ids are inserted.
            distance: outlines
                .source
                .needs_distances()
                .then(|| texture("npr_outline_distance", DISTANCE_FORMAT)),
            suggestive: outlines.settings.suggestive_radius().map(|_| {
                [
                    texture("npr_outline_facing", FACING_FORMAT),
                    texture("npr_outline_suggestive", SUGGESTIVE_FORMAT),
                ]
            }),
        };
        let mut entity = commands.entity(entity);
        entity.insert(textures);
        let label = "npr_outline_settings";
        OutlineUniform::write(
            uniform,
            &mut entity,
            label,
            outlines.settings,
            &render_device,
            &render_queue,
        );
    }
}

/// Where the outline bind groups of the views are made (for what reads them the same
/// frame).
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub(crate) struct OutlineBindGroupsPrepared;

/// Group 0 of the outline passes, and the edge flags and horizontal distances as
/// pass inputs.
#[derive(Component)]
pub struct OutlineBindGroups {
    pub(super) view: BindGroup,
    pub edges: BindGroup,
    pub(super) distance: Option<BindGroup>,
    /// The facing texture for the flag pass, the flags for the line pass.
    pub(super) suggestive: Option<[BindGroup; 2]>,
    /// The entity mask for the edge pass, when it hides meshes in this view.
    pub(super) entity_mask: Option<BindGroup>,
}

/// A view's outline state that its bind groups are made of.
type OutlineViewData = (
    Entity,
    &'static ExtractedView,
    &'static ExtractedOutlines,
    &'static OutlineUniform,
    &'static OutlineTextures,
    &'static ViewPrepassTextures,
    Option<&'static Msaa>,
);

fn prepare_outline_bind_groups(
    mut commands: Commands,
    render_device: Res<RenderDevice>,
    pipeline_cache: Res<PipelineCache>,
    view_uniforms: Res<ViewUniforms>,
    views: Query<OutlineViewData>,
    entity_masks: Res<EntityMaskViews>,
) {
    for (entity, extracted, outlines, uniform, textures, prepass, msaa) in &views {
        let mask = entity_masks
            .0
            .get(&extracted.retained_view_entity)
            .filter(|mask| mask.has_hidden)
            .map(|mask| &mask.mask.default_view);
        let Some(view) = uniform.view_bind_group(
            "npr_outline_view_bind_group",
            &render_device,
            &pipeline_cache,
            &outline_view_layout(PrepassKey::of(msaa)),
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
            edges: if outlines.source.blocked() {
                render_device.create_bind_group(
                    "npr_outline_edge_blocks_bind_group",
                    &pipeline_cache.get_bind_group_layout(&edge_blocks_layout()),
                    &BindGroupEntries::with_indices(((1, &textures.edges.default_view),)),
                )
            } else {
                single("npr_outline_edges_bind_group", &textures.edges)
            },
            distance: textures
                .distance
                .as_ref()
                .map(|texture| single("npr_outline_distance_bind_group", texture)),
            suggestive: textures.suggestive.as_ref().map(|[facing, flags]| {
                let layout = pipeline_cache.get_bind_group_layout(&facing_layout(mask.is_some()));
                let facing_group = match mask {
                    Some(mask) => render_device.create_bind_group(
                        "npr_outline_facing_bind_group",
                        &layout,
                        &BindGroupEntries::with_indices(((0, mask), (1, &facing.default_view))),
                    ),
                    None => render_device.create_bind_group(
                        "npr_outline_facing_bind_group",
                        &layout,
                        &BindGroupEntries::with_indices(((1, &facing.default_view),)),
                    ),
                };
                [
                    facing_group,
                    single("npr_outline_suggestive_bind_group", flags),
                ]
            }),
            entity_mask: mask.map(|mask| {
                render_device.create_bind_group(
                    "npr_outline_entity_mask_bind_group",
                    &pipeline_cache.get_bind_group_layout(&texture_layout()),
                    &BindGroupEntries::single(mask),
                )
            }),
        });
    }
}
