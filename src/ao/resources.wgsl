// The AO chain's per-view settings (group 0, binding 3 of every AO pass); mirrors
// `AoSettingsUniform` in `resources.rs`.
#define_import_path bevy_npr_ssao::ao

#import bevy_npr_ssao::prepass::{view, prepass_depth}
#import bevy_npr_ssao::surface::{
    octahedral_decode, point_in_view, ViewRay, ray_in_view, texel_point, plane_terms, relative_difference,
}

struct AoSettings {
    ao_size: vec2<f32>,
    // Full-resolution pixels per AO pixel.
    ao_divisor: f32,
    radius: f32,
    intensity: f32,
    bias: f32,
    // `Ssao::thickness`, in radii.
    thickness: f32,
    blur_spatial_sigma: f32,
    depth_sigma: f32,
    normal_sigma: f32,
    // The colour full occlusion darkens towards (linear RGB).
    tint: vec4<f32>,
    // The rotation-noise tile, NOISE_TILE x NOISE_TILE (`ao/kernel.rs`), row by row.
    noise: array<vec4<f32>, #{NOISE_TEXELS}>,
    kernel: array<vec4<f32>, #{MAX_SAMPLES}>,
}

@group(0) @binding(3) var<uniform> ao: AoSettings;

// Relative error of a linearised depth: a 32-bit float depth buffer holds about 2^-17
// of a far surface's distance, so no sample may count as occluded by less.
const DEPTH_PRECISION: f32 = 1e-5;

// The noise tile's rotation vector of `pixel`.
fn noise_at(pixel: vec2<i32>) -> vec4<f32> {
    let tile = i32(#{NOISE_TILE}u);
    return ao.noise[(pixel.x % tile) + (pixel.y % tile) * tile];
}

// The G-buffer as the passes after it read it (group 1): linear depth as the bits of a
// float in x, the world normal octahedral-encoded as two 16-bit snorms in y
// (`GBUFFER_FORMAT` in `resources.rs` says why).
@group(1) @binding(0) var gbuffer: texture_2d<u32>;

// World normal in xyz (decoded), linear depth in w.
fn gbuffer_texel(pixel: vec2<i32>) -> vec4<f32> {
    let texel = textureLoad(gbuffer, pixel, 0);
    return vec4(octahedral_decode(unpack2x16snorm(texel.y)), bitcast<f32>(texel.x));
}

// Linear depth alone: what the AO and blur taps read.
fn gbuffer_depth(pixel: vec2<i32>) -> f32 {
    return bitcast<f32>(textureLoad(gbuffer, pixel, 0).x);
}

// Top-left full-resolution prepass texel of an AO-resolution pixel.
fn prepass_texel(ao_pixel: vec2<i32>) -> vec2<i32> {
    let full = vec2<i32>(view.viewport.xy) + ao_pixel * i32(ao.ao_divisor);
    return clamp(full, vec2(0), vec2<i32>(textureDimensions(prepass_depth)) - 1);
}

// The viewport point an AO pixel whose G-buffer depth is `depth` is reconstructed at
// (`texel_point`).
fn ao_pixel_centre(ao_pixel: vec2<i32>, depth: f32) -> vec2<f32> {
    return texel_point(ao_pixel, ao.ao_divisor, depth);
}

// View-space position of an AO pixel whose G-buffer depth is `depth`, at
// `ao_pixel_centre`.
fn ao_view_position(ao_pixel: vec2<i32>, depth: f32) -> vec3<f32> {
    return view_position_at(ao_pixel_centre(ao_pixel, depth), depth);
}

// View-space position of the point at linear depth `depth` seen through the viewport
// point `local` (full-resolution pixels).
fn view_position_at(local: vec2<f32>, depth: f32) -> vec3<f32> {
    return point_in_view(view.clip_from_view, view.viewport.zw, local, depth);
}

// The tangent plane through a point (view normal `normal`), as the depth at which the
// view ray through each viewport point meets it: numerator / denominator, both affine
// in the viewport point (positions along a ray are affine in depth, and at one depth
// affine in the point, for both projections), so each is kept as its value at `at`
// and its steps per pixel in x and y.
struct TangentPlane {
    at: vec2<f32>,
    numerator: vec3<f32>,
    denominator: vec3<f32>,
    // The point's linear depth.
    depth: f32,
}

fn tangent_plane(at: vec2<f32>, origin: vec3<f32>, origin_depth: f32, normal: vec3<f32>) -> TangentPlane {
    let here = plane_terms(view_ray(at), origin, normal);
    let right = plane_terms(view_ray(at + vec2(1.0, 0.0)), origin, normal);
    let down = plane_terms(view_ray(at + vec2(0.0, 1.0)), origin, normal);
    return TangentPlane(
        at,
        vec3(here.x, right.x - here.x, down.x - here.x),
        vec3(here.y, right.y - here.y, down.y - here.y),
        origin_depth,
    );
}

// The view ray through the viewport point `local`.
fn view_ray(local: vec2<f32>) -> ViewRay {
    return ray_in_view(view.clip_from_view, view.viewport.zw, local);
}

// How far, relative to its depth, the point seen through `local` at linear depth
// `depth` lies from `plane`'s surface (as `surface_difference` in `surface.wgsl`),
// from the plane's terms kept affine in the viewport point.
fn plane_difference(plane: TangentPlane, local: vec2<f32>, depth: f32) -> f32 {
    let step = local - plane.at;
    let numerator = plane.numerator.x + dot(plane.numerator.yz, step);
    let denominator = plane.denominator.x + dot(plane.denominator.yz, step);
    return relative_difference(depth, numerator / denominator, plane.depth);
}
