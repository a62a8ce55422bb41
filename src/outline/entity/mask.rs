//! The per-entity line mask: a sorted render phase of the marked meshes, drawn by
//! Bevy's mesh pipeline (its vertex stage, so skinned and morphed meshes are at their
//! pose) with `mask.wgsl` writing each mesh's style slot into an `R8Unorm` texture.

use bevy::{
    asset::embedded_asset,
    core_pipeline::schedule::Core3d,
    ecs::system::{SystemParamItem, lifetimeless::SRes},
    math::FloatOrd,
    pbr::{
        DrawMesh, MeshPipeline, MeshPipelineKey, MeshPipelineSystems, RenderMeshInstanceFlags,
        RenderMeshInstances, SetMeshBindGroup, SetMeshViewBindGroup,
        SetMeshViewBindingArrayBindGroup, ViewKeyCache,
    },
    platform::collections::{HashMap, HashSet},
    prelude::*,
    render::{
        Extract, ExtractSchedule, Render, RenderApp, RenderDebugFlags, RenderStartup,
        RenderSystems,
        camera::ExtractedCamera,
        diagnostic::RecordDiagnostics,
        mesh::RenderMesh,
        render_asset::RenderAssets,
        render_phase::{
            AddRenderCommand, DrawFunctions, PhaseItem, PhaseItemExtraIndex, RenderCommand,
            RenderCommandResult, SetItemPipeline, SortedRenderPhasePlugin, TrackedRenderPass,
            ViewSortedRenderPhases, sort_phase_system,
        },
        render_resource::*,
        renderer::{RenderContext, RenderDevice, RenderQueue, ViewQuery},
        texture::{CachedTexture, TextureCache},
        view::{ExtractedView, RenderVisibleEntities, RetainedViewEntity, ViewDepthTexture},
    },
};

use super::EntityOutlines;
use super::mask_pipeline::{
    EntityMaskKey, EntityMaskPipeline, MASK_DEPTH_FORMAT, MASK_FORMAT, MaskSlotUniform,
    init_entity_mask_pipeline, slot_layout,
};
use super::phase::EntityMask3d;
use crate::fullscreen::render_target_texture;
use crate::memory::{CameraTextures, NprTexture, report_camera_textures};
use crate::schedule::NprSystems;

/// The mask's slot of an `EntityOutline::Hidden` mesh; slot 0 is "no marked mesh", the
/// line styles take `1..=MAX_STYLES`.
pub(crate) const HIDDEN_SLOT: u8 = 255;

pub(super) struct EntityMaskPlugin;

impl Plugin for EntityMaskPlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "mask.wgsl");
        report_camera_textures::<EntityMaskViews>(app);
        app.add_plugins(SortedRenderPhasePlugin::<EntityMask3d, MeshPipeline>::new(
            RenderDebugFlags::default(),
        ));
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .init_resource::<SpecializedMeshPipelines<EntityMaskPipeline>>()
            .init_resource::<DrawFunctions<EntityMask3d>>()
            .add_render_command::<EntityMask3d, DrawEntityMask>()
            .init_resource::<ViewSortedRenderPhases<EntityMask3d>>()
            .init_resource::<EntityMaskViews>()
            .init_resource::<MaskSlots>()
            .add_systems(
                RenderStartup,
                init_entity_mask_pipeline.after(MeshPipelineSystems),
            )
            .add_systems(
                ExtractSchedule,
                extract_mask_phases.after(super::extract_entity_outlines),
            )
            .add_systems(
                Render,
                (
                    queue_entity_masks.in_set(RenderSystems::QueueMeshes),
                    sort_phase_system::<EntityMask3d>.in_set(RenderSystems::PhaseSort),
                    prepare_entity_masks.in_set(RenderSystems::PrepareResources),
                    prepare_mask_bind_groups.in_set(RenderSystems::PrepareBindGroups),
                ),
            )
            .add_systems(Core3d, entity_mask_node.in_set(NprSystems::EntityMask));
    }
}

/// Render world: one uniform per slot, bound with a dynamic offset, and the offset of
/// each slot.
#[derive(Resource, Default)]
struct MaskSlots {
    buffer: DynamicUniformBuffer<MaskSlotUniform>,
    offsets: HashMap<u8, u32>,
}

