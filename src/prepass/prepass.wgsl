// What every NPR pass reads of its camera (group 0, bindings 0 to 2; a stage's own
// settings sit at binding 3), and depth linearisation and view-space reconstruction.
// CPU twins live in `prepass/mod.rs`, tested there and against this file on the GPU.
#define_import_path bevy_npr_ssao::prepass

#import bevy_render::view::View
#import bevy_npr_ssao::surface::position_in_view

@group(0) @binding(0) var<uniform> view: View;
// With MSAA the prepass is multisampled; `textureLoad(t, p, 0)` then reads sample 0,
// a surface the pixel really covers (a mean of the samples across a silhouette would
// be a depth and a normal no surface has).
#ifdef MULTISAMPLED
@group(0) @binding(1) var prepass_depth: texture_depth_multisampled_2d;
@group(0) @binding(2) var prepass_normals: texture_multisampled_2d<f32>;
#else
@group(0) @binding(1) var prepass_depth: texture_depth_2d;
@group(0) @binding(2) var prepass_normals: texture_2d<f32>;
#endif

// Linear depth of pixels that hit nothing: `SKY_DEPTH` of `prepass/mod.rs`, bit for
// bit (a function, not a const: naga cannot bitcast in constant expressions; the
// shader compiler folds it).
fn sky_depth() -> f32 {
    return bitcast<f32>(#{SKY_DEPTH_BITS}u);
}

fn is_sky(linear_depth: f32) -> bool {
    return linear_depth >= sky_depth();
}

// Distance in front of the camera (-z in view space) of a device depth. Solves
// depth = (P22 z + P32) / (P23 z + P33) for z, which covers Bevy's reversed-Z infinite
// perspective (z = -near / depth) and orthographic projections alike. Depth 0 is the
// cleared far plane: the sky, never divided by. `!(d > 0)` also catches NaN.
fn linear_depth_from_device(device_depth: f32) -> f32 {
    let p = view.clip_from_view;
    let denominator = device_depth * p[2][3] - p[2][2];
    if !(device_depth > 0.0) || !(abs(denominator) >= 1e-30) {
        return sky_depth();
    }
    let depth = -(p[3][2] - device_depth * p[3][3]) / denominator;
    // `min` may return either operand for NaN: test it explicitly.
    return select(min(depth, sky_depth()), sky_depth(), depth != depth);
}

// View-space position of the point at normalised device xy with the given linear depth.
fn view_position(ndc: vec2<f32>, linear_depth: f32) -> vec3<f32> {
    return position_in_view(view.clip_from_view, ndc, linear_depth);
}

// The view-space step from the point of `pixel` (of a texture covering the viewport,
// `size` pixels) at linear depth `depth` to the point of `pixel + axis` at `other_depth`:
// `view_position` of the second minus that of the first, rearranged so that nothing a
// pixel computes is divided (only uniforms are: a division costs several multiplies,
// and the outline pass takes this step at every crease pixel).
fn view_step(pixel: vec2<f32>, axis: vec2<f32>, size: vec2<f32>, depth: f32, other_depth: f32) -> vec3<f32> {
    let p = view.clip_from_view;
    let ndc_per_pixel = vec2(2.0, -2.0) / size;
    let ndc = (pixel + 0.5) * ndc_per_pixel + vec2(-1.0, 1.0);
    let deeper = other_depth - depth;
    let other_w = p[3][3] - p[2][3] * other_depth;
    let scaled = (vec2(p[2][0], p[2][1]) - p[2][3] * ndc) * deeper + ndc_per_pixel * axis * other_w;
    return vec3(scaled * (1.0 / vec2(p[0][0], p[1][1])), -deeper);
}

// Normalised device xy of the centre of a pixel of a texture covering the viewport.
fn ndc_of_pixel(pixel: vec2<f32>, size: vec2<f32>) -> vec2<f32> {
    let uv = (pixel + 0.5) / size;
    return vec2(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0);
}

// A texel of the normal prepass (sample 0 under MSAA): the normal in rgb, the outline
// mark in alpha. A pass that needs both reads it once and decodes it twice.
fn prepass_normal_texel(texel: vec2<i32>) -> vec4<f32> {
    return textureLoad(prepass_normals, texel, 0);
}

// World-space unit normal of a normal prepass texel (encoded n * 0.5 + 0.5).
fn normal_of_texel(encoded: vec4<f32>) -> vec3<f32> {
    let n = encoded.xyz * 2.0 - 1.0;
    let len = length(n);
    return select(vec3(0.0, 0.0, 1.0), n / len, len > 1e-6);
}

// The outline mark a ToonMaterial's prepass writes into the normal texture's 2-bit
// alpha (`MaterialOutline::prepass_alpha`): 2 hidden, 1 accent, 0 drawn; every other
// material writes 1.0 (3), also drawn.
fn mark_of_texel(encoded: vec4<f32>) -> u32 {
    return u32(round(encoded.a * f32(#{MARK_LEVELS}u)));
}

// World-space unit normal from Bevy's normal prepass.
fn world_normal(texel: vec2<i32>) -> vec3<f32> {
    return normal_of_texel(prepass_normal_texel(texel));
}

// The outline mark of a pixel (`mark_of_texel`).
fn outline_mark(texel: vec2<i32>) -> u32 {
    return mark_of_texel(prepass_normal_texel(texel));
}

fn view_normal(world: vec3<f32>) -> vec3<f32> {
    let n = (view.view_from_world * vec4(world, 0.0)).xyz;
    let len = length(n);
    return select(vec3(0.0, 0.0, 1.0), n / len, len > 1e-6);
}
