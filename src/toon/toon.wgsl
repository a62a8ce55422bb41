// Stage 5: toon lighting over Bevy's StandardMaterial inputs. Every light's diffuse
// term N.L (or with Summed banding, the lights' sum) is quantised into bands or a
// ramp's texels (anti-aliased with fwidth), received shadows drop it to the lowest lit
// band, and the base colour can be quantised on L* (hue kept). Where the camera has
// its toon materials apply its AO (`ao/apply.rs`), the AO darkens the ambient and the
// lowest band, lowers bands, or multiplies the colour as the composite would.
#import bevy_pbr::{
    pbr_fragment::pbr_input_from_standard_material,
    pbr_functions::alpha_discard,
    mesh_view_bindings as view_bindings,
    mesh_view_types,
    clustered_forward as clustering,
    shadows,
    lighting,
    mesh_types::MESH_FLAGS_SHADOW_RECEIVER_BIT,
    pbr_types::{PbrInput, STANDARD_MATERIAL_FLAGS_UNLIT_BIT},
}
#ifdef TOON_SCENE_AMBIENT
#import bevy_pbr::{
    environment_map,
    irradiance_volume,
    lighting::LayerLightingInput,
}
#endif
#import bevy_npr_ssao::lab::quantize_linear
#ifdef TOON_HARD_SHADOWS
#import bevy_npr_ssao::toon_hard_shadows
#endif
#import bevy_render::maths::PI
#import bevy_npr_ssao::toon_bindings::toon
#import bevy_npr_ssao::toon_material_ao::{Occlusion, MaterialAoEffect, material_ao_effect}

#ifdef PREPASS_PIPELINE
#import bevy_pbr::{
    prepass_io::{VertexOutput, FragmentOutput},
    pbr_deferred_functions::deferred_output,
}
#else
#import bevy_pbr::{
    forward_io::{VertexOutput, FragmentOutput},
    pbr_functions::main_pass_post_lighting_processing,
}
#endif


