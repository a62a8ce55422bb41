// Stage 1: Bevy's prepass normals and depth, gathered at the AO resolution into one
// texture: linear view depth as the bits of a float, the world normal in two 16-bit
// numbers (octahedral).
#import bevy_npr_ssao::prepass::{linear_depth_from_device, prepass_depth, world_normal, is_sky}
#import bevy_npr_ssao::ao::{ao, prepass_texel}
#import bevy_npr_ssao::surface::{octahedral_encode, with_subpixel}

@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<u32> {
    // Point-sampled, not averaged: a mean across a silhouette is a depth no surface has.
    // At half resolution, one of the AO pixel's 2x2 prepass texels: the nearest in one
    // pixel of a checkerboard, the farthest (not sky) in the other, so that where two
    // surfaces meet within a block each keeps texels of its own beside the edge. Always
    // the top-left one left a body's lowest row of pixels (where it rests on a floor)
    // with only texels higher up on the body, lighter: a white line along the contact.
    let pixel = vec2<i32>(floor(position.xy));
    let corner = prepass_texel(pixel);
    let last = vec2<i32>(textureDimensions(prepass_depth)) - 1;
    let nearest = ((pixel.x + pixel.y) & 1) == 0;
    // Compared as device depths, which fall with distance (reversed Z, in Bevy's
    // perspective and orthographic projections alike; 0 is the sky): one
    // linearisation instead of four.
    var chosen = vec2(0);
    var device_depth = textureLoad(prepass_depth, corner, 0);
    for (var i = 1; i < i32(ao.ao_divisor * ao.ao_divisor); i++) {
        let subpixel = vec2(i & 1, i >> 1u);
        let texel = corner + subpixel;
        if any(texel > last) {
            continue;
        }
        let d = textureLoad(prepass_depth, texel, 0);
        let better = select((d < device_depth && d > 0.0) || device_depth <= 0.0, d > device_depth, nearest);
        if better {
            device_depth = d;
            chosen = subpixel;
        }
    }
    let depth = linear_depth_from_device(device_depth);
    let normal = world_normal(corner + chosen);
    // Sky keeps its exact value (`is_sky` compares with it).
    let stored = select(with_subpixel(depth, chosen), depth, is_sky(depth));
    return vec4(bitcast<u32>(stored), pack2x16snorm(octahedral_encode(normal)), 0u, 0u);
}
