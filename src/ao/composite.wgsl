// Stage 5 (AO part): multiply the blurred AO (towards `Ssao::tint`) into the lit
// colour. The pipeline blends colour = destination * source, so this writes straight
// onto the main texture with no copy of it. Half-resolution AO is upsampled depth-aware (`upsample.wgsl`).
#import bevy_npr_ssao::prepass::view
#import bevy_npr_ssao::ao::ao
#import bevy_npr_ssao::ao_upsample::applied_ao

@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let visibility = applied_ao(vec2<i32>(floor(position.xy)), position.xy - view.viewport.xy);
    // Darkening towards the tint: black gives the plain multiply.
    return vec4(mix(ao.tint.rgb, vec3(1.0), clamp(visibility, 0.0, 1.0)), 1.0);
}