/// Render world: this frame's per-view mask state, keyed by view (rebuilt every frame,
/// so a view that stops seeing marked meshes keeps nothing).
#[derive(Resource, Default)]
pub(crate) struct EntityMaskViews(pub HashMap<RetainedViewEntity, EntityMaskView>);

impl CameraTextures for EntityMaskViews {
    fn camera_textures(&self) -> Vec<(Entity, Vec<NprTexture>)> {
        self.0
            .iter()
            .map(|(view, mask)| {
                let textures = vec![
                    NprTexture::of("npr_entity_mask", &mask.mask.texture),
                    NprTexture::of("npr_entity_mask_depth", &mask.depth.texture),
                ];
                (view.main_entity.id(), textures)
            })
            .collect()
    }
}

impl EntityMaskViews {
    /// Whether `view` draws an `EntityOutline::Hidden` mesh into its mask this frame.
    pub fn hides_in(&self, view: RetainedViewEntity) -> bool {
        self.0.get(&view).is_some_and(|mask| mask.has_hidden)
    }
}

/// The mask of one view.
pub(crate) struct EntityMaskView {
    pub mask: CachedTexture,
    depth: CachedTexture,
    /// Group 3 of the mask pipelines, once the view's depth is known.
    pub slot_group: Option<BindGroup>,
    /// Whether a `Hidden` mesh is drawn into it (the camera's edge pass then reads it).
    pub has_hidden: bool,
    /// Whether a mesh with a line is drawn into it (the lines pass then runs).
    pub has_lines: bool,
}

/// Every active 3D camera gets a mask phase while some entity is marked.
fn extract_mask_phases(
    mut phases: ResMut<ViewSortedRenderPhases<EntityMask3d>>,
    outlines: Res<EntityOutlines>,
    cameras: Extract<Query<(Entity, &Camera), With<Camera3d>>>,
    mut live: Local<HashSet<RetainedViewEntity>>,
) {
    live.clear();
    if !outlines.entities.is_empty() {
        for (entity, camera) in &cameras {
            if camera.is_active {
                let view = RetainedViewEntity::new(entity.into(), None, 0);
                phases.prepare_for_new_frame(view);
                live.insert(view);
            }
        }
    }
    phases.retain(|view, _| live.contains(view));
}

