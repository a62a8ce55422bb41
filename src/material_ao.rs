//! Shared between the AO chain (which writes it, `ao/apply.rs`) and toon materials
//! (which read it): the material AO texture, through which a camera has its toon
//! materials apply its AO themselves: as `Ssao::apply` says, and also under
//! `Multiply` when every opaque mesh it sees is toon (so that no composite pass
//! runs); and beside it one texel saying how (the tint and the mode).
//!
//! Why one texture for every camera: a material's bind group belongs to the material,
//! not to a camera, and Bevy 0.19 gives materials no per-view binding of ours (its own
//! SSAO slot in the view bind group is filled only by its own SSAO). Cameras render one
//! after another, and each writes the texture just before its main pass (or clears it
//! to "no occlusion"), so its toon meshes read what it wrote.
//!
//! One source of truth, in the render world: the [`MaterialAo`] resource always exists
//! and is always bound, a white texel while no camera needs more, so a toon pipeline
//! never depends on whether some camera (of this app or another in the process) uses
//! it.

use std::sync::atomic::AtomicBool;

use crate::memory::{NprTexture, StageTextures, report_shared_textures};

use bevy::{
    image::ToExtents,
    prelude::*,
    render::{
        GpuResourceAppExt, RenderApp,
        render_resource::{
            Extent3d, TexelCopyBufferLayout, Texture, TextureDescriptor, TextureDimension,
            TextureFormat, TextureUsages, TextureView,
        },
        renderer::{RenderDevice, RenderQueue},
    },
};

/// The material AO texture: the AO's visibility, 1 (white) for "no occlusion".
pub(crate) const MATERIAL_AO_FORMAT: TextureFormat = TextureFormat::R8Unorm;

/// The texel saying how toon materials apply the visibility: rgb the camera's tint
/// (stored sRGB-encoded, so that a dark tint keeps the precision the eye sees; read
/// back linear), alpha a [`MaterialAoMode`] halved (0, 0.5 or 1; alpha is stored
/// linear).
const MATERIAL_AO_USE_FORMAT: TextureFormat = TextureFormat::Rgba8UnormSrgb;

/// How a camera's toon materials apply its AO; twice what `toon.wgsl` reads in the
/// alpha of the use texel.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub(crate) enum MaterialAoMode {
    /// The lit colour times the AO towards the tint, as the composite would (what
    /// `AoApply::Multiply` asks for, drawn by the material when nothing else needs the
    /// composite).
    Multiply = 0,
    /// The ambient light darkened towards the tint (`AoApply::AmbientOnly`).
    Ambient = 1,
    /// Bands lowered by the occlusion (`AoApply::BandShift`).
    Bands = 2,
}

impl MaterialAoMode {
    /// The use texel of a camera with this mode and `tint` (linear).
    pub(crate) fn texel(self, tint: LinearRgba) -> LinearRgba {
        LinearRgba {
            alpha: self as u8 as f32 * 0.5,
            ..tint
        }
    }
}

/// Render world: the material AO texture every toon material binds, and its use texel.
/// One white texel while no active camera with `Ssao` sees toon meshes; otherwise the
/// largest such camera's target, never shrinking while one needs it (so a resize does
/// not reallocate it twice). The AO chain resizes it in the extract schedule
/// (`ao/apply.rs`); when it is reallocated, the toon materials' bind groups are rebuilt
/// in the render world (`toon/mod.rs`), with no asset event in the game's world.
#[derive(Resource)]
pub struct MaterialAo {
    texture: Texture,
    pub(crate) view: TextureView,
    size: UVec2,
    /// Whether the texture holds white (cleared by a camera without material AO),
    /// so that the next such camera need not clear it again. A new texture is zeros.
    pub(crate) white: AtomicBool,
    /// One texel: how the visibility is applied (a [`MaterialAoMode`] and the tint),
    /// cleared to the drawing camera's before its toon materials read it.
    use_texture: Texture,
    /// The use texel's view, which toon materials bind and cameras clear.
    pub(crate) use_view: TextureView,
}

impl FromWorld for MaterialAo {
    fn from_world(world: &mut World) -> Self {
        Self::white_texel(world.resource(), world.resource())
    }
}

impl MaterialAo {
    /// One white texel: no occlusion, wherever a toon mesh reads it (the shader clamps
    /// its coordinates to the texture).
    fn white_texel(device: &RenderDevice, queue: &RenderQueue) -> Self {
        let texture = visibility_texture(device, queue, UVec2::ONE);
        let use_texture = new_texture(
            device,
            "npr_material_ao_use",
            UVec2::ONE,
            MATERIAL_AO_USE_FORMAT,
        );
        Self {
            view: texture.create_view(&default()),
            texture,
            size: UVec2::ONE,
            white: AtomicBool::new(true),
            use_view: use_texture.create_view(&default()),
            use_texture,
        }
    }

    /// The new size, if any, for cameras needing at most `needed` (none: no camera
    /// needs the texture): the white texel for none, never smaller than today's
    /// otherwise.
    pub(crate) fn new_size(&self, needed: Option<UVec2>) -> Option<UVec2> {
        let size = needed.map_or(UVec2::ONE, |needed| needed.max(self.size));
        (size != self.size).then_some(size)
    }

    /// Reallocates the texture at `size`: one white texel, or a texture that reads as
    /// zeros until a camera draws or clears it. The use texel stays.
    pub(crate) fn reallocate(&mut self, device: &RenderDevice, queue: &RenderQueue, size: UVec2) {
        self.texture = visibility_texture(device, queue, size);
        self.view = self.texture.create_view(&default());
        self.size = size;
        self.white = AtomicBool::new(size == UVec2::ONE);
    }
}

/// The visibility texture at `size`, white if it is one texel.
fn visibility_texture(device: &RenderDevice, queue: &RenderQueue, size: UVec2) -> Texture {
    let texture = new_texture(device, "npr_material_ao", size, MATERIAL_AO_FORMAT);
    if size == UVec2::ONE {
        queue.write_texture(
            texture.as_image_copy(),
            &[u8::MAX],
            TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(1),
                rows_per_image: None,
            },
            Extent3d::default(),
        );
    }
    texture
}

impl StageTextures for MaterialAo {
    fn textures(&self) -> Vec<NprTexture> {
        vec![
            NprTexture::of("npr_material_ao", &self.texture),
            NprTexture::of("npr_material_ao_use", &self.use_texture),
        ]
    }
}

/// Where the AO chain sizes [`MaterialAo`] (render world, `ExtractSchedule`).
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub(crate) struct MaterialAoSizing;

/// Registers the always-present [`MaterialAo`] (again after a device loss).
pub(crate) struct MaterialAoPlugin;

impl Plugin for MaterialAoPlugin {
    fn build(&self, app: &mut App) {
        if let Some(render_app) = app.get_sub_app_mut(RenderApp) {
            render_app.init_gpu_resource::<MaterialAo>();
        }
        report_shared_textures::<MaterialAo>(app);
    }
}

fn new_texture(
    device: &RenderDevice,
    label: &'static str,
    size: UVec2,
    format: TextureFormat,
) -> Texture {
    device.create_texture(&TextureDescriptor {
        label: Some(label),
        size: size.to_extents(),
        mip_level_count: 1,
        sample_count: 1,
        dimension: TextureDimension::D2,
        format,
        usage: TextureUsages::RENDER_ATTACHMENT
            | TextureUsages::TEXTURE_BINDING
            | TextureUsages::COPY_DST,
        view_formats: &[],
    })
}
