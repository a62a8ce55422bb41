// Stage 1: Bevy's prepass normals and depth, gathered at the AO resolution into one
// texture: linear view depth as the bits of a float, the world normal in two 16-bit
// numbers (octahedral).
#import bevy_npr_ssao::prepass::{linear_depth_from_device, prepass_depth, world_normal}
#import bevy_npr_ssao::ao::{prepass_texel, octahedral_encode}

@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<u32> {
    // Point-sampled, not averaged: a mean across a silhouette is a depth no surface has.
    let texel = prepass_texel(vec2<i32>(floor(position.xy)));
    let device_depth = textureLoad(prepass_depth, texel, 0);
    let depth = linear_depth_from_device(device_depth);
    return vec4(bitcast<u32>(depth), pack2x16snorm(octahedral_encode(world_normal(texel))), 0u, 0u);
}
