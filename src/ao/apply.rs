//! Where [`AoApply`] has toon materials apply the AO themselves
//! ([`AoApply::AmbientOnly`], [`AoApply::BandShift`]): the camera's AO is drawn, by the
//! composite pipeline without its blend, into one texture that `ToonMaterial` reads in
//! the main pass, and the composite then skips toon pixels.
//!
//! Why one texture for every camera: a material's bind group belongs to the material,
//! not to a camera, and Bevy 0.19 gives materials no per-view binding of ours (its own
//! SSAO slot in the view bind group is filled only by its own SSAO). Cameras render one
//! after another, and each writes the texture just before its main pass (or clears it
//! to "no occlusion"), so its toon meshes read what it wrote.

use bevy::{
    camera::CameraUpdateSystems,
    core_pipeline::schedule::Core3d,
    image::ToExtents,
    prelude::*,
    render::{
        Extract, ExtractSchedule, Render, RenderApp, RenderSystems,
        camera::ExtractedCamera,
        diagnostic::RecordDiagnostics,
        render_resource::*,
        renderer::{RenderContext, RenderDevice, ViewQuery},
        view::{Msaa, ViewUniformOffset},
    },
};

use super::composite::{CompositeKey, CompositeOutput, CompositePipeline};
use super::resources::AoBindGroups;
use super::settings::{AoApply, Ssao};
use crate::NprSystems;
use crate::fullscreen::draw_over_view;

/// The material AO texture: rgb darkens ambient light ([`AoApply::AmbientOnly`]), alpha
/// is the AO that lowers bands ([`AoApply::BandShift`]); white is "no occlusion".
pub(crate) const MATERIAL_AO_FORMAT: TextureFormat = TextureFormat::Rgba8Unorm;

/// Main world: the size of the material AO texture, zero for none. It grows to the
/// largest target of an active camera whose `Ssao::apply` is not `Multiply` (it never
/// shrinks, so that a resize does not reallocate it twice) and drops to zero when no
/// camera needs it. When it changes, toon materials rebuild their bind groups.
#[derive(Resource, Default, Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) struct MaterialAoSize(pub UVec2);

/// Render world: the material AO texture, while [`MaterialAoSize`] is not zero.
#[derive(Resource)]
pub struct MaterialAo {
    pub(crate) view: TextureView,
    size: UVec2,
}

pub(crate) struct MaterialAoPlugin;

impl Plugin for MaterialAoPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<MaterialAoSize>()
            .add_systems(PostUpdate, size_material_ao.after(CameraUpdateSystems));
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .add_systems(ExtractSchedule, extract_material_ao)
            .add_systems(
                Render,
                prepare_material_ao_pipelines.in_set(RenderSystems::Prepare),
            )
            .add_systems(Core3d, material_ao_node.in_set(NprSystems::MaterialAo));
    }
}

/// Sizes [`MaterialAoSize`] from the cameras that need the texture.
pub(crate) fn size_material_ao(cameras: Query<(&Camera, &Ssao)>, mut size: ResMut<MaterialAoSize>) {
    let needed = cameras
        .iter()
        .filter(|(camera, ssao)| camera.is_active && ssao.apply != AoApply::Multiply)
        .filter_map(|(camera, _)| camera.physical_target_size())
        .reduce(UVec2::max);
    let new = needed.map_or(UVec2::ZERO, |needed| needed.max(size.0));
    size.set_if_neq(MaterialAoSize(new));
}

