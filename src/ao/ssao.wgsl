// Stage 3: hemisphere SSAO (Crytek-style, as in the paper), one fullscreen triangle.
#import bevy_npr_ssao::prepass::{view, sky_depth, is_sky, view_normal}
#import bevy_npr_ssao::ao::{
    ao, gbuffer_texel, gbuffer_depth, ao_view_position, DEPTH_PRECISION, noise_at,
}

// Smaller one-sided change of linear depth from `pixel` along `axis`; a sky
// neighbour gives no step on its side, and sky on both sides counts as no change.
fn depth_step(pixel: vec2<i32>, axis: vec2<i32>, depth: f32, size: vec2<i32>) -> f32 {
    let forward = gbuffer_depth(clamp(pixel + axis, vec2(0), size - 1));
    let backward = gbuffer_depth(clamp(pixel - axis, vec2(0), size - 1));
    let f = select(abs(forward - depth), sky_depth(), is_sky(forward));
    let b = select(abs(backward - depth), sky_depth(), is_sky(backward));
    return select(min(f, b), 0.0, is_sky(min(f, b)));
}

@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let pixel = vec2<i32>(floor(position.xy));
    let size = vec2<i32>(ao.ao_size);
    let centre = gbuffer_texel(pixel);
    let depth = centre.w;
    if is_sky(depth) {
        return vec4(1.0);
    }
    let origin = ao_view_position(pixel, depth);
    let normal = view_normal(centre.xyz);

    // Tangent frame rotated by the noise tile (Gram-Schmidt); fall back to any tangent
    // when the noise vector is parallel to the normal.
    let noise = noise_at(pixel).xyz;
    var tangent = noise - normal * dot(noise, normal);
    if dot(tangent, tangent) < 1e-8 {
        tangent = select(vec3(1.0, 0.0, 0.0), vec3(0.0, 1.0, 0.0), abs(normal.x) > 0.9);
        tangent -= normal * dot(tangent, normal);
    }
    tangent = normalize(tangent);
    let bitangent = cross(normal, tangent);

    let radius = ao.radius;
    // A sample is compared with the depth at the centre of the pixel it falls in, up
    // to half a pixel away; on surfaces seen at a grazing angle depth changes fast
    // across a pixel, so the tolerance includes the local depth change per pixel (the
    // smaller one-sided difference, so a silhouette next door does not count).
    let slope = max(depth_step(pixel, vec2(1, 0), depth, size), depth_step(pixel, vec2(0, 1), depth, size));
    // Relative to the radius, so it means the same at any scene scale; the depth term
    // covers float precision of far surfaces.
    let bias = ao.bias * radius + depth * DEPTH_PRECISION;
    var occlusion = 0.0;
    for (var i = 0u; i < #{SAMPLE_COUNT}u; i++) {
        let k = ao.kernel[i].xyz;
        let sample = origin + (tangent * k.x + bitangent * k.y + normal * k.z) * radius;
        let clip = view.clip_from_view * vec4(sample, 1.0);
        if clip.w <= 0.0 {
            continue;
        }
        let ndc = clip.xy / clip.w;
        let uv = vec2(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
        if any(uv < vec2(0.0)) || any(uv >= vec2(1.0)) {
            continue;
        }
        let sample_pixel = clamp(vec2<i32>(uv * ao.ao_size), vec2(0), size - 1);
        let scene_depth = gbuffer_depth(sample_pixel);
        if is_sky(scene_depth) {
            continue;
        }
        // Occluded when the depth buffer is in front of the sample; the paper's range
        // check, made smooth, ignores occluders much farther than the radius.
        let in_range = smoothstep(0.0, 1.0, radius / max(abs(depth - scene_depth), 1e-30));
        // Depth change per pixel grows with distance squared on a plane.
        let sample_slope = slope * (-sample.z / depth) * (-sample.z / depth);
        occlusion += select(0.0, in_range, scene_depth < -sample.z - bias - sample_slope);
    }
    let visibility = clamp(1.0 - occlusion / f32(#{SAMPLE_COUNT}u), 0.0, 1.0);
    // pow(0, 0) is undefined in WGSL: keep the base positive.
    return vec4(pow(max(visibility, 1e-4), ao.intensity));
}
