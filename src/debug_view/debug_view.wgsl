// Draws one NPR buffer instead of the scene, into the camera's output texture. On an
// sRGB target values are written as linear colour, so that the target stores exactly
// the buffer's value (AO 0.5 -> byte 128); on a float target (RAW_VALUES) they are
// written as they are, NaN included, which is what tests read back.
#import bevy_npr_ssao::prepass::{view, is_sky}

#ifdef EDGES
// Edge flags: silhouette, ridge, valley.
@group(1) @binding(0) var edges: texture_2d<f32>;
#else ifdef BEVY_SSAO
// Bevy's own SSAO result, at the viewport's resolution.
@group(1) @binding(0) var bevy_ssao: texture_2d<f32>;
#else
#import bevy_npr_ssao::ao::{ao, gbuffer_texel}
#import bevy_npr_ssao::ao_upsample::{ao_texture, applied_ao}
#endif

// A value in [0, 1] as written into the output: on an 8-bit sRGB target the hardware
// encodes what we write, so write the value's linear twin.
fn output(value: vec3<f32>) -> vec4<f32> {
#ifdef SRGB_TARGET
    let c = clamp(value, vec3(0.0), vec3(1.0));
    return vec4(select(pow((c + 0.055) / 1.055, vec3(2.4)), c / 12.92, c <= vec3(0.04045)), 1.0);
#else
    return vec4(value, 1.0);
#endif
}

@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let local = position.xy - view.viewport.xy;
#ifdef EDGES
    // Any flag above 0 (with a width falloff a flag is its pixel's width scale).
    let flagged = textureLoad(edges, vec2<i32>(floor(local)), 0).rgb > vec3(0.5 / 255.0);
    let flags = select(vec3(0.0), vec3(1.0), flagged);
    // Silhouette red, ridge green, valley blue; a silhouette hides a crease under it.
    return output(select(flags * vec3(0.0, 1.0, 1.0), vec3(1.0, 0.0, 0.0), flagged.r));
#else ifdef BEVY_SSAO
    return output(vec3(textureLoad(bevy_ssao, vec2<i32>(floor(local)), 0).r));
#else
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
#endif
}