/// (Re)allocates the render world's texture when the size changed. In the extract
/// schedule, so that toon materials preparing their bind groups this frame bind it.
fn extract_material_ao(
    mut commands: Commands,
    size: Extract<Res<MaterialAoSize>>,
    current: Option<Res<MaterialAo>>,
    render_device: Res<RenderDevice>,
) {
    let size = size.0;
    if size == UVec2::ZERO {
        if current.is_some() {
            commands.remove_resource::<MaterialAo>();
        }
        return;
    }
    if current.is_some_and(|current| current.size == size) {
        return;
    }
    let texture = render_device.create_texture(&TextureDescriptor {
        label: Some("npr_material_ao"),
        size: size.to_extents(),
        mip_level_count: 1,
        sample_count: 1,
        dimension: TextureDimension::D2,
        format: MATERIAL_AO_FORMAT,
        usage: TextureUsages::RENDER_ATTACHMENT | TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    });
    commands.insert_resource(MaterialAo {
        view: texture.create_view(&default()),
        size,
    });
}

#[derive(Component)]
struct MaterialAoPipelineId(CachedRenderPipelineId);

fn prepare_material_ao_pipelines(
    mut commands: Commands,
    pipeline_cache: Res<PipelineCache>,
    mut pipelines: ResMut<SpecializedRenderPipelines<CompositePipeline>>,
    pipeline: Res<CompositePipeline>,
    views: Query<(Entity, &Ssao, Option<&Msaa>)>,
    stale: Query<(Entity, Option<&Ssao>), With<MaterialAoPipelineId>>,
) {
    for (entity, ssao) in &stale {
        if ssao.is_none_or(|ssao| ssao.apply == AoApply::Multiply) {
            commands.entity(entity).remove::<MaterialAoPipelineId>();
        }
    }
    for (entity, ssao, msaa) in &views {
        let output = match ssao.apply {
            AoApply::Multiply => continue,
            AoApply::AmbientOnly => CompositeOutput::MaterialAmbient,
            AoApply::BandShift => CompositeOutput::MaterialBands,
        };
        let key = CompositeKey {
            format: MATERIAL_AO_FORMAT,
            resolution: ssao.resolution,
            samples: msaa.map_or(1, Msaa::samples),
            output,
        };
        let id = pipelines.specialize(&pipeline_cache, &pipeline, key);
        commands.entity(entity).insert(MaterialAoPipelineId(id));
    }
}

/// What a view that draws its AO for its toon materials has.
type MaterialAoInputs = (
    &'static MaterialAoPipelineId,
    &'static AoBindGroups,
    &'static ViewUniformOffset,
);

/// While the material AO texture exists: every 3D camera clears it to white and, if
/// its toon materials apply its AO, draws the AO over its viewport.
fn material_ao_node(
    view: ViewQuery<(&ExtractedCamera, Option<MaterialAoInputs>)>,
    material_ao: Option<Res<MaterialAo>>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let Some(material_ao) = material_ao else {
        return;
    };
    let (camera, inputs) = view.into_inner();
    let attachment = RenderPassColorAttachment {
        view: &material_ao.view,
        depth_slice: None,
        resolve_target: None,
        ops: Operations {
            load: LoadOp::Clear(LinearRgba::WHITE.into()),
            store: StoreOp::Store,
        },
    };
    let drawn = inputs.and_then(|(id, bind_groups, view_offset)| {
        Some((
            pipeline_cache.get_render_pipeline(id.0)?,
            bind_groups,
            view_offset,
        ))
    });
    let Some((pipeline, bind_groups, view_offset)) = drawn else {
        // No AO of this camera's for its toon meshes: they read white.
        ctx.begin_tracked_render_pass(RenderPassDescriptor {
            label: Some("npr_material_ao_clear"),
            color_attachments: &[Some(attachment)],
            ..default()
        });
        return;
    };
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let span = diagnostics.time_span(ctx.command_encoder(), "npr/material_ao");
    draw_over_view(
        &mut ctx,
        "npr_material_ao",
        attachment,
        camera.viewport.as_ref(),
        pipeline,
        &[
            (&bind_groups.view, &[view_offset.offset]),
            (&bind_groups.gbuffer, &[]),
            (&bind_groups.final_ao, &[]),
        ],
    );
    span.end(ctx.command_encoder());
}
