// Stage 3, horizon method (GTAO, Jimenez et al. 2016): for DIRECTIONS slices through
// the pixel, STEPS depth reads on each side find the highest occluder within the
// radius; the cosine-weighted visibility above the two horizons is integrated in
// closed form. Over many slices the mean is the integral the ray-traced reference
// computes, (1/pi) * integral of V_R(w) cos(w, n) dw over the hemisphere, for a height
// field; over a few it is taken relative to the same slices' unoccluded integral.
#import bevy_npr_ssao::prepass::{view, is_sky, view_normal}
#import bevy_npr_ssao::ao::{
    ao, gbuffer_texel, gbuffer_depth, ao_view_position, DEPTH_PRECISION, noise_at,
}
#import bevy_render::maths::{PI, HALF_PI}
// Occluders fade out over this fraction of the radius, centred on the radius: the
// reference's cut-off is hard (the mean of this fade is the same), a hard one here
// would show the step pattern of the reads as rings.
const FALLOFF_WIDTH: f32 = 0.2;
// The thickness heuristic: a read's distance along the view axis counts this many
// times over, so an occluder far in front of the pixel (a branch above the floor)
// fades out like a distant one instead of raising the horizon to its full height.
const THICKNESS_STRETCH: f32 = 0.25;
// Reads never land closer than this to the pixel, in AO pixels: the pixel's own
// depth says nothing about occlusion.
const MIN_STEP_PIXELS: f32 = 1.0;

// The cosine of the angle between the view vector and the read `offset` AO pixels
// away, faded towards `low` (the slice's tangent plane) as the read's distance nears
// the radius; `low` where the read is off screen or sky.
fn horizon_cos(pixel: vec2<i32>, offset: vec2<f32>, origin: vec3<f32>, normal: vec3<f32>, tolerance: f32, to_eye: vec3<f32>, low: f32) -> f32 {
    let at = vec2<f32>(pixel) + 0.5 + offset;
    if any(at < vec2(0.0)) || any(at >= ao.ao_size) {
        return low;
    }
    let sample_pixel = vec2<i32>(floor(at));
    let sample_depth = gbuffer_depth(sample_pixel);
    if is_sky(sample_depth) {
        return low;
    }
    let sample = ao_view_position(sample_pixel, sample_depth);
    let delta = sample - origin;
    let distance = length(delta);
    // Below the tangent plane (by the tolerance) a read cannot block the hemisphere. The slice
    // test alone would let it: a read rounded to its pixel's centre lies off the slice
    // plane, and on a surface seen at a grazing angle that puts points of the surface
    // itself above the slice's tangent line.
    if !(distance > 1e-30) || dot(delta, normal) <= tolerance {
        return low;
    }
    let along_view = dot(delta, to_eye);
    let in_front = max(along_view, 0.0);
    let stretched = length(delta + to_eye * in_front * THICKNESS_STRETCH);
    let weight = clamp(0.5 + (ao.radius - stretched) / (ao.radius * FALLOFF_WIDTH), 0.0, 1.0);
    return mix(low, along_view / distance, weight);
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
        // Horizons as cosines of their angle to the view vector, starting at the
        // slice's tangent plane (nothing occluded).
        let low = vec2(cos(n + HALF_PI), cos(n - HALF_PI));
        var horizon = low;
        for (var k = 0u; k < #{STEPS}u; k++) {
            // Quadratic spacing: denser near the pixel, where occluders matter most.
            let s = (f32(k) + jitter) / f32(#{STEPS}u);
            let offset = screen_direction * max(s * s * radius_pixels, MIN_STEP_PIXELS + f32(k));
            horizon.x = max(horizon.x, horizon_cos(pixel, offset, origin, normal, tolerance, to_eye, low.x));
            horizon.y = max(horizon.y, horizon_cos(pixel, -offset, origin, normal, tolerance, to_eye, low.y));
        }
        // Horizon angles from the view vector, clamped to the hemisphere of the
        // projected normal; side 0 is the positive direction.
        let h1 = n + clamp(acos(clamp(horizon.x, -1.0, 1.0)) - n, -HALF_PI, HALF_PI);
        let h0 = n + clamp(-acos(clamp(horizon.y, -1.0, 1.0)) - n, -HALF_PI, HALF_PI);
        let sin_n = sin(n);
        let arc0 = (cos_normal + 2.0 * h0 * sin_n - cos(2.0 * h0 - n)) * 0.25;
        let arc1 = (cos_normal + 2.0 * h1 * sin_n - cos(2.0 * h1 - n)) * 0.25;
        visibility += projected_length * (arc0 + arc1);
        // arc0 + arc1 with the horizons at n -+ pi/2.
        unoccluded += projected_length * (cos_normal + n * sin_n);
    }
    let mean = clamp(select(1.0, visibility / unoccluded, unoccluded > 1e-6), 0.0, 1.0);
    // pow(0, 0) is undefined in WGSL: keep the base positive.
    return vec4(pow(max(mean, 1e-4), ao.intensity));
}
