// Stage 1: Bevy's prepass normals and depth, gathered at the AO resolution into one
// texture: world normal in xyz, linear view depth in w, as the bits of four floats.
#import bevy_npr_ssao::prepass::{linear_depth_from_device, prepass_depth, world_normal}
#import bevy_npr_ssao::ao::prepass_texel

@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<u32> {
    // Point-sampled, not averaged: a mean across a silhouette is a depth no surface has.
    let texel = prepass_texel(vec2<i32>(floor(position.xy)));
    let device_depth = textureLoad(prepass_depth, texel, 0);
    return bitcast<vec4<u32>>(vec4(world_normal(texel), linear_depth_from_device(device_depth)));
}
