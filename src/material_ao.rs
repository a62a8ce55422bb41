//! Shared between the AO chain (which writes it, `ao/apply.rs`) and toon materials
//! (which read it): the material AO texture, through which a camera whose
//! `Ssao::apply` is not `Multiply` has its toon materials apply its AO themselves.
//!
//! Why one texture for every camera: a material's bind group belongs to the material,
//! not to a camera, and Bevy 0.19 gives materials no per-view binding of ours (its own
//! SSAO slot in the view bind group is filled only by its own SSAO). Cameras render one
//! after another, and each writes the texture just before its main pass (or clears it
//! to "no occlusion"), so its toon meshes read what it wrote.

use std::sync::atomic::{AtomicBool, Ordering};

use bevy::{
    image::ToExtents,
    prelude::*,
    render::{
        Extract, ExtractSchedule, RenderApp,
        render_resource::{
            Texture, TextureDescriptor, TextureDimension, TextureFormat, TextureUsages, TextureView,
        },
        renderer::RenderDevice,
    },
};

/// The material AO texture: rgb darkens ambient light (`AoApply::AmbientOnly`), alpha
/// is the AO that lowers bands (`AoApply::BandShift`); white is "no occlusion".
pub(crate) const MATERIAL_AO_FORMAT: TextureFormat = TextureFormat::Rgba8Unorm;

/// Main world: the size of the material AO texture, zero for none. The AO chain sets
/// it (in [`MaterialAoSizing`]) to the largest target of an active camera whose
/// `Ssao::apply` is not `Multiply`; it never shrinks, so that a resize does not
/// reallocate it twice, and drops to zero when no camera needs it. When it changes,
/// toon materials rebuild their bind groups.
#[derive(Resource, Default, Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) struct MaterialAoSize(pub UVec2);

/// Where [`MaterialAoSize`] is set (in `PostUpdate`, after the cameras' sizes).
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub(crate) struct MaterialAoSizing;

/// Render world: the material AO texture, while [`MaterialAoSize`] is not zero.
#[derive(Resource)]
pub struct MaterialAo {
    pub(crate) view: TextureView,
    size: UVec2,
    /// Whether the texture holds white (cleared by a camera without material AO),
    /// so that the next such camera need not clear it again. A new texture is zeros.
    pub(crate) white: AtomicBool,
}

/// Whether the render world has a material AO texture, for toon materials'
/// specialisation: a material binds the texture and reads it only while one exists
/// (`ToonShading::bind_group_data` has no access to resources). Set every frame in the
/// extract schedule, before materials prepare their bind groups. One flag for the
/// process: two apps rendering at once, one with material AO and one without, could
/// see each other's (the harness and the tests run one app at a time).
static IN_USE: AtomicBool = AtomicBool::new(false);

pub(crate) fn material_ao_in_use() -> bool {
    IN_USE.load(Ordering::Relaxed)
}

pub(crate) struct MaterialAoPlugin;

impl Plugin for MaterialAoPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<MaterialAoSize>();
        if let Some(render_app) = app.get_sub_app_mut(RenderApp) {
            render_app.add_systems(ExtractSchedule, extract_material_ao);
        }
    }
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
    IN_USE.store(size != UVec2::ZERO, Ordering::Relaxed);
    if size == UVec2::ZERO {
        if current.is_some() {
            commands.remove_resource::<MaterialAo>();
        }
        return;
    }
    if current.is_some_and(|current| current.size == size) {
        return;
    }
    let texture: Texture = render_device.create_texture(&TextureDescriptor {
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
        white: AtomicBool::new(false),
    });
}
