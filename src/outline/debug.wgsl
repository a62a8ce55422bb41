// The outline stage's debug view: the detected edges, silhouettes red, ridges green,
// valleys blue, before widening.
#import bevy_npr_ssao::prepass::view
#import bevy_npr_ssao::debug_view::output

@group(1) @binding(0) var edges: texture_2d<f32>;

@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let local = position.xy - view.viewport.xy;
    // Any flag above 0 (with a width falloff a flag is its pixel's width scale).
    let flagged = textureLoad(edges, vec2<i32>(floor(local)), 0).rgb > vec3(0.5 / 255.0);
    let flags = select(vec3(0.0), vec3(1.0), flagged);
    // Silhouette red, ridge green, valley blue; a silhouette hides a crease under it.
    return output(select(flags * vec3(0.0, 1.0, 1.0), vec3(1.0, 0.0, 0.0), flagged.r));
}