// Per-light ToonLight settings (banded, bands or 0, shadow strength, 0): directional
// lights first, by index, then clustered lights by id; mirrors `ToonLightSlots` in
// `light.rs`, whose sizes arrive as shader defs.
struct ToonLights {
    slots: array<vec4<f32>, #{TOON_LIGHT_SLOTS}>,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(101) var<uniform> toon_lights: ToonLights;
// The ramp replacing uniform bands (a 1x1 fallback when `ramp_width` is 0).
@group(#{MATERIAL_BIND_GROUP}) @binding(102) var ramp: texture_2d<f32>;

// Whole bands (of `n`) that occlusion lowers a pixel by, the step from one count to the
// next anti-aliased like band edges.
fn lowered_bands(n: f32, occlusion: Occlusion) -> f32 {
    let width = clamp(occlusion.occlusion_change * n * toon.band_smoothness, 1e-4, 1.0);
    // round(occlusion * n), the step centred on each half: no occlusion lowers nothing.
    return stepped_floor(occlusion.occlusion * n + 0.5 - 0.5 * width, width);
}

// floor(x), stepping up to the next whole number over the last `width` (in (0, 1])
// before it: the anti-aliased step of bands, ramp texels and lowered bands.
fn stepped_floor(x: f32, width: f32) -> f32 {
    let whole = floor(x);
    return whole + smoothstep(1.0 - width, 1.0, x - whole);
}

// Bevy's MAX_DIRECTIONAL_LIGHTS.
const DIRECTIONAL_SLOTS: u32 = #{TOON_DIRECTIONAL_SLOTS}u;

// Lights past the table take ToonLight's defaults: banded, the material's band count,
// full shadows.
fn light_settings(slot: u32) -> vec4<f32> {
    if slot < #{TOON_LIGHT_SLOTS}u {
        return toon_lights.slots[slot];
    }
    return vec4(1.0, 0.0, 1.0, 0.0);
}


// CPU twins of `band_level`, `stepped_floor` and `lowered_bands`: `bands.rs`.
// N.L in [-1, 1] to a banded level in {0, 1/n, ..., 1}: unlit below 0, then n equal
// bands. Edges are smoothed over `band_smoothness` pixels using screen derivatives, so
// they are neither jagged nor blurry at any distance. `normal_change` is
// |fwidth(N)|, which bounds the change of N.L per pixel for any light: derivatives
// must be taken in uniform control flow, outside the per-light loops.
fn band_level(n_dot_l: f32, n: f32, normal_change: f32) -> f32 {
    let scaled = clamp(n_dot_l, 0.0, 1.0) * n;
    let width = clamp(normal_change * n * toon.band_smoothness, 1e-4, 1.0);
    // Ramp up to the next band over the last `width` of each band.
    let stepped = stepped_floor(scaled, width);
    let terminator = smoothstep(0.0, width, scaled);
    return min(stepped + 1.0, n) / n * terminator;
}

// The ramp's colour for a diffuse term `u` in [0, 1]: texel floor(u * width) of the
// middle row, each texel a band, edges blended into the next texel over the same width
// as bands' edges.
fn ramp_colour(u: f32, normal_change: f32) -> vec3<f32> {
    let w = f32(toon.ramp_width);
    let scaled = clamp(u, 0.0, 1.0) * w;
    let width = clamp(normal_change * w * toon.band_smoothness, 1e-4, 1.0);
    let texel = min(floor(scaled), w - 1.0);
    let blend = stepped_floor(scaled, width) - floor(scaled);
    return mix(ramp_texel(texel), ramp_texel(min(texel + 1.0, w - 1.0)), blend);
}

// Texel `index` of the ramp's middle row.
fn ramp_texel(index: f32) -> vec3<f32> {
    let row = i32(textureDimensions(ramp).y / 2u);
    return textureLoad(ramp, vec2(i32(index), row), 0).rgb;
}

// How much of a light a received shadow `raw_shadow` lets through, with the light's
// ToonLight `settings` (shadow strength in z).
fn light_shadow(raw_shadow: f32, settings: vec4<f32>) -> f32 {
    return mix(1.0, raw_shadow, settings.z);
}

// One light's diffuse level (a colour with a ramp): banded alone, with its ToonLight
// `settings` (`shadow`: what `light_shadow` lets through); received shadows drop it to
// the lowest lit band (the ramp's first texel), which the AO darkens; occlusion lowers
// it by whole bands (texels).
fn light_level(
    n_dot_l: f32, shadow: f32, normal_change: f32, settings: vec4<f32>, occlusion: Occlusion,
) -> vec3<f32> {
    if settings.x < 0.5 {
        // This light adds smoothly.
        return vec3(saturate(n_dot_l) * shadow);
    }
    if toon.ramp_width > 0u {
        let w = f32(toon.ramp_width);
        let lowered = lowered_bands(w, occlusion) / w;
        // Shadowed: the ramp's first texel (what `ramp_colour(0.0)` reads, in one read).
        return mix(ramp_texel(0.0) * occlusion.ambient, ramp_colour(n_dot_l - lowered, normal_change), shadow);
    }
    let n = select(f32(toon.bands), settings.y, settings.y > 0.5);
    let level = band_level(n_dot_l, n, normal_change);
    // Shadowed: the lowest lit band, not black.
    let banded = mix(min(level, 1.0 / n) * occlusion.ambient, vec3(level), shadow);
    return max(banded - lowered_bands(n, occlusion) / n, vec3(0.0));
}

// What the lights of a pixel add up to. For `ToonBanding::Summed`, of the banded
// lights: `lit` and `arriving` are their luminance-weighted N.L without and with
// shadows, `total` their luminances, `colour` their colours (times attenuation). Of
// every light: `reached` is the luminance of those that reach the pixel (facing it,
// not shadowed), `brightness` the luminance of all, so that AoApply::AmbientOnly
// darkens the ambient only by the share of light that does not arrive directly.
struct LightSum {
    colour: vec3<f32>,
    total: f32,
    lit: f32,
    arriving: f32,
    reached: f32,
    brightness: f32,
}

fn luminance(c: vec3<f32>) -> f32 {
    return dot(c, vec3(0.2126, 0.7152, 0.0722));
}

// Adds one light to `sum`, or returns its own level's contribution: with Summed
// banding a banded light joins the sum (and contributes nothing alone).
fn add_light(
    sum: ptr<function, LightSum>, radiance: vec3<f32>, n_dot_l: f32, raw_shadow: f32,
    normal_change: f32, settings: vec4<f32>, occlusion: Occlusion,
) -> vec3<f32> {
    let weight = luminance(radiance);
    let shadow = light_shadow(raw_shadow, settings);
#ifndef TOON_WITHOUT_AO
    // Facing the light, the terminator anti-aliased over a pixel's change of N.L.
    let facing = smoothstep(0.0, max(normal_change * toon.band_smoothness, 1e-4), n_dot_l);
    (*sum).reached += weight * facing * shadow;
    (*sum).brightness += weight;
#endif
    if toon.banding == #{TOON_BANDING_SUMMED}u && settings.x > 0.5 {
        (*sum).colour += radiance;
        (*sum).total += weight;
        (*sum).lit += weight * saturate(n_dot_l);
        (*sum).arriving += weight * saturate(n_dot_l) * shadow;
        return vec3(0.0);
    }
    return radiance * light_level(n_dot_l, shadow, normal_change, settings, occlusion);
}

