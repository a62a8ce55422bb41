// Stage 5 (AO part): multiply the blurred AO (towards `Ssao::tint`) into the lit
// colour. The pipeline blends colour = destination * source, so this writes straight
// onto the main texture with no copy of it. Half-resolution AO is upsampled depth-aware (`upsample.wgsl`).
#import bevy_npr_ssao::prepass::{view, outline_mark}
#import bevy_npr_ssao::ao::ao
#import bevy_npr_ssao::ao_upsample::applied_ao

// Without a blend (`apply.rs`) the same fragment writes the material AO texture that
// toon materials read (VISIBILITY_ONLY): the visibility, which they darken towards the
// tint themselves.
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
#ifdef VISIBILITY_ONLY
    return vec4(visibility);
#else
    // Darkening towards the tint: black gives the plain multiply.
    return vec4(mix(ao.tint.rgb, vec3(1.0), visibility), 1.0);
#endif
}
