// `ToonShadowFilter::Hard`: every light's received shadow in one hardware 2x2
// comparison read (two where a directional light's cascades overlap), the reads Bevy's
// `fetch_*_shadow` make with `SHADOW_FILTER_METHOD_HARDWARE_2X2`, without their
// soft-shadow (PCSS) path. A driver that runs both sides of a branch (llvmpipe does)
// pays for that path on every pixel even for lights without soft shadows, and a GPU
// allocates its registers for it; a hard shadow never takes it.
#define_import_path bevy_npr_ssao::toon_hard_shadows

#import bevy_pbr::{
    mesh_view_bindings as view_bindings,
    shadows::{get_cascade_index, world_to_directional_light_local},
    shadow_sampling::{sample_shadow_map_hardware, sample_shadow_cubemap_hardware},
}
#import bevy_render::maths::orthonormalize

// Cascade `cascade_index` of directional light `light_id` at `position` (world space,
// `normal` its surface normal): the position offset by the light's normal and depth
// biases (the normal bias scaled to the cascade's texels), then one read.
fn cascade_shadow(light_id: u32, cascade_index: u32, position: vec4<f32>, normal: vec3<f32>) -> f32 {
    let light = &view_bindings::lights.directional_lights[light_id];
    let cascade = &(*light).cascades[cascade_index];
    let normal_offset = (*light).shadow_normal_bias * (*cascade).texel_size * normal;
    let depth_offset = (*light).shadow_depth_bias * (*light).direction_to_light.xyz;
    let offset_position = vec4(position.xyz + normal_offset + depth_offset, position.w);
    let light_local = world_to_directional_light_local(light_id, cascade_index, offset_position);
    if light_local.w == 0.0 {
        // Outside the cascade's volume: lit.
        return 1.0;
    }
    let layer = i32((*light).depth_texture_base_index + cascade_index);
    return sample_shadow_map_hardware(light_local.xy, light_local.z, layer);
}

// Directional light `light_id`'s shadow at a fragment `view_z` in front of the camera
// (negative view-space z): its cascade's, blended into the next cascade's over their
// overlap; lit past the last cascade.
fn directional_shadow(light_id: u32, position: vec4<f32>, normal: vec3<f32>, view_z: f32) -> f32 {
    let light = &view_bindings::lights.directional_lights[light_id];
    let cascade_index = get_cascade_index(light_id, view_z);
    if cascade_index >= (*light).num_cascades {
        return 1.0;
    }
    let shadow = cascade_shadow(light_id, cascade_index, position, normal);
    let next = cascade_index + 1u;
    if next >= (*light).num_cascades {
        return shadow;
    }
    let far_bound = (*light).cascades[cascade_index].far_bound;
    let next_near_bound = (1.0 - (*light).cascades_overlap_proportion) * far_bound;
    if -view_z < next_near_bound {
        return shadow;
    }
    let next_shadow = cascade_shadow(light_id, next, position, normal);
    return mix(shadow, next_shadow, (-view_z - next_near_bound) / (far_bound - next_near_bound));
}

fn largest_component(v: vec3<f32>) -> f32 {
    return max(v.x, max(v.y, v.z));
}

// Point light `light_id`'s shadow: its cube map's faces meet at 45 degrees, so a
// point's depth on its face is the largest axis of its offset from the light; the
// normal bias grows with that distance as the texels do.
fn point_shadow(light_id: u32, position: vec4<f32>, normal: vec3<f32>) -> f32 {
    let light = &view_bindings::clustered_lights.data[light_id];
    let to_light = (*light).position_radius.xyz - position.xyz;
    let distance = largest_component(abs(to_light));
    let offset_position = position.xyz + (*light).shadow_normal_bias * distance * normal
        + (*light).shadow_depth_bias * normalize(to_light);
    let from_light = offset_position - (*light).position_radius.xyz;
    // The face projection's depth at that distance (its z and w rows in custom data).
    let zw = -largest_component(abs(from_light)) * (*light).light_custom_data.xy + (*light).light_custom_data.zw;
    // Cube maps are left-handed: z flipped.
    return sample_shadow_cubemap_hardware(from_light * vec3(1.0, 1.0, -1.0), zw.x / zw.y, light_id);
}

// Spot light `light_id`'s shadow, `direction` the way it points (world space) and
// `near_z` its shadow projection's near plane: projected through the light's view
// (a rotation facing away from `direction`) and its perspective of the cone's angle.
fn spot_shadow(light_id: u32, position: vec4<f32>, normal: vec3<f32>, direction: vec3<f32>, near_z: f32) -> f32 {
    let light = &view_bindings::clustered_lights.data[light_id];
    let to_light = (*light).position_radius.xyz - position.xyz;
    let forward = -direction;
    let distance = dot(forward, to_light);
    let offset = -to_light + (*light).shadow_depth_bias * normalize(to_light)
        + normal * (*light).shadow_normal_bias * distance;
    // The rotation's inverse is its transpose: the vector multiplied from the left.
    let projected = offset * orthonormalize(forward);
    let ndc = projected.xy * (1.0 / ((*light).spot_light_tan_angle * -projected.z));
    let uv = ndc * vec2(0.5, -0.5) + vec2(0.5);
    let layer = i32(light_id) + view_bindings::lights.spot_light_shadowmap_offset;
    return sample_shadow_map_hardware(uv, near_z / -projected.z, layer);
}
