// The per-entity line mask (mask.rs): a marked mesh, drawn by Bevy's mesh pipeline,
// writes its style's slot. A line that is not x-ray keeps the fragments no nearer
// surface of the scene covers (the view's depth buffer, which holds every opaque
// surface, the mesh's own included).
#import bevy_pbr::{forward_io::VertexOutput, mesh_view_bindings::view}

struct MaskSlot {
    // The slot, as the R8Unorm mask stores it (slot / 255), in x.
    value: vec4<f32>,
}

@group(3) @binding(0) var<uniform> slot: MaskSlot;
#ifdef SCENE_DEPTH_MULTISAMPLED
@group(3) @binding(1) var scene_depth: texture_depth_multisampled_2d;
#else
@group(3) @binding(1) var scene_depth: texture_depth_2d;
#endif

// How far apart (relative) the mesh's distance and the scene's may be and still be one
// surface at the same point: the main pass and this one run the same vertex stage, and
// the prepass's own one differs by float rounding only (1 mm at 1 m).
const SAME_SURFACE: f32 = 1e-3;

// Distance along the view axis of a device depth: Bevy's perspective is reversed-Z
// with an infinite far plane (depth = near / z), its orthographic projection linear.
fn view_distance(depth: f32) -> f32 {
    let p = view.clip_from_view;
    if p[3][3] < 0.5 {
        return p[3][2] / max(depth, 1e-30);
    }
    return abs((depth - p[3][2]) / p[2][2]);
}

@fragment
fn fragment(in: VertexOutput) -> @location(0) vec4<f32> {
#ifndef X_RAY
    // Dropped where a nearer surface covers the mesh. Sample 0 under MSAA: a surface the
    // pixel covers, at up to half a pixel from the pixel's centre where this fragment's
    // depth is, so the distance may differ by half its change across a pixel (fwidth)
    // too; one-sided, so that where sample 0 falls past the mesh's edge onto what is
    // behind it the mesh stays in the mask.
    let here = view_distance(in.position.z);
    // Capped at 2 % of the distance: at a grazing limb the change across a pixel is
    // large, and a wall a few centimetres in front must still hide the mesh.
    let change = min(fwidth(here), 0.02 * here);
    let scene = view_distance(textureLoad(scene_depth, vec2<i32>(floor(in.position.xy)), 0));
    if scene < here - (SAME_SURFACE * here + 0.5 * change) {
        discard;
    }
#endif
    return vec4(slot.value.x, 0.0, 0.0, 1.0);
}
