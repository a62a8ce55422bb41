// Stage 3, horizon method (GTAO, Jimenez et al. 2016, with the visibility bitmask of
// Therrien et al. 2023): for DIRECTIONS slices through the pixel, STEPS depth reads on
// each side; each read blocks the angles of the slice between its front (the depth
// buffer) and its back, `Ssao::thickness` radii behind it along the view ray, kept as
// 32 sectors of the slice's hemisphere, and the cosine-weighted visibility of the open
// sectors is integrated in closed form. Over many slices the mean is the integral the
// ray-traced reference computes, (1/pi) * integral of V_R(w) cos(w, n) dw over the
// hemisphere; over a few it is taken relative to the same slices' unoccluded integral.
//
// What it replaced (docs in README, "Thickness"): the highest read of each side (the
// horizon) with reads in front of the pixel counted farther away (a stretch of 0.25
// along the view axis), which left bodies on a floor too light (the floor in front of
// them faded out) and, without the stretch, thin branches cast endless shadows.
#import bevy_npr_ssao::prepass::{view, is_sky, view_normal}
#import bevy_npr_ssao::ao::{
    ao, gbuffer_texel, gbuffer_depth, ao_view_position, DEPTH_PRECISION, noise_at,
}
#import bevy_render::maths::{PI, HALF_PI}
// Occluders fade out over this fraction of the radius, centred on the radius (from
// half the radius to one and a half): the reference's cut-off is hard (the mean of
// this fade is the same). A hard cut-off (each read's span clipped to the radius's
// sphere) measured worse (mean RMSE 0.085 over six scenes against 0.062), and a
// narrower fade lighter: 0.2 gave 0.062, 0.4 0.061, 0.7 0.060, 1.0 0.060, bias
// nearer 0 on five of six scenes; the wide fade stands in, in part, for occluders
// the depth buffer hides behind a body (README, "Where the reads land").
const FALLOFF_WIDTH: f32 = 1.0;
// Reads never land closer than this to the pixel, in AO pixels: the pixel's own
// depth says nothing about occlusion.
const MIN_STEP_PIXELS: f32 = 1.0;

// Equal angles a slice's hemisphere is cut into: the bits of a u32.
const SECTORS: f32 = 32.0;

// The index of the lowest set bit of `x` (not 0): the exponent of that bit alone as
// a float, which holds a power of two exactly. `firstTrailingBit` and `insertBits`
// become GLSL ES 3.1 functions, which WebGL2 lacks.
fn lowest_set_bit(x: u32) -> u32 {
    return (bitcast<u32>(f32(x & (~x + 1u))) >> 23u) - 127u;
}

// Bits `first` to `first + count - 1` set (count 0..=32 - first).
fn bit_run(first: u32, count: u32) -> u32 {
    return select(0u, (0xFFFFFFFFu >> (32u - max(count, 1u))) << first, count > 0u);
}

// The integral of cos(t - n) |sin t| from the view vector (t = 0) to `theta`: the
// unoccluded arc's closed form of the horizon method, split at the view vector.
fn arc_from_view(theta: f32, n: f32, sin_n: f32, cos_n: f32) -> f32 {
    let p = (2.0 * theta * sin_n - cos(2.0 * theta - n) + cos_n) * 0.25;
    return select(-p, p, theta >= 0.0);
}

// The sectors a read `offset` AO pixels away blocks, on the side `side` (+1 along the
// slice's direction, -1 against it); `n` is the projected normal's angle.
fn blocked_sectors(pixel: vec2<i32>, offset: vec2<f32>, origin: vec3<f32>, normal: vec3<f32>, tolerance: f32, to_eye: vec3<f32>, side: f32, n: f32) -> u32 {
    let at = vec2<f32>(pixel) + 0.5 + offset;
    if any(at < vec2(0.0)) || any(at >= ao.ao_size) {
        return 0u;
    }
    let sample_pixel = vec2<i32>(floor(at));
    let sample_depth = gbuffer_depth(sample_pixel);
    if is_sky(sample_depth) {
        return 0u;
    }
    let delta = ao_view_position(sample_pixel, sample_depth) - origin;
    let distance = length(delta);
    if !(distance > 1e-30) || dot(delta, normal) <= tolerance {
        return 0u;
    }
    let weight = clamp(0.5 + (ao.radius - distance) / (ao.radius * FALLOFF_WIDTH), 0.0, 1.0);
    let back = delta - to_eye * (ao.radius * ao.thickness);
    let front_angle = side * acos(clamp(dot(delta, to_eye) / distance, -1.0, 1.0));
    let back_angle = side * acos(clamp(dot(back, to_eye) / max(length(back), 1e-30), -1.0, 1.0));
    // Faded with distance as the horizon's reads are: the blocked span shrinks towards
    // its front.
    let far_angle = mix(front_angle, back_angle, weight);
    let start = (min(front_angle, far_angle) - n + HALF_PI) * (SECTORS / PI);
    let end = (max(front_angle, far_angle) - n + HALF_PI) * (SECTORS / PI);
    let first = u32(clamp(round(start), 0.0, SECTORS));
    let last = u32(clamp(round(end), 0.0, SECTORS));
    return bit_run(first, last - first);
}