// The summed lights banded: the fraction of their total brightness that arrives, as one
// of `bands` levels (or a ramp texel) of their summed colour. A pixel facing a light
// but shadowed keeps the lowest band, as a single banded light's would.
fn summed_level(sum: LightSum, normal_change: f32, occlusion: Occlusion) -> vec3<f32> {
    if sum.total <= 0.0 {
        return vec3(0.0);
    }
    let arriving = sum.arriving / sum.total;
    if toon.ramp_width > 0u {
        let w = f32(toon.ramp_width);
        // Where shadows hold light back, the AO darkens (the lowest texel, at full
        // shadow). A pixel facing none of the lights keeps the lowest texel undarkened
        // (per light, a shadowed one facing away is darkened: shadows are not told
        // apart from facing away in the sum).
        let unshadowed = select(1.0, saturate(sum.arriving / max(sum.lit, 1e-30)), sum.lit > 0.0);
        let darkened = mix(occlusion.ambient, vec3(1.0), unshadowed);
        return sum.colour * darkened * ramp_colour(arriving - lowered_bands(w, occlusion) / w, normal_change);
    }
    let n = f32(toon.bands);
    let lit = band_level(sum.lit / sum.total, n, normal_change);
    // The lowest band a shadowed pixel keeps, darkened by the AO.
    let banded = max(vec3(band_level(arriving, n, normal_change)), min(lit, 1.0 / n) * occlusion.ambient);
    return sum.colour * max(banded - lowered_bands(n, occlusion) / n, vec3(0.0));
}

fn highlight(n: vec3<f32>, to_light: vec3<f32>, v: vec3<f32>, normal_change: f32) -> f32 {
    let h = normalize(to_light + v);
    let threshold = 1.0 - toon.specular_size * toon.specular_size;
    let x = dot(n, h);
    let width = max(normal_change * toon.band_smoothness, 1e-4);
    return smoothstep(threshold - width, threshold + width, x) * f32(toon.specular_size > 0.0);
}

// The light of the shade, where no light reaches: `shadow_color` (ToonAmbient::Fixed)
// or the scene's diffuse ambient light as StandardMaterial's `apply_pbr_lighting`
// gathers it (a lightmap first, else an irradiance volume, else the environment map's
// diffuse light; plus the view's ambient light), exposed like the lights are.
fn shade_light(pbr_input: PbrInput, ranges: ptr<function, clustering::ClusterableObjectIndexRanges>) -> vec3<f32> {
#ifdef TOON_SCENE_AMBIENT
    let n = pbr_input.N;
    var light = vec3(0.0);
    var found_diffuse = false;
#ifdef LIGHTMAP
    light += pbr_input.lightmap_light;
    found_diffuse = true;
    let enable_ambient = view_bindings::lights.ambient_light_affects_lightmapped_meshes != 0u;
#else
    let enable_ambient = true;
#endif
#ifdef IRRADIANCE_VOLUME
    if !found_diffuse {
        light += irradiance_volume::irradiance_volume_light(pbr_input.world_position.xyz, n, ranges);
        found_diffuse = true;
    }
#endif
#ifdef ENVIRONMENT_MAP
    var layer: LayerLightingInput;
    layer.N = n;
    layer.R = reflect(-pbr_input.V, n);
    layer.NdotV = max(dot(n, pbr_input.V), 1e-4);
    layer.perceptual_roughness = 1.0;
    layer.roughness = 1.0;
    light += environment_map::compute_radiances(layer, ranges, pbr_input.world_position.xyz, found_diffuse).irradiance;
#endif
    if enable_ambient {
        light += view_bindings::lights.ambient_color.rgb;
    }
    light *= view_bindings::view.exposure;
#ifdef TOON_SCENE_AMBIENT_BANDED
    light = quantize_linear(light, toon.bands);
#endif
    return light;
#else
    return toon.shadow_color.rgb;
#endif
}

// What every light's shading reads of the fragment.
struct Surface {
    n: vec3<f32>,
    v: vec3<f32>,
    // The pixel's change of N (`length(fwidth(n))`), taken in uniform control flow.
    normal_change: f32,
    position: vec4<f32>,
    world_normal: vec3<f32>,
    receives_shadows: bool,
    view_z: f32,
    frag: vec2<f32>,
}

