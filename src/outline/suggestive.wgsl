// What the suggestive-contour passes read of a pixel: how squarely it faces the eye
// (`facing`, and as the facing pass stored it), and whether it dips along a direction.
#define_import_path bevy_npr_ssao::outline_suggestive
#import bevy_npr_ssao::prepass::{
    view, is_sky, view_position, ndc_of_pixel, world_normal, view_normal,
}
#import bevy_npr_ssao::outline_common::{
    settings, viewport_size, inside, is_perspective, tap, is_outside,
}

// How squarely a pixel faces the eye: n.v of its prepass normal against the direction
// to the eye, 2 (no surface) beyond the viewport and on the sky; and `screen_linear` of
// its depth (where the same-surface test compares depths).
struct Facing {
    n_dot_v: f32,
    depth: f32,
}

fn facing(local: vec2<i32>) -> Facing {
    let depth = tap(local);
    if is_outside(depth.x) || is_sky(depth.x) {
        return Facing(2.0, 0.0);
    }
    let n = view_normal(world_normal(vec2<i32>(view.viewport.xy) + local));
    let position = view_position(ndc_of_pixel(vec2<f32>(local), vec2<f32>(viewport_size())), depth.x);
    let to_eye = select(vec3(0.0, 0.0, 1.0), -normalize(position), is_perspective());
    return Facing(dot(n, to_eye), depth.y);
}

// The facing pass's output (`facing_ratio`), read by `detect_suggestive`: the bits of
// `Facing`'s two floats. Binding 1, so it never meets `input`'s type (the slot of
// `edge_blocks` in `outline_blocks`, which no suggestive pass binds).
@group(1) @binding(1) var facing_input: texture_2d<u32>;

// `facing` as the facing pass stored it; no surface beyond the viewport.
fn stored_facing(local: vec2<i32>) -> Facing {
    if !inside(local) {
        return Facing(2.0, 0.0);
    }
    let stored = textureLoad(facing_input, local, 0);
    return Facing(bitcast<f32>(stored.x), bitcast<f32>(stored.y));
}

// Whether the pixel `centre` at `local` is on a suggestive contour along direction `d`:
// its n.v no larger than both neighbours' and below both values `reach` steps away by
// the least dip (`SuggestiveStyle::min_dip`, `settings.suggestive.y`), all five taps on one smooth surface (each pair's depths on the line
// through the centre within the silhouette threshold, as `farther_jump` measures).
fn dips(local: vec2<i32>, d: vec2<i32>, centre: Facing, reach: i32) -> bool {
    let a = stored_facing(local + d);
    let b = stored_facing(local - d);
    let far_a = stored_facing(local + d * reach);
    let far_b = stored_facing(local - d * reach);
    let minimum = centre.n_dot_v <= min(a.n_dot_v, b.n_dot_v);
    let dip = min(far_a.n_dot_v, far_b.n_dot_v) - centre.n_dot_v;
    let limit = settings.edge_thresholds.x * abs(centre.depth);
    let surfaces = max(max(a.n_dot_v, b.n_dot_v), max(far_a.n_dot_v, far_b.n_dot_v)) < 1.5;
    let smooth_surface = surfaces && abs(a.depth + b.depth - 2.0 * centre.depth) < limit
        && abs(far_a.depth + far_b.depth - 2.0 * centre.depth) < limit;
    return minimum && dip > settings.suggestive.y && smooth_surface;
}
