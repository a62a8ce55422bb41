//! A test chart for L* quantisation: the `texture_bands` example and the toon tests.

use bevy::{asset::RenderAssetUsages, prelude::*, render::render_resource::TextureFormat};

/// A `size` x `size` sRGB test chart: hue around the x axis, lightness from light (top)
/// to dark (bottom), nearest-sampled so each texel can land on one pixel. It covers
/// many hues at every L*, which is what L* quantisation tests and figures need.
pub fn hue_lightness_chart(size: u32) -> Image {
    let size = size.max(2);
    let mut data = Vec::with_capacity((size * size * 4) as usize);
    for y in 0..size {
        for x in 0..size {
            let hue = x as f32 / size as f32 * 360.0;
            let lightness = 0.1 + 0.8 * (1.0 - y as f32 / (size - 1) as f32);
            data.extend_from_slice(&Color::hsl(hue, 0.8, lightness).to_srgba().to_u8_array());
        }
    }
    let mut image = Image::new(
        bevy::render::render_resource::Extent3d {
            width: size,
            height: size,
            depth_or_array_layers: 1,
        },
        bevy::render::render_resource::TextureDimension::D2,
        data,
        TextureFormat::Rgba8UnormSrgb,
        RenderAssetUsages::RENDER_WORLD | RenderAssetUsages::MAIN_WORLD,
    );
    image.sampler = bevy::image::ImageSampler::nearest();
    image
}
