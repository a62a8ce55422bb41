//! [`Frame`]: an image the headless renderer read back from the GPU, with the raw
//! floats of a float target, and how two captures compare.

use std::path::Path;

use bevy::{prelude::*, render::render_resource::TextureFormat};

/// An image read back from the GPU: RGBA8 (sRGB), and the raw floats when the target
/// is a float target ([`HeadlessRenderer::with_float_target`](super::HeadlessRenderer::with_float_target)).
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Width and height in pixels.
    pub size: UVec2,
    /// Row-major RGBA8 pixels, sRGB-encoded, `4 * width * height` bytes. For a float
    /// target, the floats clamped to `[0, 1]` and encoded (NaN as 0).
    pub rgba: Vec<u8>,
    /// Row-major RGBA pixels exactly as the GPU wrote them, for a float target: under
    /// [`NprDebugView`](crate::debug_view::NprDebugView) these are the raw buffers
    /// (linear depth, normals, AO), so a NaN or an infinity can be seen. `None` for an
    /// 8-bit target.
    pub floats: Option<Vec<Vec4>>,
}

impl Frame {
    /// The RGBA bytes of pixel `(x, y)`, `(0, 0)` at the top left.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = 4 * (y * self.size.x + x) as usize;
        self.rgba[i..i + 4].try_into().unwrap()
    }

    /// The red channel of `(x, y)` in `[0, 1]`. Under
    /// [`NprDebugView::RawAo`](crate::debug_view::NprDebugView) or `BlurredAo`, this is
    /// the AO value itself (to 1/255).
    pub fn value(&self, x: u32, y: u32) -> f32 {
        self.pixel(x, y)[0] as f32 / 255.0
    }

    /// The raw float pixel `(x, y)` of a float target.
    pub fn float(&self, x: u32, y: u32) -> Option<Vec4> {
        let floats = self.floats.as_ref()?;
        floats.get((y * self.size.x + x) as usize).copied()
    }

    /// Every pixel's [`value`](Self::value), row-major.
    pub fn values(&self) -> Vec<f32> {
        self.rgba
            .chunks_exact(4)
            .map(|p| p[0] as f32 / 255.0)
            .collect()
    }

    /// Writes the image as a PNG (alpha dropped).
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<(), image::ImageError> {
        let rgb: Vec<u8> = self
            .rgba
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect();
        image::RgbImage::from_raw(self.size.x, self.size.y, rgb)
            .expect("buffer matches size")
            .save(path)
    }
}

/// Relative difference of two float captures that [`Frame::same_image`] still counts
/// as the same image: a few units in the last place of an `f32`.
pub const FLOAT_JITTER: f32 = 1e-6;

impl Frame {
    /// Bit-for-bit equality: unlike `==`, a frame with a NaN equals itself.
    pub fn same_bits(&self, other: &Frame) -> bool {
        let bits = |f: &Frame| {
            f.floats.as_ref().map(|v| {
                v.iter()
                    .flat_map(|p| p.to_array().map(f32::to_bits))
                    .collect::<Vec<_>>()
            })
        };
        self.size == other.size && self.rgba == other.rgba && bits(self) == bits(other)
    }

    /// Whether `other` shows the same settled image: the same bytes, and floats equal
    /// bit for bit or within [`FLOAT_JITTER`] of each other. Bevy sums clustered lights
    /// in an order that can change from frame to frame (with hundreds of lights the
    /// last bit of a lit colour then flickers), which an 8-bit target rounds away and a
    /// float target keeps.
    pub fn same_image(&self, other: &Frame) -> bool {
        let floats_match = match (&self.floats, &other.floats) {
            (Some(a), Some(b)) => a.iter().zip(b).all(|(x, y)| {
                x.to_array().iter().zip(y.to_array()).all(|(&x, y)| {
                    x.to_bits() == y.to_bits()
                        || (x - y).abs() <= FLOAT_JITTER * x.abs().max(y.abs())
                })
            }),
            (None, None) => true,
            _ => false,
        };
        self.size == other.size && self.rgba == other.rgba && floats_match
    }

    pub(super) fn from_image(image: Image) -> Self {
        let size = image.size();
        let pixels = (size.x * size.y) as usize;
        let format = image.texture_descriptor.format;
        let mut data = image.data.unwrap_or_default();
        if format != TextureFormat::Rgba32Float {
            data.truncate(4 * pixels);
            return Frame {
                size,
                rgba: data,
                floats: None,
            };
        }
        let floats: Vec<Vec4> = data
            .chunks_exact(16)
            .take(pixels)
            .map(|p| {
                Vec4::from_array(core::array::from_fn(|i| {
                    f32::from_le_bytes(p[4 * i..4 * i + 4].try_into().unwrap())
                }))
            })
            .collect();
        let encode = |v: f32| {
            let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
            (crate::toon::lab::linear_to_srgb_channel(v) * 255.0).round() as u8
        };
        let rgba = floats
            .iter()
            .flat_map(|p| {
                let [r, g, b, a] = p.to_array();
                [
                    encode(r),
                    encode(g),
                    encode(b),
                    (a.clamp(0.0, 1.0) * 255.0) as u8,
                ]
            })
            .collect();
        Frame {
            size,
            rgba,
            floats: Some(floats),
        }
    }
}
