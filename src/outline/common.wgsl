// The outline passes' settings, group 1's float input, and what every pass reads them
// with: depths a pixel at a time (`tap`), the edge flags and the search keys of the
// line passes, and the lines' coverage and colour.
#define_import_path bevy_npr_ssao::outline_common
#import bevy_npr_ssao::prepass::{view, linear_depth_from_device, prepass_depth}

// Mirrors `OutlineSettingsUniform` in `settings.rs`.
struct OutlineSettings {
    silhouette_color: vec4<f32>,
    ridge_color: vec4<f32>,
    valley_color: vec4<f32>,
    // The lines' colour on surfaces marked `MaterialOutline::Accent`.
    accent_color: vec4<f32>,
    // Line widths in pixels (silhouette, ridge, valley; 0 = off), search radius in w.
    line_widths: vec4<f32>,
    // Silhouette relative depth jump; ridge and valley cosines of the crease angle.
    edge_thresholds: vec4<f32>,
    // Width falloff: full-width distance (0: none), least width in pixels.
    falloff: vec4<f32>,
    suggestive_color: vec4<f32>,
    // Suggestive contours: width in pixels (0: off), least dip of n.v, reach in pixels.
    suggestive: vec4<f32>,
}

@group(0) @binding(3) var<uniform> settings: OutlineSettings;

// The row-distance pass and the direct line pass read the edge flags here, the separable
// line pass the row distances, the suggestive line pass its flags, and the edge and
// suggestive flag passes the entity mask (`line_mark` in `outline_edges`).
@group(1) @binding(0) var input: texture_2d<f32>;

// A relative depth jump that stands for "the next surface is the sky".
const SKY_JUMP: f32 = 1.0e4;
// The row key stored when no edge is within the search radius: the largest an 8-bit
// texel holds, beyond any key of a flagged pixel (`pipeline.rs` checks it against the
// widest line's search radius).
const NO_EDGE: f32 = f32(#{NO_EDGE}u);
// The search key of a class that is not flagged: beyond any key of a flagged pixel
// (2 (r^2 + r^2) + 1 at most for the widest search radius r), exact in f32 (checked
// in `pipeline.rs`).
const NO_KEY: f32 = f32(#{NO_KEY}u);
// The depth `tap` gives a pixel beyond the viewport (depths are >= 0).
const OUTSIDE: f32 = -1.0;

fn viewport_size() -> vec2<i32> {
    return max(vec2<i32>(view.viewport.zw), vec2(1));
}

fn inside(local: vec2<i32>) -> bool {
    return all(local >= vec2(0)) && all(local < viewport_size());
}

// The texel of the target-sized textures (the prepass, the entity mask) under a pixel
// of the viewport, clamped into the viewport.
fn target_texel(local: vec2<i32>) -> vec2<i32> {
    return vec2<i32>(view.viewport.xy) + clamp(local, vec2(0), viewport_size() - 1);
}

fn depth_at(local: vec2<i32>) -> f32 {
    return linear_depth_from_device(textureLoad(prepass_depth, target_texel(local), 0));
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

// A pixel's depth read once: (linear depth, `screen_linear` of it); the depth is
// `OUTSIDE` for a pixel beyond the viewport.
fn tap(local: vec2<i32>) -> vec2<f32> {
    let depth = select(OUTSIDE, depth_at(local), inside(local));
    return vec2(depth, screen_linear(depth));
}

fn is_outside(depth: f32) -> bool {
    return depth < OUTSIDE * 0.5;
}

// The (silhouette, ridge, valley) flags pass 1 wrote (or the suggestive flags, for
// their line pass), at `texel` clamped into the viewport. A search may clamp: the border pixel it reads instead is also in its
// window, nearer, so the nearest distance found is the same.
fn edge_flags(texel: vec2<i32>) -> vec4<f32> {
    return textureLoad(input, clamp(texel, vec2(0), viewport_size() - 1), 0);
}

// Per class, the search key of an edge pixel `distance` (whole pixels, or squared)
// away whose flags (0 or 1) are `flags`: twice the distance, plus 1 unless the pixel is
// an accent one, so the least key is the nearest pixel (an accent one where two are as
// near), and far beyond any search where the class is not flagged. One multiply-add
// per class instead of comparisons and choices.
fn edge_key(distance: f32, flags: vec4<f32>) -> vec3<f32> {
    return vec3(2.0 * distance + 1.0 - flags.a) + (1.0 - flags.rgb) * NO_KEY;
}

// The distance a key stands for.
fn key_distance(key: vec3<f32>) -> vec3<f32> {
    return floor(key * 0.5);
}

// Whether a key's edge pixel is an accent one (an even key).
fn key_accent(key: vec3<f32>) -> vec3<bool> {
    return key - 2.0 * key_distance(key) < vec3(0.5);
}

// `colour` (premultiplied) under a layer of `tint` with coverage `coverage`.
fn under(colour: vec4<f32>, tint: vec4<f32>, coverage: f32) -> vec4<f32> {
    let alpha = tint.a * coverage;
    return vec4(tint.rgb * alpha + colour.rgb * (1.0 - alpha), alpha + colour.a * (1.0 - alpha));
}

// The lines' colour (premultiplied) at a pixel covered `coverage` by each class's
// line, in the accent colour where `accent`.
fn coverage_colour(coverage: vec3<f32>, accent: vec3<bool>) -> vec4<f32> {
    var colour = vec4(0.0);
    colour = under(colour, select(settings.ridge_color, settings.accent_color, accent.y), coverage.y);
    colour = under(colour, select(settings.valley_color, settings.accent_color, accent.z), coverage.z);
    return under(colour, select(settings.silhouette_color, settings.accent_color, accent.x), coverage.x);
}

// How much lines of `width` cover a pixel `distance` pixels from their edge pixel: a
// pixel whose centre is within width / 2 of an edge pixel's centre is covered, with a
// one-pixel linear ramp, so lines of width w cover w pixels across. Width 0 is off.
fn line_coverage(width: vec3<f32>, distance: vec3<f32>) -> vec3<f32> {
    let coverage = clamp(width * 0.5 - distance + 0.5, vec3(0.0), vec3(1.0));
    return select(vec3(0.0), coverage, width > vec3(0.0));
}

// The coverage of each class's line (of set widths `widths`) at `distance` from an edge
// pixel whose flags (width scales, 0 where not flagged) are `scale`.
fn tap_coverage(widths: vec3<f32>, scale: vec3<f32>, distance: f32) -> vec3<f32> {
    let width = max(widths * scale, min(vec3(settings.falloff.y), widths));
    return select(vec3(0.0), line_coverage(width, vec3(distance)), scale > vec3(0.0));
}

// The lines' colour at a pixel whose nearest flagged pixel of each class has the key
// `nearest` (of its squared distance): a class's line takes the accent colour where its
// nearest edge pixel is an accent one.
fn lines_colour(nearest: vec3<f32>) -> vec4<f32> {
    let coverage = line_coverage(settings.line_widths.xyz, sqrt(key_distance(nearest)));
    return coverage_colour(coverage, key_accent(nearest));
}
