// The AO of the camera drawing, as a toon material reads it (`toon.wgsl`): the shared
// material AO texture's texels upsampled at the fragment (`ao/apply.rs` says when a
// camera has its toon materials apply its AO), and what the camera's mode does with it.
#define_import_path bevy_npr_ssao::toon_material_ao

#import bevy_pbr::mesh_view_bindings as view_bindings
#import bevy_npr_ssao::surface::{
    ray_in_view, point_in_view, texel_point, surface_difference, upsampling_grid,
    upsampling_offset, with_texel, upsampled, unpacked_normal, unpacked_ao,
}

// The AO texels of the camera drawing, with their depths and normals, for toon
// materials that apply its AO themselves (`ao/apply.rs`, `MATERIAL_AO_FORMAT` in
// `material_ao.rs`); no occlusion where the camera's composite multiplies it after the
// main pass, or it has none.
@group(#{MATERIAL_BIND_GROUP}) @binding(103) var material_ao: texture_2d<u32>;
// How that camera's toon materials apply it: rgb its tint, alpha its mode and its AO's
// resolution (`MaterialAoMode::texel` in `material_ao.rs`).
@group(#{MATERIAL_BIND_GROUP}) @binding(104) var material_ao_use: texture_2d<f32>;

// The camera's AO at a fragment (`position`: its pixel centre; `depth`: its linear
// depth), upsampled from the AO texels, `divisor` pixels apart, with the composite's
// weights (`upsample.wgsl`), except that the pixel's depth is the fragment's own
// (under MSAA each surface along an edge takes the AO of its own texels), the texels'
// normals are 12-bit (the composite's 16) and their AO 8-bit even where the view's AO
// is in floats (`AoFloatPrecision`). Not read (TOON_WITHOUT_AO) by blended meshes,
// which draw after the AO and over what the AO texture describes.
fn read_material_ao(position: vec2<f32>, depth: f32, divisor: f32) -> f32 {
    let camera = view_bindings::view.clip_from_view;
    let size = view_bindings::view.viewport.zw;
    let local = position - view_bindings::view.viewport.xy;
    let ray = ray_in_view(camera, size, local);
    // Clamped to the camera's AO: the texture may be larger. A texture cleared to no
    // occlusion reads 1 wherever the clamp lands.
    let last = min(vec2<i32>(ceil(size / divisor)), vec2<i32>(textureDimensions(material_ao))) - 1;
    let sky = bitcast<f32>(#{SKY_DEPTH_BITS}u);
    var upsampling = upsampling_grid(local, divisor, sky);
    for (var i = 0; i < 4; i++) {
        let offset = upsampling_offset(i);
        let p = clamp(upsampling.base + offset, vec2(0), last);
        let texel = textureLoad(material_ao, p, 0).xy;
        let d = bitcast<f32>(texel.x);
        let normal = unpacked_normal(texel.y);
        let origin = point_in_view(camera, size, texel_point(p, divisor, d), d);
        let difference = select(surface_difference(ray, depth, origin, d, normal), sky, d >= sky);
        upsampling = with_texel(upsampling, offset, difference, unpacked_ao(texel.y));
    }
    return upsampled(upsampling);
}

// What the AO does to a fragment, as its camera's mode says: one of the three, the
// others left at "no occlusion" (chosen by select: no branch, uniform control flow for
// the derivative of the occlusion).
struct MaterialAoEffect {
    // The darkening (towards the tint) of the whole colour: AoApply::Multiply.
    colour: vec3<f32>,
    // What the lights and the ambient see: AoApply::AmbientOnly, AoApply::BandShift.
    occlusion: Occlusion,
}

fn material_ao_effect(position: vec2<f32>, depth: f32) -> MaterialAoEffect {
    let use_texel = textureLoad(material_ao_use, vec2(0), 0);
    let code = round(use_texel.a * 5.0);
    let mode = code % 3.0;
    let visibility = clamp(read_material_ao(position, depth, 1.0 + floor(code / 3.0)), 0.0, 1.0);
    let darkening = mix(use_texel.rgb, vec3(1.0), visibility);
    let band_occlusion = select(0.0, 1.0 - visibility, mode == 2.0);
    return MaterialAoEffect(
        select(vec3(1.0), darkening, mode == 0.0),
        Occlusion(select(vec3(1.0), darkening, mode == 1.0), band_occlusion, fwidth(band_occlusion)),
    );
}

// How the AO meets a pixel's light: `ambient` darkens the ambient where direct light
// does not reach and the lowest band that shadowed pixels keep, `occlusion` in [0, 1]
// lowers bands by round(occlusion * bands), `occlusion_change` is its change per pixel (fwidth, taken
// in uniform control flow) over which that step is smoothed.
struct Occlusion {
    ambient: vec3<f32>,
    occlusion: f32,
    occlusion_change: f32,
}
