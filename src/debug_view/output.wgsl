// What every stage's debug-view shader shares: how a value is written into the
// camera's output. On an sRGB target values are written as linear colour, so that the
// target stores exactly the buffer's value (AO 0.5 -> byte 128); on a float target
// (RAW_VALUES) a stage writes its values as they are, NaN included, which is what
// tests read back.
#define_import_path bevy_npr_ssao::debug_view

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
