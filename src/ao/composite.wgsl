// Stage 5 (AO part): multiply the blurred AO (towards `Ssao::tint`) into the lit
// colour. The pipeline blends colour = destination * source, so this writes straight
// onto the main texture with no copy of it. Half-resolution AO is upsampled depth-aware (`upsample.wgsl`).
#import bevy_npr_ssao::prepass::{view, outline_mark, view_normal}
#import bevy_npr_ssao::ao::{ao, gbuffer_texel}
#import bevy_npr_ssao::ao_upsample::{applied_ao, ao_texture}
#import bevy_npr_ssao::surface::{pack_normal_and_ao, octahedral_encode}

#ifdef MATERIAL_TEXELS
// Without a blend, at the AO's resolution (`apply.rs`), the same pipeline writes the
// material AO texture that toon materials read: each AO texel with its G-buffer depth
// and its normal in view space, from which they upsample it themselves (`toon.wgsl`)
// and darken towards the tint.
@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<u32> {
    let pixel = vec2<i32>(floor(position.xy));
    let surface = gbuffer_texel(pixel);
    let normal = octahedral_encode(view_normal(surface.xyz));
    let packed = pack_normal_and_ao(normal, textureLoad(ao_texture, pixel, 0).r);
    return vec4(bitcast<u32>(surface.w), packed, 0u, 0u);
}
#else
@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let pixel = vec2<i32>(floor(position.xy));
#ifdef SKIP_TOON_MATERIALS
    // Toon materials (their prepass writes another mark than the rest) applied it
    // themselves. With MSAA the mark is sample 0's: at the edge between a toon and
    // another surface, the samples of the other kind take that pixel's choice.
    if outline_mark(pixel) != #{OTHER_MATERIALS_MARK}u {
        return vec4(1.0);
    }
#endif
    let visibility = clamp(applied_ao(pixel, position.xy - view.viewport.xy), 0.0, 1.0);
    // Darkening towards the tint: black gives the plain multiply.
    return vec4(mix(ao.tint.rgb, vec3(1.0), visibility), 1.0);
}
#endif
