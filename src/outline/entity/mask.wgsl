// The per-entity line mask (mask.rs): a marked mesh, drawn by Bevy's mesh pipeline,
// writes its style's slot. A line that is not x-ray keeps the fragments where the mesh
// is the scene's visible surface: its depth equals the view's depth buffer there.
#import bevy_pbr::forward_io::VertexOutput

struct MaskSlot {
    // The slot, as the R8Unorm mask stores it (slot / 255).
    value: f32,
}

@group(3) @binding(0) var<uniform> slot: MaskSlot;
#ifdef SCENE_DEPTH_MULTISAMPLED
@group(3) @binding(1) var scene_depth: texture_depth_multisampled_2d;
#else
@group(3) @binding(1) var scene_depth: texture_depth_2d;
#endif

// How far apart (relative) the mesh's depth and the scene's may be and still be one
// surface at the same point: the main pass and this one run the same vertex stage, and
// the prepass's own one differs by float rounding only. Reversed-Z depth is near / z,
// so this is also a relative distance along the view ray (1 mm at 1 m).
const SAME_SURFACE: f32 = 1e-3;

@fragment
fn fragment(in: VertexOutput) -> @location(0) vec4<f32> {
#ifndef X_RAY
    // Sample 0 under MSAA: a surface the pixel covers, at up to half a pixel from the
    // pixel's centre where this fragment's depth is, so the depth may differ by half
    // its change across a pixel (fwidth) too.
    let scene = textureLoad(scene_depth, vec2<i32>(floor(in.position.xy)), 0);
    let slack = SAME_SURFACE * max(scene, in.position.z) + 0.5 * fwidth(in.position.z);
    if abs(in.position.z - scene) > slack {
        discard;
    }
#endif
    return vec4(slot.value, 0.0, 0.0, 1.0);
}