@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let pixel = vec2<i32>(floor(position.xy));
    let centre = gbuffer_texel(pixel);
    let depth = centre.w;
    if is_sky(depth) {
        return vec4(1.0);
    }
    let normal = view_normal(centre.xyz);
    let radius = ao.radius;
    let origin = ao_view_position(pixel, depth);
    // Reads must rise this far above the tangent plane to count: the depth buffer's
    // precision, and the bias for tessellation (flat facets under smooth normals).
    // Not a lift of the origin: lifted along a normal that points down, a point just
    // above the floor would sink below it and miss the floor's occlusion.
    let tolerance = ao.bias * radius + depth * DEPTH_PRECISION;
    let p = view.clip_from_view;
    // Towards the eye: from the point for a perspective camera, +z for an orthographic
    // one (its clip w does not depend on z).
    let orthographic = p[2][3] == 0.0;
    let to_eye = select(normalize(-origin), vec3(0.0, 0.0, 1.0), orthographic);
    // The radius in AO pixels at this depth (clip w is the depth in perspective, 1 in
    // orthographic projection).
    let clip_w = p[3][3] - p[2][3] * depth;
    let radius_pixels = radius * p[1][1] * 0.5 * ao.ao_size.y / clip_w;
    if !(radius_pixels >= MIN_STEP_PIXELS) {
        return vec4(1.0);
    }

    // The noise tile turns the slices (its 16 angles span one slice's range) and,
    // through the low bits of the same index, shifts the reads along them.
    let noise = noise_at(pixel).xy;
    let turn = fract(atan2(noise.y, noise.x) / (2.0 * PI) + 1.0);
    let jitter = fract(turn * 4.0);

    var visibility = 0.0;
    // The same slices' integral with nothing occluded: with a few slices their mean
    // is not exactly 1 (a plane seen at a grazing angle came out 0.94 in places),
    // so the AO is the ratio of the two, which is 1 wherever nothing occludes.
    var unoccluded = 0.0;
    for (var slice = 0u; slice < #{DIRECTIONS}u; slice++) {
        let phi = (f32(slice) + turn) * PI / f32(#{DIRECTIONS}u);
        // Screen y points down, view y up.
        let screen_direction = vec2(cos(phi), sin(phi));
        let direction = vec3(screen_direction.x, -screen_direction.y, 0.0);
        // The slice plane holds the view vector and the direction; the normal projected
        // onto it sets the slice's hemisphere.
        let ortho_direction = direction - to_eye * dot(direction, to_eye);
        let axis = normalize(cross(ortho_direction, to_eye));
        let projected_normal = normal - axis * dot(normal, axis);
        let projected_length = length(projected_normal);
        if projected_length < 1e-6 {
            continue;
        }
        let cos_normal = clamp(dot(projected_normal, to_eye) / projected_length, -1.0, 1.0);
        let n = sign(dot(ortho_direction, projected_normal)) * acos(cos_normal);
        let sin_n = sin(n);
        var blocked = 0u;
        for (var k = 0u; k < #{STEPS}u; k++) {
            // Even spacing: with a few reads a side, quadratic spacing (denser near the
            // pixel) left the far half of the radius to one read, and a floor that a
            // body's lower half faces there was missed (mean RMSE 0.067 against 0.062).
            let s = (f32(k) + jitter) / f32(#{STEPS}u);
            let offset = screen_direction * max(s * radius_pixels, MIN_STEP_PIXELS + f32(k));
            blocked |= blocked_sectors(pixel, offset, origin, normal, tolerance, to_eye, 1.0, n);
            blocked |= blocked_sectors(pixel, -offset, origin, normal, tolerance, to_eye, -1.0, n);
        }
        // The blocked runs of sectors, each integrated in closed form.
        var occluded = 0.0;
        for (var run = 0u; run < 16u && blocked != 0u; run++) {
            let first = lowest_set_bit(blocked);
            let rest = ~(blocked >> first);
            let count = select(32u - first, lowest_set_bit(rest), rest != 0u);
            let from_angle = n - HALF_PI + f32(first) * (PI / SECTORS);
            let to_angle = n - HALF_PI + f32(first + count) * (PI / SECTORS);
            occluded += arc_from_view(to_angle, n, sin_n, cos_normal) - arc_from_view(from_angle, n, sin_n, cos_normal);
            blocked &= ~bit_run(first, count);
        }
        // The whole hemisphere's integral (arc_from_view from n - pi/2 to n + pi/2).
        let open = cos_normal + n * sin_n;
        visibility += projected_length * max(open - occluded, 0.0);
        unoccluded += projected_length * open;
    }
    let mean = clamp(select(1.0, visibility / unoccluded, unoccluded > 1e-6), 0.0, 1.0);
    // pow(0, 0) is undefined in WGSL: keep the base positive.
    return vec4(pow(max(mean, 1e-4), ao.intensity));
}