// The diffuse (banded, or joined to `sum`) and specular light of some lights.
struct Lit {
    diffuse: vec3<f32>,
    specular: vec3<f32>,
}

// The shadow each kind of light casts on a fragment: with the material's
// `ToonShadowFilter::Hard`, one read (`hard_shadows.wgsl`); with `Camera`, Bevy's
// lookups as the view's filter makes them.
fn receive_directional_shadow(light_id: u32, s: Surface) -> f32 {
#ifdef TOON_HARD_SHADOWS
    return toon_hard_shadows::directional_shadow(light_id, s.position, s.world_normal, s.view_z);
#else
    return shadows::fetch_directional_shadow(light_id, s.position, s.world_normal, s.view_z, s.frag);
#endif
}

fn receive_point_shadow(light_id: u32, s: Surface) -> f32 {
#ifdef TOON_HARD_SHADOWS
    return toon_hard_shadows::point_shadow(light_id, s.position, s.world_normal);
#else
    return shadows::fetch_point_shadow(light_id, s.position, s.world_normal, s.frag);
#endif
}

fn receive_spot_shadow(light_id: u32, s: Surface, direction: vec3<f32>, near_z: f32) -> f32 {
#ifdef TOON_HARD_SHADOWS
    return toon_hard_shadows::spot_shadow(light_id, s.position, s.world_normal, direction, near_z);
#else
    return shadows::fetch_spot_shadow(light_id, s.position, s.world_normal, near_z, s.frag);
#endif
}

// Every directional light, with its cascaded shadow.
fn directional_lights(s: Surface, sum: ptr<function, LightSum>, occlusion: Occlusion) -> Lit {
    var lit = Lit(vec3(0.0), vec3(0.0));
    for (var i = 0u; i < view_bindings::lights.n_directional_lights; i++) {
        let light = &view_bindings::lights.directional_lights[i];
        var shadow = 1.0;
        if s.receives_shadows && ((*light).flags & mesh_view_types::DIRECTIONAL_LIGHT_FLAGS_SHADOWS_ENABLED_BIT) != 0u {
            shadow = receive_directional_shadow(i, s);
        }
        let to_light = (*light).direction_to_light;
        lit.diffuse += add_light(sum, (*light).color.rgb, dot(s.n, to_light), shadow, s.normal_change, light_settings(i), occlusion);
        lit.specular += (*light).color.rgb * highlight(s.n, to_light, s.v, s.normal_change) * shadow;
    }
    return lit;
}

// The point lights, then the spot lights, of the fragment's cluster (contiguous in its
// list), with their shadows.
fn clustered_lights(
    s: Surface, ranges: ptr<function, clustering::ClusterableObjectIndexRanges>,
    sum: ptr<function, LightSum>, occlusion: Occlusion,
) -> Lit {
    var lit = Lit(vec3(0.0), vec3(0.0));
    for (var i = (*ranges).first_point_light_index_offset; i < (*ranges).first_reflection_probe_index_offset; i++) {
        let light_id = clustering::get_clusterable_object_id(i);
        let light = &view_bindings::clustered_lights.data[light_id];
        let is_spot = i >= (*ranges).first_spot_light_index_offset;
        let offset = (*light).position_radius.xyz - s.position.xyz;
        let distance_squared = dot(offset, offset);
        let to_light = offset * inverseSqrt(max(distance_squared, 1e-12));
        var attenuation = lighting::getDistanceAttenuation(distance_squared, (*light).color_inverse_square_range.w);
        var shadow = 1.0;
        let casts = ((*light).flags & mesh_view_types::POINT_LIGHT_FLAGS_SHADOWS_ENABLED_BIT) != 0u;
        if is_spot {
            var spot_direction = vec3((*light).light_custom_data.x, 0.0, (*light).light_custom_data.y);
            spot_direction.y = sqrt(max(0.0, 1.0 - spot_direction.x * spot_direction.x - spot_direction.z * spot_direction.z));
            if ((*light).flags & mesh_view_types::POINT_LIGHT_FLAGS_SPOT_LIGHT_Y_NEGATIVE) != 0u {
                spot_direction.y = -spot_direction.y;
            }
            let cone = saturate(dot(-spot_direction, to_light) * (*light).light_custom_data.z + (*light).light_custom_data.w);
            attenuation *= cone * cone;
            if s.receives_shadows && casts {
                shadow = receive_spot_shadow(light_id, s, spot_direction, (*light).shadow_map_near_z);
            }
        } else if s.receives_shadows && casts {
            shadow = receive_point_shadow(light_id, s);
        }
        let radiance = (*light).color_inverse_square_range.rgb * attenuation;
        lit.diffuse += add_light(sum, radiance, dot(s.n, to_light), shadow, s.normal_change, light_settings(DIRECTIONAL_SLOTS + light_id), occlusion);
        lit.specular += radiance * highlight(s.n, to_light, s.v, s.normal_change) * shadow;
    }
    return lit;
}

