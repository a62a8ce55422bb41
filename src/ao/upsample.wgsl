// The AO as the composite applies it at a full-resolution pixel: the AO texture's
// texel, or at half resolution (HALF_RESOLUTION) upsampled depth-aware. Shared by the
// composite and the debug view, so that what the debug view shows (and the tradeoff
// sweep measures) is what darkens the frame. Toon materials upsample the same way
// (`toon.wgsl`, from the texels `composite.wgsl` packs for them).
#define_import_path bevy_npr_ssao::ao_upsample

#import bevy_npr_ssao::prepass::{
    sky_depth, is_sky, linear_depth_from_device, prepass_depth, view_normal,
}
#import bevy_npr_ssao::ao::{ao, gbuffer_texel, ao_view_position, view_ray}
#import bevy_npr_ssao::surface::{
    surface_difference, upsampling_grid, upsampling_offset, with_texel, upsampled,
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
    // The four texels' planes are tested against this one pixel's ray.
    let ray = view_ray(local);
    let last = vec2<i32>(ao.ao_size) - 1;
    var upsampling = upsampling_grid(local, ao.ao_divisor, sky_depth());
    for (var i = 0; i < 4; i++) {
        let offset = upsampling_offset(i);
        let p = clamp(upsampling.base + offset, vec2(0), last);
        let texel = gbuffer_texel(p);
        let d = texel.w;
        let difference = select(
            surface_difference(ray, depth, ao_view_position(p, d), d, view_normal(texel.xyz)),
            sky_depth(),
            is_sky(d),
        );
        upsampling = with_texel(upsampling, offset, difference, textureLoad(ao_texture, p, 0).r);
    }
    return upsampled(upsampling);
#else
    let p = clamp(vec2<i32>(floor(local)), vec2(0), vec2<i32>(ao.ao_size) - 1);
    return textureLoad(ao_texture, p, 0).r;
#endif
}
