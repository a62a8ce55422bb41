// Surfaces as the AO's depth-aware filters see them, with the camera passed in rather
// than bound: the NPR passes (whose view binding is `prepass.wgsl`'s) and toon
// materials (whose view is Bevy's mesh view binding) share these, so that a toon
// material upsamples the AO exactly as the composite does.
#define_import_path bevy_npr_ssao::surface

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

// View-space position of the point at normalised device xy with the given linear
// depth, for a camera whose projection is `clip_from_view`.
// (Times the reciprocals of the projection's scales rather than divided by them: a
// shader that calls this several times computes them once.)
fn position_in_view(clip_from_view: mat4x4<f32>, ndc: vec2<f32>, linear_depth: f32) -> vec3<f32> {
    let p = clip_from_view;
    let z = -linear_depth;
    let w = p[2][3] * z + p[3][3];
    let x = (ndc.x * w - p[2][0] * z - p[3][0]) * (1.0 / p[0][0]);
    let y = (ndc.y * w - p[2][1] * z - p[3][1]) * (1.0 / p[1][1]);
    return vec3(x, y, z);
}

// View-space position of the point at linear depth `depth` seen through the viewport
// point `local` (full-resolution pixels of a viewport `viewport_size` pixels large).
fn point_in_view(clip_from_view: mat4x4<f32>, viewport_size: vec2<f32>, local: vec2<f32>, depth: f32) -> vec3<f32> {
    let full = local / viewport_size;
    return position_in_view(clip_from_view, vec2(full.x * 2.0 - 1.0, 1.0 - full.y * 2.0), depth);
}

// The view ray through a viewport point: its point at depth `d` is
// `near + along * d`.
struct ViewRay {
    near: vec3<f32>,
    along: vec3<f32>,
}