// The rim light at `1 - n.v` of `rim_x`, its edge anti-aliased over `rim_aa`.
fn rim_light(rim_x: f32, rim_aa: f32) -> vec3<f32> {
    let rim_edge = 1.0 - toon.rim_width;
    return toon.rim_color.rgb * smoothstep(rim_edge - rim_aa, rim_edge + rim_aa, rim_x) * f32(toon.rim_width > 0.0);
}

@fragment
fn fragment(in: VertexOutput, @builtin(front_facing) is_front: bool) -> FragmentOutput {
    var pbr_input = pbr_input_from_standard_material(in, is_front);
    pbr_input.material.base_color = alpha_discard(pbr_input.material, pbr_input.material.base_color);

#ifdef PREPASS_PIPELINE
    let out = deferred_output(in, pbr_input);
#else
    var base = pbr_input.material.base_color.rgb;
    if toon.texture_levels > 0u {
        base = quantize_linear(base, toon.texture_levels);
    }
    let n = pbr_input.N;
    let v = pbr_input.V;
    let normal_change = length(fwidth(n));
    let position = pbr_input.world_position;
    let view_z = dot(vec4<f32>(
        view_bindings::view.view_from_world[0].z,
        view_bindings::view.view_from_world[1].z,
        view_bindings::view.view_from_world[2].z,
        view_bindings::view.view_from_world[3].z
    ), position);
#ifdef TOON_WITHOUT_AO
    let ao = MaterialAoEffect(vec3(1.0), Occlusion(vec3(1.0), 0.0, 0.0));
#else
    let ao = material_ao_effect(in.position.xy, -view_z);
#endif
    let occlusion = ao.occlusion;
    let rim_x = 1.0 - saturate(dot(n, v));
    let rim_aa = max(fwidth(rim_x) * toon.band_smoothness, 1e-4);
    let receives_shadows = (pbr_input.flags & MESH_FLAGS_SHADOW_RECEIVER_BIT) != 0u;

    let surface = Surface(n, v, normal_change, position, pbr_input.world_normal, receives_shadows, view_z, in.position.xy);
    var sum = LightSum(vec3(0.0), 0.0, 0.0, 0.0, 0.0, 0.0);
    let cluster_index = clustering::view_fragment_cluster_index(in.position.xy, view_z, pbr_input.is_orthographic);
    var ranges = clustering::unpack_clusterable_object_index_ranges(cluster_index);
    let sun = directional_lights(surface, &sum, occlusion);
    let lamps = clustered_lights(surface, &ranges, &sum, occlusion);
    var diffuse = sun.diffuse + lamps.diffuse;
    let specular = sun.specular + lamps.specular;

    diffuse += summed_level(sum, normal_change, occlusion);

    let exposure = view_bindings::view.exposure;
    // Lambert's 1/pi, as StandardMaterial's diffuse, so lights look as bright with both.
    // The AO darkens the ambient by the share of the lights that does not reach here:
    // a pixel in full sun keeps it, one in the shade of every light takes all of it.
#ifdef TOON_WITHOUT_AO
    let ambient = shade_light(pbr_input, &ranges);
#else
    let shade = 1.0 - saturate(sum.reached / max(sum.brightness, 1e-30));
    let ambient = shade_light(pbr_input, &ranges) * mix(vec3(1.0), occlusion.ambient, shade);
#endif
    var colour = base * (ambient + diffuse * exposure / PI);
    colour += toon.specular_color.rgb * specular * exposure / PI;
    colour += rim_light(rim_x, rim_aa);
    colour += pbr_input.material.emissive.rgb * exposure;
    // Unlit, as StandardMaterial's: the base colour alone. Chosen here rather than by an
    // early return, so every derivative above stays in uniform control flow.
    let unlit = (pbr_input.material.flags & STANDARD_MATERIAL_FLAGS_UNLIT_BIT) != 0u;
    colour = select(colour, pbr_input.material.base_color.rgb, unlit);

    var out: FragmentOutput;
    out.color = main_pass_post_lighting_processing(pbr_input, vec4(colour, pbr_input.material.base_color.a));
    // After fog and any tonemapping in the shader, as the composite multiplies what
    // the main pass wrote.
    out.color = vec4(out.color.rgb * ao.colour, out.color.a);
#endif
    return out;
}
