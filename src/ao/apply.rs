//! Where toon materials apply a camera's AO themselves: the camera's AO texels are
//! packed with their depths and normals, by the composite pipeline without its blend at
//! the AO's resolution, into the material AO texture (`crate::material_ao`) from which
//! `ToonMaterial` upsamples the AO in the main pass, with the use texel saying how.
//! [`AoApply::AmbientOnly`] and [`AoApply::BandShift`] ask for it; under
//! [`AoApply::Multiply`] the toon materials multiply the AO in themselves when every
//! opaque mesh the camera sees is toon, and the composite pass (a fullscreen blend over
//! the main texture, every sample with MSAA) does not run. This module
//! decides who applies each camera's AO ([`AoAppliers`]), sizes the texture and draws
//! (or clears) it per camera.

use std::any::TypeId;
use std::sync::atomic::Ordering;

use bevy::camera::visibility::RenderLayers;
use bevy::{
    camera::{
        Viewport,
        visibility::{NoCpuCulling, VisibleEntities},
    },
    core_pipeline::schedule::Core3d,
    light::cluster::ClusterVisibilityClass,
    pbr::MeshMaterial3d,
    prelude::*,
    render::{
        Extract, ExtractSchedule, RenderApp,
        diagnostic::RecordDiagnostics,
        render_resource::*,
        renderer::{RenderContext, RenderDevice, RenderQueue, ViewQuery},
        sync_world::RenderEntity,
        view::ViewUniformOffset,
    },
};

use super::resources::{AoBindGroups, AoTextures};
use super::settings::{AoApply, Ssao};
use crate::fullscreen::draw_over_view;
use crate::material_ao::{MaterialAo, MaterialAoMode, MaterialAoSizing};
use crate::schedule::NprSystems;
use crate::toon::ToonMaterial;

pub(crate) struct MaterialAoPassPlugin;

impl Plugin for MaterialAoPassPlugin {
    fn build(&self, app: &mut App) {
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .add_systems(ExtractSchedule, decide_ao_appliers.in_set(MaterialAoSizing))
            .add_systems(Core3d, material_ao_node.in_set(NprSystems::MaterialAo));
    }
}

/// What kinds of opaque surface a camera sees.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
struct SeenSurfaces {
    /// A mesh with a `ToonMaterial`.
    toon: bool,
    /// Anything else the composite would darken: a mesh with another material (a
    /// `StandardMaterial` only if it is opaque or alpha-masked, any other material
    /// whatever its alpha), a meshlet mesh, anything of a kind not known to draw
    /// nothing in a 3D camera's opaque pass.
    other: bool,
}

impl SeenSurfaces {
    fn or(self, other: Self) -> Self {
        Self {
            toon: self.toon || other.toon,
            other: self.other || other.other,
        }
    }

    /// Both kinds seen: nothing more to learn.
    fn both(self) -> bool {
        self.toon && self.other
    }
}

/// Render world, on a view with `Ssao`: who applies its AO this frame, decided at
/// extraction from what the camera sees.
#[derive(Component, Clone, Copy, PartialEq, Eq, Debug)]
pub struct AoAppliers {
    /// How its toon materials apply the AO; none: they read no occlusion.
    pub(crate) material_mode: Option<MaterialAoMode>,
    /// Whether the composite multiplies the AO into the main texture (skipping toon
    /// materials' pixels where `material_mode` is some).
    pub(crate) composite: bool,
}

impl AoAppliers {
    /// Under `Multiply`, toon materials multiply the AO in themselves only if nothing
    /// else needs the composite: drawing the AO for them and blending it over the rest
    /// costs more than the composite alone (`README`, the whole frame). Under the other
    /// modes they always apply it, and the composite runs for what else is seen. With
    /// no toon mesh in view, the composite alone, whatever the mode.
    fn decide(apply: AoApply, seen: SeenSurfaces) -> Self {
        let materials = seen.toon && (apply != AoApply::Multiply || !seen.other);
        Self {
            material_mode: materials.then_some(MaterialAoMode::from(apply)),
            composite: !seen.toon || seen.other,
        }
    }
}

impl From<AoApply> for MaterialAoMode {
    fn from(apply: AoApply) -> Self {
        match apply {
            AoApply::Multiply => Self::Multiply,
            AoApply::AmbientOnly => Self::Ambient,
            AoApply::BandShift => Self::Bands,
        }
    }
}

/// What a mesh is drawn with, as far as the composite is concerned.
type MeshSurface = (
    Has<MeshMaterial3d<ToonMaterial>>,
    Option<&'static MeshMaterial3d<StandardMaterial>>,
);

/// A mesh that opts out of CPU culling: what it is drawn with, whether it is visible at
/// all, and its render layers.
type UnculledMesh = (
    MeshSurface,
    &'static InheritedVisibility,
    Option<&'static RenderLayers>,
);
/// Meshes that opt out of CPU culling, which no camera's `VisibleEntities` lists.
type UnculledMeshes = (With<Mesh3d>, With<NoCpuCulling>);

