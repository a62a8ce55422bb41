// The debug view of Bevy's own SSAO result, at the viewport's resolution.
#import bevy_npr_ssao::prepass::view
#import bevy_npr_ssao::debug_view::output

@group(1) @binding(0) var bevy_ssao: texture_2d<f32>;

@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let local = position.xy - view.viewport.xy;
    return output(vec3(textureLoad(bevy_ssao, vec2<i32>(floor(local)), 0).r));
}
