// Stage 4: blur of the raw AO. BOX: the paper's 4x4 mean. HORIZONTAL / VERTICAL: the two
// passes of a separable bilateral Gaussian weighted by depth and normal similarity.
#import bevy_npr_ssao::prepass::{is_sky, view_normal}
#import bevy_npr_ssao::ao::{
    ao, gbuffer_texel, gbuffer_depth, ao_view_position, ao_pixel_centre, tangent_plane,
    plane_difference,
}
#import bevy_npr_ssao::surface::surface_weight

@group(2) @binding(0) var ao_input: texture_2d<f32>;

@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let pixel = vec2<i32>(floor(position.xy));
    let last = vec2<i32>(ao.ao_size) - 1;
    let centre = gbuffer_texel(pixel);
    let depth = centre.w;
    if is_sky(depth) {
        return vec4(1.0);
    }
#ifdef BOX
    // Offsets -2..1 (for a 4x4 tile) cover exactly one noise tile. Only texels of this
    // pixel's surface count: the plain mean carried the open AO of a near surface onto
    // the one behind it beside a silhouette (a bright seam two AO pixels wide) and
    // filled the dark line along a contact.
    let plane = tangent_plane(
        ao_pixel_centre(pixel, depth),
        ao_view_position(pixel, depth),
        depth,
        view_normal(centre.xyz),
    );
    let half = i32(#{NOISE_TILE}u / 2u);
    var sum = 0.0;
    var weight_sum = 0.0;
    for (var y = -half; y < half; y++) {
        for (var x = -half; x < half; x++) {
            let p = clamp(pixel + vec2(x, y), vec2(0), last);
            let d = gbuffer_depth(p);
            if !is_sky(d) {
                let weight = surface_weight(plane_difference(plane, ao_pixel_centre(p, d), d));
                sum += weight * textureLoad(ao_input, p, 0).r;
                weight_sum += weight;
            }
        }
    }
    // The centre weighs 1 (its difference is 0), so weight_sum >= 1.
    return vec4(sum / max(weight_sum, 1.0));
#else
#ifdef HORIZONTAL
    let step = vec2(1, 0);
#else
    let step = vec2(0, 1);
#endif
    // A constant trip count (see `BlurPass` in blur.rs).
    let radius = #{BLUR_RADIUS};
    let spatial_sigma = ao.blur_spatial_sigma;
    var sum = 0.0;
    var weight_sum = 0.0;
    for (var i = -radius; i <= radius; i++) {
        let p = clamp(pixel + step * i, vec2(0), last);
        let neighbour = gbuffer_texel(p);
        let d = neighbour.w;
        if is_sky(d) {
            continue;
        }
        // Relative to the centre's depth; an orthographic surface on the near plane
        // has depth 0, so the tolerance never reaches zero.
        let depth_difference = (d - depth) / max(abs(depth) * ao.depth_sigma, 1e-20);
        let normal_difference = length(neighbour.xyz - centre.xyz) / ao.normal_sigma;
        let spatial = f32(i) / spatial_sigma;
        let weight = exp(-0.5 * (spatial * spatial + depth_difference * depth_difference
            + normal_difference * normal_difference));
        sum += weight * textureLoad(ao_input, p, 0).r;
        weight_sum += weight;
    }
    // The centre always weighs 1, so weight_sum >= 1.
    return vec4(sum / weight_sum);
#endif
}
