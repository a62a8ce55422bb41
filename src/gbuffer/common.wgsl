// Helpers shared by every NPR stage: the per-view settings, depth linearisation and
// view-space reconstruction. CPU twins live in `gbuffer/mod.rs` and are unit-tested there.
#define_import_path bevy_npr_ssao::common

#import bevy_render::view::View

struct NprSettings {
    ao_size: vec2<f32>,
    ao_divisor: f32,
    radius: f32,
    intensity: f32,
    bias: f32,
    blur_radius: u32,
    depth_sigma: f32,
    normal_sigma: f32,
    silhouette_color: vec4<f32>,
    ridge_color: vec4<f32>,
    valley_color: vec4<f32>,
    // Line widths in pixels (silhouette, ridge, valley; 0 = off), search radius in w.
    line_widths: vec4<f32>,
    // Silhouette relative depth jump; ridge and valley cosines of the crease angle.
    edge_thresholds: vec4<f32>,
    noise: array<vec4<f32>, 16>,
    kernel: array<vec4<f32>, 256>,
}

@group(0) @binding(0) var<uniform> view: View;
@group(0) @binding(1) var<uniform> settings: NprSettings;
@group(0) @binding(2) var prepass_depth: texture_depth_2d;
@group(0) @binding(3) var prepass_normals: texture_2d<f32>;

// Linear depth of pixels that hit nothing. Finite, so no stage ever computes inf - inf;
// every stage tests `is_sky` before doing arithmetic with it.
const SKY_DEPTH: f32 = 3.0e38;

fn is_sky(linear_depth: f32) -> bool {
    return linear_depth >= 1.0e38;
}

// Distance in front of the camera (-z in view space) of a device depth. Solves
// depth = (P22 z + P32) / (P23 z + P33) for z, which covers Bevy's reversed-Z infinite
// perspective (z = -near / depth) and orthographic projections alike. Depth 0 is the
// cleared far plane: the sky, never divided by.
fn linear_depth_from_device(device_depth: f32) -> f32 {
    let p = view.clip_from_view;
    let denominator = device_depth * p[2][3] - p[2][2];
    if device_depth <= 0.0 || abs(denominator) < 1e-30 {
        return SKY_DEPTH;
    }
    let z = (p[3][2] - device_depth * p[3][3]) / denominator;
    return min(-z, SKY_DEPTH);
}

// View-space position of the point at normalised device xy with the given linear depth.
fn view_position(ndc: vec2<f32>, linear_depth: f32) -> vec3<f32> {
    let p = view.clip_from_view;
    let z = -linear_depth;
    let w = p[2][3] * z + p[3][3];
    let x = (ndc.x * w - p[2][0] * z - p[3][0]) / p[0][0];
    let y = (ndc.y * w - p[2][1] * z - p[3][1]) / p[1][1];
    return vec3(x, y, z);
}

// Normalised device xy of the centre of a pixel of a texture covering the viewport.
fn ndc_of_pixel(pixel: vec2<f32>, size: vec2<f32>) -> vec2<f32> {
    let uv = (pixel + 0.5) / size;
    return vec2(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0);
}

// Top-left full-resolution prepass texel of an AO-resolution pixel.
fn prepass_texel(ao_pixel: vec2<i32>) -> vec2<i32> {
    let full = vec2<i32>(view.viewport.xy) + ao_pixel * i32(settings.ao_divisor);
    return clamp(full, vec2(0), vec2<i32>(textureDimensions(prepass_depth)) - 1);
}

// World-space unit normal from Bevy's normal prepass (encoded n * 0.5 + 0.5).
fn world_normal(texel: vec2<i32>) -> vec3<f32> {
    let n = textureLoad(prepass_normals, texel, 0).xyz * 2.0 - 1.0;
    let len = length(n);
    return select(vec3(0.0, 0.0, 1.0), n / len, len > 1e-6);
}

fn view_normal(world: vec3<f32>) -> vec3<f32> {
    let n = (view.view_from_world * vec4(world, 0.0)).xyz;
    let len = length(n);
    return select(vec3(0.0, 0.0, 1.0), n / len, len > 1e-6);
}