/// Whether a mesh drawn with `surface` is a toon surface, or another one the
/// composite must darken (a blended `StandardMaterial` draws after it: neither).
fn surface_of(
    (toon, standard): (bool, Option<&MeshMaterial3d<StandardMaterial>>),
    standard_materials: &Assets<StandardMaterial>,
) -> SeenSurfaces {
    let blended = |material: &MeshMaterial3d<StandardMaterial>| {
        standard_materials.get(material).is_some_and(|m| {
            matches!(
                m.alpha_mode,
                AlphaMode::Blend | AlphaMode::Premultiplied | AlphaMode::Add | AlphaMode::Multiply
            )
        })
    };
    SeenSurfaces {
        toon,
        other: !toon && !standard.is_some_and(blended),
    }
}

/// A camera with `Ssao`, as `decide_ao_appliers` reads it.
type AoCamera = (
    RenderEntity,
    &'static Camera,
    &'static Ssao,
    &'static VisibleEntities,
    Option<&'static RenderLayers>,
);

/// Decides each active camera's [`AoAppliers`] from what it sees this frame, and sizes
/// the [`MaterialAo`] texture for the cameras that see toon meshes, reallocating it (and
/// so marking the resource changed, which rebinds every toon material) only when its
/// size changes. Sized by what the cameras see rather than by who applies the AO, so
/// that a mesh of another material moving in and out of view (which switches a
/// `Multiply` camera between the toon materials and the composite) reallocates nothing.
#[allow(clippy::too_many_arguments)]
fn decide_ao_appliers(
    mut commands: Commands,
    cameras: Extract<Query<AoCamera>>,
    meshes: Extract<Query<MeshSurface, With<Mesh3d>>>,
    unculled: Extract<Query<UnculledMesh, UnculledMeshes>>,
    standard_materials: Extract<Res<Assets<StandardMaterial>>>,
    mut material_ao: ResMut<MaterialAo>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
) {
    let mut needed: Option<UVec2> = None;
    for (render_entity, camera, ssao, visible, layers) in &cameras {
        if !camera.is_active {
            continue;
        }
        // Meshes that opt out of CPU culling are in no camera's visible list: they
        // count for every camera that shares a render layer with them while they are
        // visible at all.
        let layers = layers.unwrap_or_default();
        let mut seen = unculled
            .iter()
            .filter(|(_, visibility, mesh_layers)| {
                visibility.get() && layers.intersects(mesh_layers.unwrap_or_default())
            })
            .fold(SeenSurfaces::default(), |seen, (surface, ..)| {
                seen.or(surface_of(surface, &standard_materials))
            });
        for (&class, entities) in &visible.entities {
            if class == TypeId::of::<Mesh3d>() {
                for surface in meshes.iter_many(entities) {
                    if seen.both() {
                        break;
                    }
                    seen = seen.or(surface_of(surface, &standard_materials));
                }
            } else if ![
                TypeId::of::<ClusterVisibilityClass>(),
                TypeId::of::<Mesh2d>(),
            ]
            .contains(&class)
                && !entities.is_empty()
            {
                // Lights and probes draw nothing, nor do 2D meshes in a 3D camera; any
                // other kind of thing might.
                seen.other = true;
            }
        }
        // The texture holds the camera's AO texels from its top-left corner.
        if seen.toon
            && let Some(viewport) = camera.physical_viewport_size()
        {
            let size = ssao.resolution.texture_size(viewport);
            needed = Some(needed.map_or(size, |needed| needed.max(size)));
        }
        commands
            .entity(render_entity)
            .insert(AoAppliers::decide(ssao.apply, seen));
    }
    if let Some(size) = material_ao.new_size(needed) {
        material_ao.reallocate(&device, &queue, size);
    }
}

/// How a view whose toon materials apply its AO ([`AoAppliers::material_mode`]) gives
/// it to them: the pipeline that packs the AO texels, with their depths and normals,
/// into the material AO texture (the composite's, specialized in `composite.rs`), and
/// the use texel that says how they apply it.
#[derive(Component)]
pub struct MaterialAoDraw {
    pub(crate) id: CachedRenderPipelineId,
    pub(crate) use_texel: LinearRgba,
}

/// What a view that draws its AO for its toon materials has.
type MaterialAoInputs = (
    &'static MaterialAoDraw,
    &'static AoTextures,
    &'static AoBindGroups,
    &'static ViewUniformOffset,
);

