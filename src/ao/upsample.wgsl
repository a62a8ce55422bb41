// The AO as the composite applies it at a full-resolution pixel: the AO texture's
// texel, or at half resolution (HALF_RESOLUTION) upsampled depth-aware. Shared by the
// composite and the debug view, so that what the debug view shows (and the tradeoff
// sweep measures) is what darkens the frame.
#define_import_path bevy_npr_ssao::ao_upsample

#import bevy_npr_ssao::prepass::{
    sky_depth, is_sky, linear_depth_from_device, prepass_depth, view_normal,
}
#import bevy_npr_ssao::ao::{
    ao, gbuffer_texel, ao_view_position, view_ray, surface_difference, surface_weight,
}

@group(2) @binding(0) var ao_texture: texture_2d<f32>;


// `target_pixel`: the pixel of the camera's target (where the prepass is read);
// `local`: the position within the viewport.
fn applied_ao(target_pixel: vec2<i32>, local: vec2<f32>) -> f32 {
#ifdef HALF_RESOLUTION
    let depth = linear_depth_from_device(textureLoad(prepass_depth, target_pixel, 0));
    if is_sky(depth) {
        return 1.0;
    }
    // Bilinear weights over the 4 nearest AO texels, each scaled by whether this pixel
    // lies on the texel's surface (its tangent plane, `surface_difference`), so AO from
    // a surface behind does not leak across a silhouette, while a floor seen at a low
    // angle, whose texels differ in depth, still interpolates smoothly.
    // The four texels' planes are tested against this one pixel's ray.
    let ray = view_ray(local);
    let last = vec2<i32>(ao.ao_size) - 1;
    let coordinate = local / ao.ao_divisor - 0.5;
    let base = vec2<i32>(floor(coordinate));
    let f = coordinate - floor(coordinate);
    var sum = 0.0;
    var weight_sum = 0.0;
    var nearest_ao = 1.0;
    var nearest_difference = sky_depth();
    for (var i = 0; i < 4; i++) {
        let offset = vec2(i & 1, i >> 1u);
        let p = clamp(base + offset, vec2(0), last);
        let texel = gbuffer_texel(p);
        let d = texel.w;
        let value = textureLoad(ao_texture, p, 0).r;
        let bilinear = select(1.0 - f.x, f.x, offset.x == 1) * select(1.0 - f.y, f.y, offset.y == 1);
        let difference = select(
            surface_difference(ray, depth, ao_view_position(p, d), d, view_normal(texel.xyz)),
            sky_depth(),
            is_sky(d),
        );
        let weight = bilinear * surface_weight(difference);
        sum += weight * value;
        weight_sum += weight;
        if difference < nearest_difference {
            nearest_difference = difference;
            nearest_ao = value;
        }
    }
    return select(nearest_ao, sum / weight_sum, weight_sum > 1e-6);
#else
    let p = clamp(vec2<i32>(floor(local)), vec2(0), vec2<i32>(ao.ao_size) - 1);
    return textureLoad(ao_texture, p, 0).r;
#endif
}
