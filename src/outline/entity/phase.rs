//! The mask's render phase: one sorted, unbatched item per marked mesh and view, and the
//! draw that binds the mesh's slot.

use std::ops::Range;

use bevy::{
    ecs::{
        entity::EntityHash,
        system::{SystemParamItem, lifetimeless::SRes},
    },
    math::FloatOrd,
    pbr::{DrawMesh, SetMeshBindGroup, SetMeshViewBindGroup, SetMeshViewBindingArrayBindGroup},
    prelude::*,
    render::{
        render_phase::{
            CachedRenderPipelinePhaseItem, DrawFunctionId, PhaseItem, PhaseItemExtraIndex,
            RenderCommand, RenderCommandResult, SetItemPipeline, SortedPhaseItem,
            TrackedRenderPass,
        },
        render_resource::CachedRenderPipelineId,
        sync_world::MainEntity,
        view::ExtractedView,
    },
};
use indexmap::IndexMap;

use super::EntityOutlines;
use super::mask::{EntityMaskViews, MaskSlots};

/// One marked mesh in a view's mask phase.
pub(crate) struct EntityMask3d {
    pub distance: FloatOrd,
    pub entity: (Entity, MainEntity),
    pub pipeline: CachedRenderPipelineId,
    pub draw_function: DrawFunctionId,
    pub batch_range: Range<u32>,
    pub extra_index: PhaseItemExtraIndex,
    pub indexed: bool,
}

impl PhaseItem for EntityMask3d {
    /// One draw per mesh: each binds its own slot.
    const AUTOMATIC_BATCHING: bool = false;

    fn entity(&self) -> Entity {
        self.entity.0
    }

    fn main_entity(&self) -> MainEntity {
        self.entity.1
    }

    fn draw_function(&self) -> DrawFunctionId {
        self.draw_function
    }

    fn batch_range(&self) -> &Range<u32> {
        &self.batch_range
    }

    fn batch_range_mut(&mut self) -> &mut Range<u32> {
        &mut self.batch_range
    }

    fn extra_index(&self) -> PhaseItemExtraIndex {
        self.extra_index.clone()
    }

    fn batch_range_and_extra_index_mut(&mut self) -> (&mut Range<u32>, &mut PhaseItemExtraIndex) {
        (&mut self.batch_range, &mut self.extra_index)
    }
}

impl SortedPhaseItem for EntityMask3d {
    type SortKey = FloatOrd;

    /// Unordered: the mask's own depth test picks the nearest mesh.
    fn sort_key(&self) -> FloatOrd {
        self.distance
    }

    /// Set when queued (every frame: the items are transient).
    fn recalculate_sort_keys(
        _items: &mut IndexMap<(Entity, MainEntity), Self, EntityHash>,
        _view: &ExtractedView,
    ) {
    }

    fn indexed(&self) -> bool {
        self.indexed
    }
}

impl CachedRenderPipelinePhaseItem for EntityMask3d {
    fn cached_pipeline(&self) -> CachedRenderPipelineId {
        self.pipeline
    }
}

pub(super) type DrawEntityMask = (
    SetItemPipeline,
    SetMeshViewBindGroup<0>,
    SetMeshViewBindingArrayBindGroup<1>,
    SetMeshBindGroup<2>,
    SetMaskSlotBindGroup<3>,
    DrawMesh,
);

/// Binds the drawn mesh's slot and the view's depth.
pub(super) struct SetMaskSlotBindGroup<const I: usize>;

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
