// ToonMaterial's depth/normal prepass: the world normal as StandardMaterial's prepass
// writes it (double-sided faces flipped, the normal map applied), and in the normal
// texture's alpha the material's outline mark (`MaterialOutline`), which the outline
// stage reads. Also the shadow passes' fragment shader (alpha discard, depth only).
// Reads StandardMaterial's bindings directly: ToonMaterial is never bindless (its
// extension declares no bindless slots), so there is no BINDLESS branch.
#import bevy_pbr::{
    prepass_io::{VertexOutput, FragmentOutput},
    pbr_prepass_functions,
    pbr_bindings,
    pbr_functions,
    pbr_types,
    mesh_view_bindings::view,
}
#import bevy_npr_ssao::toon_bindings::toon

#ifdef PREPASS_FRAGMENT
// The surface normal a StandardMaterial would have here.
fn surface_normal(in: VertexOutput, is_front: bool) -> vec3<f32> {
#ifdef NORMAL_PREPASS
    let flags = pbr_bindings::material.flags;
    if (flags & pbr_types::STANDARD_MATERIAL_FLAGS_UNLIT_BIT) != 0u {
        return in.world_normal;
    }
    let double_sided = (flags & pbr_types::STANDARD_MATERIAL_FLAGS_DOUBLE_SIDED_BIT) != 0u;
    var normal = pbr_functions::prepare_world_normal(in.world_normal, double_sided, is_front);
#ifdef VERTEX_UVS
#ifdef VERTEX_TANGENTS
#ifdef STANDARD_MATERIAL_NORMAL_MAP
#ifdef STANDARD_MATERIAL_NORMAL_MAP_UV_B
    let uv = (pbr_bindings::material.uv_transform * vec3(in.uv_b, 1.0)).xy;
#else
    let uv = (pbr_bindings::material.uv_transform * vec3(in.uv, 1.0)).xy;
#endif
    let tangent_space = textureSampleBias(
        pbr_bindings::normal_map_texture, pbr_bindings::normal_map_sampler, uv, view.mip_bias,
    ).rgb;
    let tbn = pbr_functions::calculate_tbn_mikktspace(normal, in.world_tangent);
    normal = pbr_functions::apply_normal_mapping(flags, tbn, double_sided, is_front, tangent_space);
#endif
#endif
#endif
    return normal;
#else
    return vec3(0.0, 0.0, 1.0);
#endif
}

@fragment
fn fragment(in: VertexOutput, @builtin(front_facing) is_front: bool) -> FragmentOutput {
#ifdef VISIBILITY_RANGE_DITHER
    pbr_functions::visibility_range_dither(in.position, in.visibility_range_dither);
#endif
    pbr_prepass_functions::prepass_alpha_discard(in);
    var out: FragmentOutput;
#ifdef UNCLIPPED_DEPTH_ORTHO_EMULATION
    out.frag_depth = in.unclipped_depth;
#endif
#ifdef NORMAL_PREPASS
    out.normal = vec4(surface_normal(in, is_front) * 0.5 + vec3(0.5), toon.outline_mark);
#endif
#ifdef MOTION_VECTOR_PREPASS
    out.motion_vector = pbr_prepass_functions::calculate_motion_vector(in.world_position, in.previous_world_position);
#endif
    return out;
}
#else
@fragment
fn fragment(in: VertexOutput) {
    pbr_prepass_functions::prepass_alpha_discard(in);
}
#endif
