// Stage 6: outlines. Three entry points, one per pass (see outline/mod.rs).
#import bevy_npr_ssao::prepass::{
    view, is_sky, linear_depth_from_device, view_position, ndc_of_pixel, prepass_depth,
    world_normal, view_normal,
}

// Mirrors `OutlineSettingsUniform` in `settings.rs`.
struct OutlineSettings {
    silhouette_color: vec4<f32>,
    ridge_color: vec4<f32>,
    valley_color: vec4<f32>,
    // Line widths in pixels (silhouette, ridge, valley; 0 = off), search radius in w.
    line_widths: vec4<f32>,
    // Silhouette relative depth jump; ridge and valley cosines of the crease angle.
    edge_thresholds: vec4<f32>,
}

@group(0) @binding(3) var<uniform> settings: OutlineSettings;

// Pass 2 reads the edge flags, pass 3 the horizontal distances.
@group(1) @binding(0) var input: texture_2d<f32>;

// A relative depth jump that stands for "the next surface is the sky".
const SKY_JUMP: f32 = 1.0e4;
// Horizontal distance stored when no edge is within the search radius: the largest
// an 8-bit texel holds (distances are whole pixels, at most 32).
const NO_EDGE: f32 = 255.0;

fn viewport_size() -> vec2<i32> {
    return max(vec2<i32>(view.viewport.zw), vec2(1));
}

fn inside(local: vec2<i32>) -> bool {
    return all(local >= vec2(0)) && all(local < viewport_size());
}

fn depth_at(local: vec2<i32>) -> f32 {
    let texel = vec2<i32>(view.viewport.xy) + clamp(local, vec2(0), viewport_size() - 1);
    return linear_depth_from_device(textureLoad(prepass_depth, texel, 0));
}

fn normal_at(local: vec2<i32>) -> vec3<f32> {
    return view_normal(world_normal(vec2<i32>(view.viewport.xy) + local));
}

fn is_perspective() -> bool {
    // Orthographic projections have clip_from_view[3][3] == 1.
    return view.clip_from_view[3][3] < 0.5;
}

// A function of depth that is linear in screen space across any plane: 1/d under a
// perspective projection, d under an orthographic one.
fn screen_linear(d: f32) -> f32 {
    return select(d, 1.0 / d, is_perspective());
}

// How much farther the pixel at `local + step` is than the plane through `local` and
// `local - step` predicts, relative to this pixel's depth (0.1 = 10 % farther). Zero on
// any plane, however grazing; large where a surface ends in front of another.
fn farther_jump(local: vec2<i32>, step: vec2<i32>, depth: f32) -> f32 {
    let next_pixel = local + step;
    if !inside(next_pixel) {
        return 0.0;
    }
    let next = depth_at(next_pixel);
    if is_sky(next) {
        return SKY_JUMP;
    }
    let s0 = screen_linear(depth);
    var predicted = s0;
    let behind_pixel = local - step;
    if inside(behind_pixel) {
        let behind = depth_at(behind_pixel);
        if !is_sky(behind) {
            predicted = 2.0 * s0 - screen_linear(behind);
        }
    }
    let jump = (predicted - screen_linear(next)) / max(abs(s0), 1e-30);
    // 1/d falls with distance, d grows.
    return clamp(select(-jump, jump, is_perspective()), -SKY_JUMP, SKY_JUMP);
}

// (ridge, valley) flags of the crease between `local` and `local + axis`.
fn crease(local: vec2<i32>, axis: vec2<i32>, depth: f32, normal: vec3<f32>, position: vec3<f32>) -> vec2<f32> {
    let other = local + axis;
    if !inside(other) {
        return vec2(0.0);
    }
    let other_depth = depth_at(other);
    if is_sky(other_depth) {
        return vec2(0.0);
    }
    // A depth jump between the two is a silhouette, not a crease.
    let jump_limit = settings.edge_thresholds.x;
    if abs(farther_jump(local, axis, depth)) > jump_limit
        || abs(farther_jump(other, -axis, other_depth)) > jump_limit {
        return vec2(0.0);
    }
    let other_normal = normal_at(other);
    let cosine = dot(normal, other_normal);
    let other_position = view_position(ndc_of_pixel(vec2<f32>(other), vec2<f32>(viewport_size())), other_depth);
    // Convex when the normals spread apart along the surface.
    let convex = dot(other_normal - normal, other_position - position) > 0.0;
    let ridge = convex && settings.line_widths.y > 0.0 && cosine < settings.edge_thresholds.y;
    let valley = !convex && settings.line_widths.z > 0.0 && cosine < settings.edge_thresholds.z;
    return vec2(select(0.0, 1.0, ridge), select(0.0, 1.0, valley));
}

