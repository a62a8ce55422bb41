// Draws one NPR buffer instead of the scene. Values are written as linear colour so
// that an sRGB target stores exactly the buffer's value (AO 0.5 -> byte 128), which is
// what tests read back.
#import bevy_npr_ssao::common::{view, settings, is_sky}

#ifdef EDGES
// Edge flags: silhouette, ridge, valley.
@group(1) @binding(0) var edges: texture_2d<f32>;
#else ifdef BEVY_SSAO
// Bevy's own SSAO result, at the viewport's resolution.
@group(1) @binding(0) var bevy_ssao: texture_2d<f32>;
#else
// World normal in xyz, linear depth in w.
@group(1) @binding(0) var gbuffer: texture_2d<f32>;
@group(2) @binding(0) var ao: texture_2d<f32>;
#endif

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    return select(pow((c + 0.055) / 1.055, vec3(2.4)), c / 12.92, c <= vec3(0.04045));
}

@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let local = position.xy - view.viewport.xy;
#ifdef EDGES
    let flags = textureLoad(edges, vec2<i32>(floor(local)), 0).rgb;
    // Silhouette red, ridge green, valley blue; a silhouette hides a crease under it.
    let value = select(flags * vec3(0.0, 1.0, 1.0), vec3(1.0, 0.0, 0.0), flags.r > 0.5);
    return vec4(srgb_to_linear(value), 1.0);
#else ifdef BEVY_SSAO
    let value = clamp(textureLoad(bevy_ssao, vec2<i32>(floor(local)), 0).r, 0.0, 1.0);
    return vec4(srgb_to_linear(vec3(value)), 1.0);
#else
    let pixel = clamp(vec2<i32>(floor(local / settings.ao_divisor)), vec2(0), vec2<i32>(settings.ao_size) - 1);
    let texel = textureLoad(gbuffer, pixel, 0);
    let depth = texel.w;
#ifdef DEPTH
    // Distance mapped to (0, 1]: 1 at the camera, 0.5 at 16 AO radii; the sky is black.
    let value = vec3(select(1.0 / (1.0 + depth / (16.0 * settings.radius)), 0.0, is_sky(depth)));
#else ifdef NORMALS
    let value = select(texel.xyz * 0.5 + 0.5, vec3(0.0), is_sky(depth));
#else
    let value = vec3(textureLoad(ao, pixel, 0).r);
#endif
    return vec4(srgb_to_linear(clamp(value, vec3(0.0), vec3(1.0))), 1.0);
#endif
}