#[allow(clippy::too_many_arguments)]
fn queue_entity_masks(
    draw_functions: Res<DrawFunctions<EntityMask3d>>,
    mut pipelines: ResMut<SpecializedMeshPipelines<EntityMaskPipeline>>,
    pipeline_cache: Res<PipelineCache>,
    pipeline: Res<EntityMaskPipeline>,
    render_meshes: Res<RenderAssets<RenderMesh>>,
    render_mesh_instances: Res<RenderMeshInstances>,
    mut phases: ResMut<ViewSortedRenderPhases<EntityMask3d>>,
    views: Query<(&ExtractedView, &RenderVisibleEntities)>,
    view_key_cache: Res<ViewKeyCache>,
    outlines: Res<EntityOutlines>,
    mut warned: Local<(bool, bool)>,
) {
    let draw = draw_functions.read().id::<DrawEntityMask>();
    for (view, visible) in &views {
        let Some(phase) = phases.get_mut(&view.retained_view_entity) else {
            continue;
        };
        let (Some(&view_key), Some(visible)) = (
            view_key_cache.get(&view.retained_view_entity),
            visible.get::<Mesh3d>(),
        ) else {
            continue;
        };
        for (&entity, outline) in &outlines.entities {
            // Seen by this view: its frustum, its render layers.
            let seen = visible
                .entities_cpu_culling
                .binary_search_by_key(&entity, |(_, main)| *main)
                .is_ok()
                || visible.entities_gpu_culling.contains_key(&entity);
            if !seen {
                continue;
            }
            let Some(instance) = render_mesh_instances.render_mesh_queue_data(entity) else {
                continue;
            };
            let Some(mesh) = render_meshes.get(instance.mesh_asset_id()) else {
                continue;
            };
            // The key Bevy's materials build, so that the mesh bind group matches.
            let mut mesh_key = view_key | MeshPipelineKey::from_bits_retain(mesh.key_bits.bits());
            if outline.lightmapped {
                mesh_key |= MeshPipelineKey::LIGHTMAPPED;
            }
            if view_key.contains(MeshPipelineKey::MOTION_VECTOR_PREPASS) {
                let flags = instance.flags();
                if flags.contains(RenderMeshInstanceFlags::HAS_PREVIOUS_SKIN) {
                    mesh_key |= MeshPipelineKey::HAS_PREVIOUS_SKIN;
                }
                if flags.contains(RenderMeshInstanceFlags::HAS_PREVIOUS_MORPH) {
                    mesh_key |= MeshPipelineKey::HAS_PREVIOUS_MORPH;
                }
            }
            // WebGL2 cannot read the multisampled depth a line that is not x-ray is
            // tested against: there, such a line is drawn as x-ray.
            let unreadable_depth = cfg!(target_arch = "wasm32") && view_key.msaa_samples() > 1;
            if unreadable_depth && !outline.x_ray && !std::mem::replace(&mut warned.0, true) {
                warn!(
                    "EntityOutline: WebGL2 cannot read a multisampled depth buffer, so lines \
                     are drawn through occluders (x-ray) on cameras with MSAA; spawn the \
                     camera with Msaa::Off for lines hidden where the entity is"
                );
            }
            let key = EntityMaskKey {
                mesh: mesh_key,
                x_ray: outline.x_ray || unreadable_depth,
            };
            let id = match pipelines.specialize(&pipeline_cache, &pipeline, key, &mesh.layout) {
                Ok(id) => id,
                Err(error) => {
                    if !std::mem::replace(&mut warned.1, true) {
                        error!(
                            "EntityOutline: no mask pipeline for a mesh ({error}); its line is not drawn"
                        );
                    }
                    continue;
                }
            };
            phase.add_transient(EntityMask3d {
                distance: FloatOrd(0.0),
                entity: (Entity::PLACEHOLDER, entity),
                pipeline: id,
                draw_function: draw,
                batch_range: 0..1,
                extra_index: PhaseItemExtraIndex::None,
                indexed: mesh.indexed(),
            });
        }
    }
}

/// The mask and its depth buffer for every view whose phase has meshes, and the slot
/// uniforms.
#[allow(clippy::too_many_arguments)]
fn prepare_entity_masks(
    phases: Res<ViewSortedRenderPhases<EntityMask3d>>,
    views: Query<(&ExtractedView, &ExtractedCamera)>,
    outlines: Res<EntityOutlines>,
    mut masks: ResMut<EntityMaskViews>,
    mut slots: ResMut<MaskSlots>,
    mut texture_cache: ResMut<TextureCache>,
    render_device: Res<RenderDevice>,
    render_queue: Res<RenderQueue>,
) {
    masks.0.clear();
    if phases.is_empty() {
        return;
    }
    for (view, camera) in &views {
        let Some(phase) = phases.get(&view.retained_view_entity) else {
            continue;
        };
        let Some(size) = camera.physical_target_size else {
            continue;
        };
        if phase.items.is_empty() {
            continue;
        }
        let slot_of =
            |item: &EntityMask3d| outlines.entities.get(&item.main_entity()).map(|o| o.slot);
        let has_hidden = phase
            .items
            .values()
            .any(|i| slot_of(i) == Some(HIDDEN_SLOT));
        let has_lines = phase
            .items
            .values()
            .any(|i| slot_of(i).is_some_and(|slot| slot != HIDDEN_SLOT));
        let mut texture = |label, format| {
            render_target_texture(&mut texture_cache, &render_device, label, size, format)
        };
        masks.0.insert(
            view.retained_view_entity,
            EntityMaskView {
                mask: texture("npr_entity_mask", MASK_FORMAT),
                depth: texture("npr_entity_mask_depth", MASK_DEPTH_FORMAT),
                slot_group: None,
                has_hidden,
                has_lines,
            },
        );
    }
    let slots = &mut *slots;
    slots.buffer.clear();
    slots.offsets.clear();
    let used = (1..=outlines.styles.len() as u8).chain([HIDDEN_SLOT]);
    for slot in used {
        let offset = slots.buffer.push(&MaskSlotUniform {
            value: Vec4::new(f32::from(slot) / 255.0, 0.0, 0.0, 0.0),
        });
        slots.offsets.insert(slot, offset);
    }
    slots.buffer.write_buffer(&render_device, &render_queue);
}

