// The AO as the composite applies it at a full-resolution pixel: the AO texture's
// texel, or at half resolution (HALF_RESOLUTION) upsampled depth-aware. Shared by the
// composite and the debug view, so that what the debug view shows (and the tradeoff
// sweep measures) is what darkens the frame.
#define_import_path bevy_npr_ssao::ao_upsample

#import bevy_npr_ssao::prepass::{sky_depth, is_sky, linear_depth_from_device, prepass_depth}
#import bevy_npr_ssao::ao::{ao, gbuffer_depth}

@group(2) @binding(0) var ao_texture: texture_2d<f32>;

// Upsampling weights fall as 1 / (floor + relative depth difference / scale): a texel
// 0.1 % nearer or farther than this pixel weighs 1/100 of one at the same depth, 1 %
// away 1/1000; the floor keeps equal depths from dividing by zero. Sky texels weigh 0.
const DIFFERENCE_SCALE: f32 = 0.01;
const DIFFERENCE_FLOOR: f32 = 1e-3;

// `target_pixel`: the pixel of the camera's target (where the prepass is read);
// `local`: the position within the viewport.
fn applied_ao(target_pixel: vec2<i32>, local: vec2<f32>) -> f32 {
#ifdef HALF_RESOLUTION
    let depth = linear_depth_from_device(textureLoad(prepass_depth, target_pixel, 0));
    if is_sky(depth) {
        return 1.0;
    }
    // Bilinear weights over the 4 nearest AO texels, each scaled down by how far its
    // depth is from this pixel's, so AO from a surface behind does not leak across a
    // silhouette.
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
        let d = gbuffer_depth(p);
        let value = textureLoad(ao_texture, p, 0).r;
        let bilinear = select(1.0 - f.x, f.x, offset.x == 1) * select(1.0 - f.y, f.y, offset.y == 1);
        let difference = select(abs(d - depth) / max(depth, 1e-20), sky_depth(), is_sky(d));
        let weight = bilinear / (DIFFERENCE_FLOOR + difference / DIFFERENCE_SCALE);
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
