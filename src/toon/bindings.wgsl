// The material's ToonShading settings, read by the main pass (toon.wgsl) and the
// prepass (prepass.wgsl); mirrors `ToonShadingUniform` in `mod.rs`.
#define_import_path bevy_npr_ssao::toon_bindings

struct ToonShading {
    shadow_color: vec4<f32>,
    specular_color: vec4<f32>,
    rim_color: vec4<f32>,
    bands: u32,
    texture_levels: u32,
    band_smoothness: f32,
    specular_size: f32,
    rim_width: f32,
    // BANDING_PER_LIGHT or BANDING_SUMMED (`settings.rs`; TOON_BANDING_SUMMED in toon.wgsl).
    banding: u32,
    // Texels in the ramp's row; 0: uniform bands.
    ramp_width: u32,
    // What the normal prepass writes in its alpha for the outlines (`MaterialOutline`).
    outline_mark: f32,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(100) var<uniform> toon: ToonShading;
