// The AO chain's per-view settings (group 0, binding 3 of every AO pass); mirrors
// `AoSettingsUniform` in `resources.rs`.
#define_import_path bevy_npr_ssao::ao

#import bevy_npr_ssao::prepass::{view, prepass_depth, view_position}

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

// A unit vector as a point of the octahedron |x| + |y| + |z| = 1 unfolded onto
// [-1, 1]^2 (the lower half folded over the diagonals): two numbers, and with 16 bits
// each the worst angle lost is about 0.003 degrees.
fn octahedral_encode(n: vec3<f32>) -> vec2<f32> {
    let e = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    let folded = (1.0 - abs(e.yx)) * select(vec2(-1.0), vec2(1.0), e >= vec2(0.0));
    return select(e, folded, n.z < 0.0);
}

// Inverse of `octahedral_encode`: a unit vector from a point of the
// octahedron unfolded onto [-1, 1]^2.
fn octahedral_decode(e: vec2<f32>) -> vec3<f32> {
    var n = vec3(e, 1.0 - abs(e.x) - abs(e.y));
    let fold = max(-n.z, 0.0);
    n.x += select(fold, -fold, n.x >= 0.0);
    n.y += select(fold, -fold, n.y >= 0.0);
    return normalize(n);
}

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

// Which of its prepass texels an AO pixel's G-buffer depth came from (`gbuffer.wgsl`
// picks one of the 2x2 at half resolution), kept in the depth's two lowest mantissa
// bits as x + 2y: they change the depth by 2^-22 of itself, far below
// DEPTH_PRECISION. Always 0 at full resolution.
fn depth_subpixel(depth: f32) -> vec2<i32> {
    let index = bitcast<u32>(depth) & 3u;
    return vec2(i32(index & 1u), i32(index >> 1u));
}

// `depth` with `depth_subpixel` set to `subpixel`.
fn with_subpixel(depth: f32, subpixel: vec2<i32>) -> f32 {
    return bitcast<f32>((bitcast<u32>(depth) & ~3u) | u32(subpixel.x + 2 * subpixel.y));
}

// The viewport point (full-resolution pixels) an AO pixel whose G-buffer depth is
// `depth` is reconstructed at: the centre of the prepass texel that depth came from
// (`depth_subpixel`), not the AO pixel's centre. At half resolution the two are up to
// a full-resolution pixel apart, and on a floor seen at a grazing angle that much of a
// shift lifts the point off the plane its neighbours lie on (self-occlusion).
fn ao_pixel_centre(ao_pixel: vec2<i32>, depth: f32) -> vec2<f32> {
    return vec2<f32>(ao_pixel * i32(ao.ao_divisor) + depth_subpixel(depth)) + 0.5;
}

// View-space position of an AO pixel whose G-buffer depth is `depth`, at
// `ao_pixel_centre`.
fn ao_view_position(ao_pixel: vec2<i32>, depth: f32) -> vec3<f32> {
    return view_position_at(ao_pixel_centre(ao_pixel, depth), depth);
}

// View-space position of the point at linear depth `depth` seen through the viewport
// point `local` (full-resolution pixels).
fn view_position_at(local: vec2<f32>, depth: f32) -> vec3<f32> {
    let full = local / view.viewport.zw;
    return view_position(vec2(full.x * 2.0 - 1.0, 1.0 - full.y * 2.0), depth);
}

// Two depths this far apart, relative to the depth, are two surfaces to the blur and
// the upsampling (`surface_weight`): 0.5 %, about 1 cm at 2 m.
const SURFACE_TOLERANCE: f32 = 0.005;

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

// The view ray through a viewport point: its point at depth `d` is
// `near + along * d`.
struct ViewRay {
    near: vec3<f32>,
    along: vec3<f32>,
}

fn view_ray(local: vec2<f32>) -> ViewRay {
    let near = view_position_at(local, 0.0);
    return ViewRay(near, view_position_at(local, 1.0) - near);
}

// The depth at which `ray` meets the plane through `origin` with normal `normal`, as
// (numerator, denominator).
fn plane_terms(ray: ViewRay, origin: vec3<f32>, normal: vec3<f32>) -> vec2<f32> {
    return vec2(dot(normal, origin - ray.near), dot(normal, ray.along));
}

// How far, relative to its depth, the point seen through `local` at linear depth
// `depth` lies from `plane`'s surface: the distance along its view ray from the
// tangent plane, or the plain depth difference from the plane's point where that is
// smaller (a surface seen edge-on, whose plane runs along the ray). A plain depth
// difference alone calls two texels of one floor seen at a low angle two surfaces:
// that showed as stair steps along the edge of a contact shadow at half resolution.
fn plane_difference(plane: TangentPlane, local: vec2<f32>, depth: f32) -> f32 {
    let step = local - plane.at;
    let numerator = plane.numerator.x + dot(plane.numerator.yz, step);
    let denominator = plane.denominator.x + dot(plane.denominator.yz, step);
    return relative_difference(depth, numerator / denominator, plane.depth);
}

// `plane_difference` from the tangent plane through `origin` (linear depth
// `origin_depth`, view normal `normal`), for the point at `depth` on `ray`: several
// planes tested against one pixel share its ray.
fn surface_difference(ray: ViewRay, depth: f32, origin: vec3<f32>, origin_depth: f32, normal: vec3<f32>) -> f32 {
    let terms = plane_terms(ray, origin, normal);
    return relative_difference(depth, terms.x / terms.y, origin_depth);
}

// The smaller of |depth - plane_depth| and |depth - origin_depth|, relative to depth.
fn relative_difference(depth: f32, plane_depth: f32, origin_depth: f32) -> f32 {
    let scale = 1.0 / max(depth, 1e-20);
    let plain = abs(depth - origin_depth) * scale;
    let difference = abs(depth - plane_depth) * scale;
    // A ray parallel to the plane gives infinity or NaN: `min` may return either
    // operand for NaN, so test it.
    return select(plain, min(plain, difference), difference == difference);
}

// The weight of a texel `difference` (from `surface_difference`) away from the surface
// a pixel lies on: 1 on it, 0.37 at SURFACE_TOLERANCE, 1e-4 at three times it.
fn surface_weight(difference: f32) -> f32 {
    let x = difference / SURFACE_TOLERANCE;
    return exp(-x * x);
}