fn prepare_mask_bind_groups(
    mut masks: ResMut<EntityMaskViews>,
    slots: Res<MaskSlots>,
    views: Query<(&ExtractedView, &ViewDepthTexture)>,
    render_device: Res<RenderDevice>,
    pipeline_cache: Res<PipelineCache>,
) {
    let Some(slot_binding) = slots.buffer.binding() else {
        return;
    };
    for (view, depth) in &views {
        let Some(mask) = masks.0.get_mut(&view.retained_view_entity) else {
            continue;
        };
        let multisampled = depth.texture.sample_count() > 1;
        mask.slot_group = Some(render_device.create_bind_group(
            "npr_entity_mask_slot_bind_group",
            &pipeline_cache.get_bind_group_layout(&slot_layout(multisampled)),
            &BindGroupEntries::sequential((slot_binding.clone(), depth.view())),
        ));
    }
}

/// Draws the view's marked meshes into its mask.
fn entity_mask_node(
    world: &World,
    view: ViewQuery<(&ExtractedCamera, &ExtractedView)>,
    phases: Res<ViewSortedRenderPhases<EntityMask3d>>,
    masks: Res<EntityMaskViews>,
    mut ctx: RenderContext,
) {
    let view_entity = view.entity();
    let (camera, extracted) = view.into_inner();
    let (Some(phase), Some(mask)) = (
        phases.get(&extracted.retained_view_entity),
        masks.0.get(&extracted.retained_view_entity),
    ) else {
        return;
    };
    if mask.slot_group.is_none() {
        return;
    }
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let span = diagnostics.time_span(ctx.command_encoder(), "npr/entity_mask");
    let mut pass = ctx.begin_tracked_render_pass(RenderPassDescriptor {
        label: Some("npr_entity_mask"),
        color_attachments: &[Some(RenderPassColorAttachment {
            view: &mask.mask.default_view,
            depth_slice: None,
            resolve_target: None,
            ops: Operations {
                load: LoadOp::Clear(LinearRgba::NONE.into()),
                store: StoreOp::Store,
            },
        })],
        depth_stencil_attachment: Some(RenderPassDepthStencilAttachment {
            view: &mask.depth.default_view,
            depth_ops: Some(Operations {
                load: LoadOp::Clear(0.0),
                store: StoreOp::Discard,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    if let Some(viewport) = camera.viewport.as_ref() {
        pass.set_camera_viewport(viewport);
    }
    if let Err(error) = phase.render(&mut pass, world, view_entity) {
        error!("EntityOutline mask: {error:?}");
    }
    drop(pass);
    span.end(ctx.command_encoder());
}

type DrawEntityMask = (
    SetItemPipeline,
    SetMeshViewBindGroup<0>,
    SetMeshViewBindingArrayBindGroup<1>,
    SetMeshBindGroup<2>,
    SetMaskSlotBindGroup<3>,
    DrawMesh,
);

/// Binds the drawn mesh's slot and the view's depth.
struct SetMaskSlotBindGroup<const I: usize>;

impl<P: PhaseItem, const I: usize> RenderCommand<P> for SetMaskSlotBindGroup<I> {
    type Param = (SRes<EntityMaskViews>, SRes<MaskSlots>, SRes<EntityOutlines>);
    type ViewQuery = &'static ExtractedView;
    type ItemQuery = ();

    fn render<'w>(
        item: &P,
        view: &'w ExtractedView,
        _entity: Option<()>,
        (masks, slots, outlines): SystemParamItem<'w, '_, Self::Param>,
        pass: &mut TrackedRenderPass<'w>,
    ) -> RenderCommandResult {
        let (masks, slots, outlines) = (
            masks.into_inner(),
            slots.into_inner(),
            outlines.into_inner(),
        );
        let group = masks
            .0
            .get(&view.retained_view_entity)
            .and_then(|mask| mask.slot_group.as_ref());
        let offset = outlines
            .entities
            .get(&item.main_entity())
            .and_then(|outline| slots.offsets.get(&outline.slot));
        let (Some(group), Some(&offset)) = (group, offset) else {
            return RenderCommandResult::Skip;
        };
        pass.set_bind_group(I, group, &[offset]);
        RenderCommandResult::Success
    }
}
