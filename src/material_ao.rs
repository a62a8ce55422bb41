//! Shared between the AO chain (which writes it, `ao/apply.rs`) and toon materials
//! (which read it): the material AO texture, through which a camera has its toon
//! materials apply its AO themselves: as `Ssao::apply` says, and also under
//! `Multiply` when every opaque mesh it sees is toon (so that no composite pass
//! runs); and beside it one texel saying how (the tint, the mode and the AO's
//! resolution).
//!
//! Why one texture for every camera: a material's bind group belongs to the material,
//! not to a camera, and Bevy 0.19 gives materials no per-view binding of ours (its own
//! SSAO slot in the view bind group is filled only by its own SSAO). Cameras render one
//! after another, and each writes the texture just before its main pass (or clears it
//! to "no occlusion"), so its toon meshes read what it wrote.
//!
//! One source of truth, in the render world: the [`MaterialAo`] resource always exists
//! and is always bound, one texel of no occlusion while no camera needs more, so a toon
//! pipeline never depends on whether some camera (of this app or another in the
//! process) uses it.

use std::sync::atomic::AtomicBool;

use crate::memory::{NprTexture, StageTextures, report_shared_textures};

use bevy::{
    image::ToExtents,
    prelude::*,
    render::{
        GpuResourceAppExt, RenderApp,
        render_resource::{
            Extent3d, LoadOp, Operations, RenderPassColorAttachment, StoreOp,
            TexelCopyBufferLayout, Texture, TextureDescriptor, TextureDimension, TextureFormat,
            TextureUsages, TextureView,
        },
        renderer::{RenderDevice, RenderQueue},
    },
};

/// The material AO texture, at the AO's resolution: each AO texel with the G-buffer's
/// depth and normal there, from which toon materials upsample it depth-aware as the
/// composite does (`pack_normal_and_ao` in `surface.wgsl`: x the linear depth's bits, y
/// the AO in 8 bits and the view-space normal in two 12-bit octahedral numbers).
/// Reading the AO at half resolution in the material, instead of a full-resolution
/// visibility a fullscreen pass upsampled for it, takes that pass out of the frame
/// (`README`, the whole frame). [`MaterialAo::NO_OCCLUSION`] reads 1 anywhere.
pub(crate) const MATERIAL_AO_FORMAT: TextureFormat = TextureFormat::Rg32Uint;

/// The texel saying how toon materials apply the AO: rgb the camera's tint (stored
/// sRGB-encoded, so that a dark tint keeps the precision the eye sees; read back
/// linear), alpha a [`MaterialAoMode`] and the AO's resolution, as
/// `(mode + 3 (divisor - 1)) / 5` (alpha is stored linear; `toon.wgsl` decodes it).
const MATERIAL_AO_USE_FORMAT: TextureFormat = TextureFormat::Rgba8UnormSrgb;

/// How a camera's toon materials apply its AO (in the use texel's alpha:
/// [`MaterialAoMode::texel`]).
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
    /// The use texel of a camera with this mode, `tint` (linear), and its AO at one
    /// texel per `divisor` x `divisor` pixels (1 or 2).
    pub(crate) fn texel(self, tint: LinearRgba, divisor: u32) -> LinearRgba {
        let code = self as u32 + 3 * (divisor.clamp(1, 2) - 1);
        LinearRgba {
            alpha: code as f32 / 5.0,
            ..tint
        }
    }
}

/// Render world: the material AO texture every toon material binds, and its use texel.
/// One texel of no occlusion while no active camera with `Ssao` sees toon meshes;
/// otherwise the largest such camera's AO textures, never shrinking while one needs it
/// (so a resize does not reallocate it twice). The AO chain resizes it in the extract
/// schedule (`ao/apply.rs`); when it is reallocated, the toon materials' bind groups
/// are rebuilt in the render world (`toon/mod.rs`), with no asset event in the game's
/// world.
#[derive(Resource)]
pub struct MaterialAo {
    texture: Texture,
    pub(crate) view: TextureView,
    size: UVec2,
    /// Whether the texture holds no occlusion (cleared by a camera without material
    /// AO), so that the next such camera need not clear it again. A new texture is
    /// zeros.
    pub(crate) unoccluded: AtomicBool,
    /// One texel: how the AO is applied (a [`MaterialAoMode`] and the tint),
    /// cleared to the drawing camera's before its toon materials read it.
    use_texture: Texture,
    /// The use texel's view, which toon materials bind and cameras clear.
    pub(crate) use_view: TextureView,
}

impl FromWorld for MaterialAo {
    fn from_world(world: &mut World) -> Self {
        Self::unoccluded_texel(world.resource(), world.resource())
    }
}

impl MaterialAo {
    /// The clear colour of "no occlusion": depth 0 and the AO 1 (255 in y's lowest
    /// bits), which reads 1 wherever a toon mesh lies and however it upsamples.
    pub(crate) const NO_OCCLUSION: [u32; 2] = [0, 255];

    /// The texture cleared to [`Self::NO_OCCLUSION`].
    pub(crate) fn cleared(&self) -> RenderPassColorAttachment<'_> {
        // Integers as floats, which a clear of an integer texture casts back.
        let [x, y] = Self::NO_OCCLUSION.map(|word| word as f32);
        RenderPassColorAttachment {
            view: &self.view,
            depth_slice: None,
            resolve_target: None,
            ops: Operations {
                load: LoadOp::Clear(LinearRgba::new(x, y, 0.0, 0.0).into()),
                store: StoreOp::Store,
            },
        }
    }

    /// One texel of no occlusion, wherever a toon mesh reads it (the shader clamps
    /// its coordinates to the texture).
    fn unoccluded_texel(device: &RenderDevice, queue: &RenderQueue) -> Self {
        let texture = ao_texels_texture(device, queue, UVec2::ONE);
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
            unoccluded: AtomicBool::new(true),
            use_view: use_texture.create_view(&default()),
            use_texture,
        }
    }

    /// The new size, if any, for cameras needing at most `needed` (none: no camera
    /// needs the texture): one texel for none, never smaller than today's
    /// otherwise.
    pub(crate) fn new_size(&self, needed: Option<UVec2>) -> Option<UVec2> {
        let size = needed.map_or(UVec2::ONE, |needed| needed.max(self.size));
        (size != self.size).then_some(size)
    }

    /// Reallocates the texture at `size`: one texel of no occlusion, or a texture that
    /// reads as zeros until a camera draws or clears it. The use texel stays.
    pub(crate) fn reallocate(&mut self, device: &RenderDevice, queue: &RenderQueue, size: UVec2) {
        self.texture = ao_texels_texture(device, queue, size);
        self.view = self.texture.create_view(&default());
        self.size = size;
        self.unoccluded = AtomicBool::new(size == UVec2::ONE);
    }
}

/// The material AO texture at `size`, of no occlusion if it is one texel.
fn ao_texels_texture(device: &RenderDevice, queue: &RenderQueue, size: UVec2) -> Texture {
    let texture = new_texture(device, "npr_material_ao", size, MATERIAL_AO_FORMAT);
    if size == UVec2::ONE {
        let texel: Vec<u8> = MaterialAo::NO_OCCLUSION
            .iter()
            .flat_map(|word| word.to_le_bytes())
            .collect();
        queue.write_texture(
            texture.as_image_copy(),
            &texel,
            TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(texel.len() as u32),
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