// The view ray through the viewport point `local` (as `point_in_view`).
fn ray_in_view(clip_from_view: mat4x4<f32>, viewport_size: vec2<f32>, local: vec2<f32>) -> ViewRay {
    let near = point_in_view(clip_from_view, viewport_size, local, 0.0);
    return ViewRay(near, point_in_view(clip_from_view, viewport_size, local, 1.0) - near);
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
// `depth` is reconstructed at, with `divisor` full-resolution pixels per AO pixel: the
// centre of the prepass texel that depth came from (`depth_subpixel`), not the AO
// pixel's centre. At half resolution the two are up to a full-resolution pixel apart,
// and on a floor seen at a grazing angle that much of a shift lifts the point off the
// plane its neighbours lie on (self-occlusion).
fn texel_point(ao_pixel: vec2<i32>, divisor: f32, depth: f32) -> vec2<f32> {
    return vec2<f32>(ao_pixel * i32(divisor) + depth_subpixel(depth)) + 0.5;
}

// The depth at which `ray` meets the plane through `origin` with normal `normal`, as
// (numerator, denominator).
fn plane_terms(ray: ViewRay, origin: vec3<f32>, normal: vec3<f32>) -> vec2<f32> {
    return vec2(dot(normal, origin - ray.near), dot(normal, ray.along));
}

// How far, relative to its depth, the point at linear depth `depth` on `ray` lies from
// the surface through `origin` (linear depth `origin_depth`, view normal `normal`):
// the distance along its view ray from that tangent plane, or the plain depth
// difference from the plane's point where that is smaller (a surface seen edge-on,
// whose plane runs along the ray). A plain depth difference alone calls two texels of
// one floor seen at a low angle two surfaces: that showed as stair steps along the
// edge of a contact shadow at half resolution.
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

// Two depths this far apart, relative to the depth, are two surfaces to the blur and
// the upsampling (`surface_weight`): 0.5 %, about 1 cm at 2 m.
const SURFACE_TOLERANCE: f32 = 0.005;

// The weight of a texel `difference` (from `surface_difference`) away from the surface
// a pixel lies on: 1 on it, 0.37 at SURFACE_TOLERANCE, 1e-4 at three times it.
fn surface_weight(difference: f32) -> f32 {
    let x = difference / SURFACE_TOLERANCE;
    return exp(-x * x);
}

// The depth-aware upsampling of the AO to a full-resolution pixel: bilinear weights
// over the 4 nearest AO texels, each scaled by whether the pixel lies on the texel's
// surface (`surface_difference`), so AO from a surface behind does not leak across a
// silhouette, while a floor seen at a low angle, whose texels differ in depth, still
// interpolates smoothly. Where no texel lies on the pixel's surface, the nearest one's
// AO. A caller walks the texels of `upsampling_grid` (offsets `upsampling_offset(i)`,
// i from 0 to 3) and adds each with `with_texel`.
struct Upsampling {
    // The first AO texel of the 2x2 and the pixel's place between them.
    base: vec2<i32>,
    fraction: vec2<f32>,
    sum: f32,
    weight_sum: f32,
    nearest_ao: f32,
    nearest_difference: f32,
}

// The upsampling of the viewport point `local`, `divisor` full-resolution pixels per AO
// texel, no texel added yet. At full resolution (divisor 1) a pixel centre falls on
// its own texel, which alone has weight. `no_surface` is the difference the caller
// gives a texel of the sky: no texel that far is the nearest (no occlusion is).
fn upsampling_grid(local: vec2<f32>, divisor: f32, no_surface: f32) -> Upsampling {
    let coordinate = local / divisor - 0.5;
    let base = floor(coordinate);
    return Upsampling(vec2<i32>(base), coordinate - base, 0.0, 0.0, 1.0, no_surface);
}

// The `i`-th texel's offset from the grid's base.
fn upsampling_offset(i: i32) -> vec2<i32> {
    return vec2(i & 1, i >> 1u);
}

// `upsampling` with the texel at `offset` added: its AO `value` and its
// `surface_difference` from the pixel (the grid's `no_surface` for a texel of the sky).
fn with_texel(upsampling: Upsampling, offset: vec2<i32>, difference: f32, value: f32) -> Upsampling {
    var u = upsampling;
    let f = u.fraction;
    let bilinear = select(1.0 - f.x, f.x, offset.x == 1) * select(1.0 - f.y, f.y, offset.y == 1);
    let weight = bilinear * surface_weight(difference);
    u.sum += weight * value;
    u.weight_sum += weight;
    let nearer = difference < u.nearest_difference;
    u.nearest_difference = select(u.nearest_difference, difference, nearer);
    u.nearest_ao = select(u.nearest_ao, value, nearer);
    return u;
}

// The upsampled AO.
fn upsampled(upsampling: Upsampling) -> f32 {
    let u = upsampling;
    return select(u.nearest_ao, u.sum / u.weight_sum, u.weight_sum > 1e-6);
}

// A texel of the material AO texture (`material_ao.rs`): the G-buffer's linear depth
// bits in x (with `depth_subpixel`), and in y the AO in the 8 lowest bits over the
// view-space normal (what the upsampling tests planes with, so that a toon fragment
// need not turn four normals into view space) as two 12-bit octahedral numbers
// (about 0.05 degrees lost, far below what SURFACE_TOLERANCE tells apart). 255 in y
// and 0 in x, the texture's "no occlusion", read 1 wherever a pixel lies.
fn pack_normal_and_ao(octahedral: vec2<f32>, ao: f32) -> u32 {
    let e = vec2<u32>(round(clamp(octahedral * 0.5 + 0.5, vec2(0.0), vec2(1.0)) * 4095.0));
    return u32(round(clamp(ao, 0.0, 1.0) * 255.0)) | (e.x << 8u) | (e.y << 20u);
}

// The normal of `pack_normal_and_ao`.
fn unpacked_normal(packed: u32) -> vec3<f32> {
    let e = vec2(f32((packed >> 8u) & 4095u), f32(packed >> 20u)) / 4095.0;
    return octahedral_decode(e * 2.0 - 1.0);
}

// The AO of `pack_normal_and_ao`.
fn unpacked_ao(packed: u32) -> f32 {
    return f32(packed & 255u) / 255.0;
}
