// The AO chain's debug views: linear depth and normals of the G-buffer, the raw AO,
// and the AO the composite applies (upsampled as it does).
#import bevy_npr_ssao::prepass::{view, is_sky}
#import bevy_npr_ssao::ao::{ao, gbuffer_texel}
#import bevy_npr_ssao::ao_upsample::{ao_texture, applied_ao}
#import bevy_npr_ssao::debug_view::output

@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let local = position.xy - view.viewport.xy;
    let pixel = clamp(vec2<i32>(floor(local / ao.ao_divisor)), vec2(0), vec2<i32>(ao.ao_size) - 1);
    let texel = gbuffer_texel(pixel);
    let depth = texel.w;
#ifdef DEPTH
#ifdef RAW_VALUES
    return vec4(depth, depth, depth, 1.0);
#else
    // Distance mapped to (0, 1]: 1 at the camera, 0.5 at 16 AO radii; the sky is black.
    return output(vec3(select(1.0 / (1.0 + depth / (16.0 * ao.radius)), 0.0, is_sky(depth))));
#endif
#else ifdef NORMALS
#ifdef RAW_VALUES
    return vec4(texel.xyz, 1.0);
#else
    return output(select(texel.xyz * 0.5 + 0.5, vec3(0.0), is_sky(depth)));
#endif
#else ifdef APPLIED_AO
    // What the composite multiplies in, upsampled as it does.
    return output(vec3(applied_ao(vec2<i32>(floor(position.xy)), local)));
#else
    return output(vec3(textureLoad(ao_texture, pixel, 0).r));
#endif
}
