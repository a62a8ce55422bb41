// Stage 1: Bevy's prepass normals and depth, gathered at the AO resolution into one
// texture: linear view depth as the bits of a float, the world normal in two 16-bit
// numbers (octahedral).
#import bevy_npr_ssao::prepass::{linear_depth_from_device, prepass_depth, world_normal}
#import bevy_npr_ssao::ao::prepass_texel

// A unit vector as a point of the octahedron |x| + |y| + |z| = 1 unfolded onto
// [-1, 1]^2 (the lower half folded over the diagonals): two numbers, and with 16 bits
// each the worst angle lost is about 0.003 degrees.
fn octahedral_encode(n: vec3<f32>) -> vec2<f32> {
    let e = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    let folded = (1.0 - abs(e.yx)) * select(vec2(-1.0), vec2(1.0), e >= vec2(0.0));
    return select(e, folded, n.z < 0.0);
}

@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<u32> {
    // Point-sampled, not averaged: a mean across a silhouette is a depth no surface has.
    let texel = prepass_texel(vec2<i32>(floor(position.xy)));
    let device_depth = textureLoad(prepass_depth, texel, 0);
    let depth = linear_depth_from_device(device_depth);
    return vec4(bitcast<u32>(depth), pack2x16snorm(octahedral_encode(world_normal(texel))), 0u, 0u);
}