// Pass 1, into a viewport-sized texture: (silhouette, ridge, valley) flags. A silhouette
// is flagged on the nearer side only and a crease on one side only, so every edge is
// one pixel wide before widening.
@fragment
fn detect_edges(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let local = vec2<i32>(floor(position.xy));
    let depth = depth_at(local);
    if is_sky(depth) {
        return vec4(0.0);
    }
    var silhouette = 0.0;
    if settings.line_widths.x > 0.0 {
        let threshold = settings.edge_thresholds.x;
        for (var i = 0; i < 4; i++) {
            let step = select(vec2(1, 0), vec2(0, 1), i >= 2) * select(1, -1, (i & 1) == 1);
            if farther_jump(local, step, depth) > threshold {
                silhouette = 1.0;
            }
        }
    }
    var creases = vec2(0.0);
    if settings.line_widths.y > 0.0 || settings.line_widths.z > 0.0 {
        let normal = normal_at(local);
        let position = view_position(ndc_of_pixel(vec2<f32>(local), vec2<f32>(viewport_size())), depth);
        creases = max(crease(local, vec2(1, 0), depth, normal, position),
                      crease(local, vec2(0, 1), depth, normal, position));
    }
    return vec4(silhouette, creases, 1.0);
}

// Pass 2: per class, the distance along the row to the nearest flagged pixel.
@fragment
fn horizontal_distance(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let local = vec2<i32>(floor(position.xy));
    // A constant trip count (see `OutlinePass` in lines.rs).
    let radius = #{SEARCH_RADIUS};
    let width = viewport_size().x;
    var nearest = vec3(NO_EDGE);
    for (var dx = -radius; dx <= radius; dx++) {
        let x = local.x + dx;
        if x < 0 || x >= width {
            continue;
        }
        let flags = textureLoad(input, vec2(x, local.y), 0).rgb;
        nearest = select(nearest, min(nearest, vec3(f32(abs(dx)))), flags > vec3(0.5));
    }
    // In whole pixels over 255: exact in the 8-bit texture.
    return vec4(nearest / NO_EDGE, 1.0);
}

// `colour` (premultiplied) under a layer of `tint` with coverage `coverage`.
fn under(colour: vec4<f32>, tint: vec4<f32>, coverage: f32) -> vec4<f32> {
    let alpha = tint.a * coverage;
    return vec4(tint.rgb * alpha + colour.rgb * (1.0 - alpha), alpha + colour.a * (1.0 - alpha));
}

// Pass 3, onto the main texture (premultiplied alpha blending): per class, the
// Euclidean distance to the nearest flagged pixel, as anti-aliased line coverage.
@fragment
fn draw_lines(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let local = vec2<i32>(floor(position.xy - view.viewport.xy));
    // A constant trip count (see `OutlinePass` in lines.rs).
    let radius = #{SEARCH_RADIUS};
    let height = viewport_size().y;
    var nearest_squared = vec3(NO_EDGE * NO_EDGE);
    for (var dy = -radius; dy <= radius; dy++) {
        let y = local.y + dy;
        if y < 0 || y >= height {
            continue;
        }
        let row = round(textureLoad(input, vec2(local.x, y), 0).rgb * NO_EDGE);
        nearest_squared = min(nearest_squared, row * row + f32(dy * dy));
    }
    let widths = settings.line_widths.xyz;
    // A pixel whose centre is within width / 2 of an edge pixel's centre is covered,
    // with a one-pixel linear ramp: lines of width w cover w pixels across.
    let coverage = select(
        vec3(0.0),
        clamp(widths * 0.5 - sqrt(nearest_squared) + 0.5, vec3(0.0), vec3(1.0)),
        widths > vec3(0.0),
    );
    var colour = vec4(0.0);
    colour = under(colour, settings.ridge_color, coverage.y);
    colour = under(colour, settings.valley_color, coverage.z);
    return under(colour, settings.silhouette_color, coverage.x);
}