/// A 3D camera whose toon materials apply its AO packs its AO texels into the material
/// AO texture from the top-left corner, over its AO's size (the rest cleared to no
/// occlusion), and clears the use texel to its own; any other clears the texture to no
/// occlusion, unless it already is.
fn material_ao_node(
    view: ViewQuery<Option<MaterialAoInputs>>,
    material_ao: Res<MaterialAo>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let inputs = view.into_inner();
    let attachment = material_ao.cleared();
    let drawn = inputs.and_then(|(id, textures, bind_groups, view_offset)| {
        Some((
            pipeline_cache.get_render_pipeline(id.id)?,
            id.use_texel,
            textures,
            bind_groups,
            view_offset,
        ))
    });
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let Some((pipeline, use_texel, textures, bind_groups, view_offset)) = drawn else {
        // No AO of this camera's for its toon meshes: they read no occlusion. Cameras
        // record their passes in the order the GPU runs them, so the flag follows the
        // texture.
        if !material_ao.unoccluded.swap(true, Ordering::Relaxed) {
            let span = diagnostics.time_span(ctx.command_encoder(), "npr/material_ao_clear");
            ctx.begin_tracked_render_pass(RenderPassDescriptor {
                label: Some("npr_material_ao_clear"),
                color_attachments: &[Some(attachment)],
                ..default()
            });
            span.end(ctx.command_encoder());
        }
        return;
    };
    material_ao.unoccluded.store(false, Ordering::Relaxed);
    // The texture may be larger (it fits the largest camera); the rest of it stays
    // cleared.
    let ao_size = textures.gbuffer.texture.size();
    let viewport = Viewport {
        physical_size: UVec2::new(ao_size.width, ao_size.height),
        ..default()
    };
    let span = diagnostics.time_span(ctx.command_encoder(), "npr/material_ao");
    ctx.begin_tracked_render_pass(RenderPassDescriptor {
        label: Some("npr_material_ao_use"),
        color_attachments: &[Some(RenderPassColorAttachment {
            view: &material_ao.use_view,
            depth_slice: None,
            resolve_target: None,
            ops: Operations {
                load: LoadOp::Clear(use_texel.into()),
                store: StoreOp::Store,
            },
        })],
        ..default()
    });
    draw_over_view(
        &mut ctx,
        "npr_material_ao",
        attachment,
        Some(&viewport),
        pipeline,
        &[
            (&bind_groups.view, &[view_offset.offset]),
            (&bind_groups.gbuffer, &[]),
            (&bind_groups.final_ao, &[]),
        ],
    );
    span.end(ctx.command_encoder());
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every mode and every mix of surfaces in view: the toon materials apply the AO
    /// unless the composite alone is cheaper (`Multiply` beside other surfaces) or
    /// there is no toon mesh; the composite runs unless only toon meshes are seen.
    #[test]
    fn who_applies_the_ao() {
        let seen = |toon, other| SeenSurfaces { toon, other };
        let decided = |apply, toon, other| {
            let appliers = AoAppliers::decide(apply, seen(toon, other));
            (appliers.material_mode, appliers.composite)
        };
        use MaterialAoMode::*;
        for (apply, mode) in [
            (AoApply::Multiply, Multiply),
            (AoApply::AmbientOnly, Ambient),
            (AoApply::BandShift, Bands),
        ] {
            assert_eq!(
                decided(apply, true, false),
                (Some(mode), false),
                "{apply:?}"
            );
            assert_eq!(decided(apply, false, true), (None, true), "{apply:?}");
            assert_eq!(decided(apply, false, false), (None, true), "{apply:?}");
        }
        assert_eq!(decided(AoApply::Multiply, true, true), (None, true));
        assert_eq!(
            decided(AoApply::AmbientOnly, true, true),
            (Some(Ambient), true)
        );
        assert_eq!(decided(AoApply::BandShift, true, true), (Some(Bands), true));
    }

    /// A blended `StandardMaterial` draws after the composite would: it does not keep
    /// the composite. An opaque or masked one, or one not loaded yet, does.
    #[test]
    fn only_opaque_surfaces_of_other_materials_need_the_composite() {
        let mut materials = Assets::<StandardMaterial>::default();
        let mut with_alpha = |alpha_mode| {
            MeshMaterial3d(materials.add(StandardMaterial {
                alpha_mode,
                ..default()
            }))
        };
        let (glass, opaque, masked) = (
            with_alpha(AlphaMode::Blend),
            with_alpha(AlphaMode::Opaque),
            with_alpha(AlphaMode::Mask(0.5)),
        );
        let unloaded = MeshMaterial3d(Handle::<StandardMaterial>::default());
        let other = |material: &MeshMaterial3d<StandardMaterial>| {
            surface_of((false, Some(material)), &materials).other
        };
        assert!(!other(&glass));
        assert!(other(&opaque) && other(&masked) && other(&unloaded));
        assert_eq!(
            surface_of((true, None), &materials),
            SeenSurfaces {
                toon: true,
                other: false
            }
        );
        assert!(
            surface_of((false, None), &materials).other,
            "another material"
        );
    }
}
