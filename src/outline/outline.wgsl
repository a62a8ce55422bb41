// Stage 6: outlines. An entry point per pass (see outline/mod.rs and lines.rs for which
// a view runs): edge flags, distances along rows, and lines from those distances or
// straight from the flags.
#import bevy_npr_ssao::prepass::{
    view, is_sky, linear_depth_from_device, view_position, view_step, ndc_of_pixel, prepass_depth,
    world_normal, view_normal, prepass_normal_texel, normal_of_texel, mark_of_texel,
}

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

// The row-distance pass and the direct line pass read the edge flags, the separable
// line pass the row distances.
@group(1) @binding(0) var input: texture_2d<f32>;
// The line pass from blocked flags reads them here (`draw_lines_from_blocks`).
@group(1) @binding(1) var edge_blocks: texture_2d<u32>;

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

fn depth_at(local: vec2<i32>) -> f32 {
    let texel = vec2<i32>(view.viewport.xy) + clamp(local, vec2(0), viewport_size() - 1);
    return linear_depth_from_device(textureLoad(prepass_depth, texel, 0));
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

// How much farther `next` (the tap one step away) is than the plane through this
// pixel (`centre`) and `behind` (one step the other way) predicts, relative to this
// pixel's depth (0.1 = 10 % farther). Zero on any plane, however grazing; large where a
// surface ends in front of another.
fn farther_jump(centre: vec2<f32>, next: vec2<f32>, behind: vec2<f32>) -> f32 {
    if is_outside(next.x) {
        return 0.0;
    }
    if is_sky(next.x) {
        return SKY_JUMP;
    }
    let behind_surface = !is_outside(behind.x) && !is_sky(behind.x);
    let predicted = select(centre.y, 2.0 * centre.y - behind.y, behind_surface);
    let jump = (predicted - next.y) / max(abs(centre.y), 1e-30);
    // 1/d falls with distance, d grows.
    return clamp(select(-jump, jump, is_perspective()), -SKY_JUMP, SKY_JUMP);
}

// (ridge, valley) flags of the crease between this pixel (`local`) and its neighbour
// one step along `axis` (its tap and normal texel, and the tap one more step on), and 1
// in z if the neighbour is an accent surface: `jump` is `farther_jump` from here to the
// neighbour. A crease belongs to both its sides: none where either is hidden (this
// pixel's own mark is tested by the caller). Normals stay in world space: the crease's
// angle and whether the normals spread apart along the surface do not depend on the
// frame they are told in. The cheap tests come first: on most pixels the normals agree
// and the positions are never needed.
fn crease(
    local: vec2<i32>, axis: vec2<i32>, centre: vec2<f32>, normal: vec3<f32>, jump: f32,
    other_tap: vec2<f32>, other_texel: vec4<f32>, beyond_tap: vec2<f32>,
) -> vec3<f32> {
    // A depth jump between the two is a silhouette, not a crease.
    let jump_limit = settings.edge_thresholds.x;
    if is_outside(other_tap.x) || is_sky(other_tap.x) || abs(jump) > jump_limit {
        return vec3(0.0);
    }
    let other = local + axis;
    let other_mark = line_mark(other, other_tap.x, other_texel);
    if other_mark == #{MARK_HIDDEN}u {
        return vec3(0.0);
    }
    let other_normal = normal_of_texel(other_texel);
    let cosine = dot(normal, other_normal);
    let sharp = vec2(settings.line_widths.y > 0.0, settings.line_widths.z > 0.0)
        & (vec2(cosine) < settings.edge_thresholds.yz);
    if !any(sharp) || abs(farther_jump(other_tap, centre, beyond_tap)) > jump_limit {
        return vec3(0.0);
    }
#ifdef MERGED_CREASES
    // Ridges and valleys are styled alike: one class, drawn as ridges, and no need to
    // tell convex from concave (about a fifth of this pass's time on the statue).
    let flags = vec2(1.0, 0.0);
#else
    let step = view_step(vec2<f32>(local), vec2<f32>(axis), vec2<f32>(viewport_size()), centre.x, other_tap.x);
    let w = view.world_from_view;
    let along = mat3x3(w[0].xyz, w[1].xyz, w[2].xyz) * step;
    // Convex when the normals spread apart along the surface.
    let convex = dot(other_normal - normal, along) > 0.0;
    let flags = select(vec2(0.0), vec2(1.0), sharp & vec2(convex, !convex));
#endif
    return vec3(flags, select(0.0, 1.0, other_mark == #{MARK_ACCENT}u && any(flags > vec2(0.5))));
}

// A pixel's outline mark: its material's (`mark_of_texel` of its normal prepass texel
// `encoded`: MARK_ACCENT, MARK_HIDDEN or a drawn one), or hidden where the visible
// surface is an `EntityOutline::Hidden` mesh. `depth` is the pixel's linear depth.
fn line_mark(local: vec2<i32>, depth: f32, encoded: vec4<f32>) -> u32 {
#ifdef ENTITY_MASK
    if entity_hidden(local, depth) {
        return #{MARK_HIDDEN}u;
    }
#endif
    return mark_of_texel(encoded);
}

#ifdef ENTITY_MASK
// The entity mask (`outline/entity`) is the edge pass's group 1, bound only for views
// that draw a hidden mesh into it; it is the target's size, as the prepass.
fn mask_slot(local: vec2<i32>) -> u32 {
    let texel = vec2<i32>(view.viewport.xy) + clamp(local, vec2(0), viewport_size() - 1);
    return u32(round(textureLoad(input, texel, 0).r * 255.0));
}

// Under MSAA the prepass is read at sample 0, up to half a pixel from the centre the
// mask was drawn at, so an edge pixel may show a hidden mesh's surface where the mask
// just missed it: a neighbour in the mask on the same surface (no silhouette's depth
// jump between them) stands for it.
fn hidden_beside(local: vec2<i32>, offset: vec2<i32>, depth: f32) -> bool {
    let other = local + offset;
    return inside(other) && mask_slot(other) == #{HIDDEN_SLOT}u
        && abs(depth_at(other) - depth) < settings.edge_thresholds.x * depth;
}

fn entity_hidden(local: vec2<i32>, depth: f32) -> bool {
    if mask_slot(local) == #{HIDDEN_SLOT}u {
        return true;
    }
#ifdef MULTISAMPLED
    return hidden_beside(local, vec2(1, 0), depth) || hidden_beside(local, vec2(-1, 0), depth)
        || hidden_beside(local, vec2(0, 1), depth) || hidden_beside(local, vec2(0, -1), depth);
#else
    return false;
#endif
}
#endif

// What one pixel's edge flags are found from: its depth and the depths of its four
// neighbours and one step beyond the right and lower ones (each a `tap`), and the
// normal prepass texels of the pixel and of the neighbours right of and below it.
struct EdgeTaps {
    centre: vec2<f32>,
    right: vec2<f32>,
    left: vec2<f32>,
    down: vec2<f32>,
    up: vec2<f32>,
    beyond_right: vec2<f32>,
    beyond_down: vec2<f32>,
    texel: vec4<f32>,
    right_texel: vec4<f32>,
    down_texel: vec4<f32>,
}

// The normal prepass texel of a pixel (clamped into the viewport: a neighbour beyond it
// is `OUTSIDE`, and its texel is never used).
fn normal_texel(local: vec2<i32>) -> vec4<f32> {
    return prepass_normal_texel(vec2<i32>(view.viewport.xy) + clamp(local, vec2(0), viewport_size() - 1));
}

// A pixel's (silhouette, ridge, valley) flags and accent bit, from its taps. A
// silhouette is flagged on the nearer side only and a crease on one side only, so every
// edge is one pixel wide before widening.
fn pixel_edges(local: vec2<i32>, taps: EdgeTaps) -> vec4<f32> {
    let centre = taps.centre;
    let mark = line_mark(local, centre.x, taps.texel);
    if is_sky(centre.x) || mark == #{MARK_HIDDEN}u {
        return vec4(0.0);
    }
    let jump_right = farther_jump(centre, taps.right, taps.left);
    let jump_down = farther_jump(centre, taps.down, taps.up);
    var silhouette = 0.0;
    if settings.line_widths.x > 0.0 {
        let jumps = vec4(
            jump_right, farther_jump(centre, taps.left, taps.right),
            jump_down, farther_jump(centre, taps.up, taps.down),
        );
        silhouette = select(0.0, 1.0, any(jumps > vec4(settings.edge_thresholds.x)));
    }
    // (ridge, valley, beside an accent surface) of both creases.
    var creases = vec3(0.0);
    if settings.line_widths.y > 0.0 || settings.line_widths.z > 0.0 {
        let normal = normal_of_texel(taps.texel);
        creases = max(
            crease(local, vec2(1, 0), centre, normal, jump_right, taps.right, taps.right_texel, taps.beyond_right),
            crease(local, vec2(0, 1), centre, normal, jump_down, taps.down, taps.down_texel, taps.beyond_down),
        );
    }
    let flags = vec3(silhouette, creases.xy);
    // A flag is this pixel's width scale (1 without falloff; at least 1/255, so a
    // flagged pixel never reads 0). Alpha: a flagged pixel of an accent surface, or a
    // crease beside one.
    let scale = select(1.0, clamp(settings.falloff.x / centre.x, 1.0 / 255.0, 1.0), settings.falloff.x > 0.0);
    let accent = (mark == #{MARK_ACCENT}u && any(flags > vec3(0.5))) || creases.z > 0.5;
    return vec4(flags * scale, select(0.0, 1.0, accent));
}

// Pass 1, into a viewport-sized texture: `pixel_edges` of each pixel, from five depths
// (this pixel and its four neighbours), two more beyond the right and lower ones, and
// the normals of this pixel and the ones right of and below it.
@fragment
fn detect_edges(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let local = vec2<i32>(floor(position.xy));
    let taps = EdgeTaps(
        tap(local),
        tap(local + vec2(1, 0)),
        tap(local - vec2(1, 0)),
        tap(local + vec2(0, 1)),
        tap(local - vec2(0, 1)),
        tap(local + vec2(2, 0)),
        tap(local + vec2(0, 2)),
        normal_texel(local),
        normal_texel(local + vec2(1, 0)),
        normal_texel(local + vec2(0, 1)),
    );
    return pixel_edges(local, taps);
}

// The depth taps a 2x2 block's pixels read, from its first pixel (0, 0): the block,
// the pixels around it but the corners, and one more step right of and below it.
struct BlockTaps {
    // Rows 0 and 1, columns -1 to 3.
    row0: array<vec2<f32>, 5>,
    row1: array<vec2<f32>, 5>,
    // Columns 0 and 1 at rows -1, 2 and 3.
    column0: array<vec2<f32>, 3>,
    column1: array<vec2<f32>, 3>,
}

// The normal prepass texels of a 2x2 block and of the pixels right of and below it:
// rows 0 and 1 at columns 0 to 2, and row 2 at columns 0 and 1.
struct BlockTexels {
    row0: array<vec4<f32>, 3>,
    row1: array<vec4<f32>, 3>,
    row2: array<vec4<f32>, 2>,
}

// The 4 flag bits (silhouette, ridge, valley, accent) of pixel `at` of the block at
// `origin`, from the block's taps: `pixel_edges` of the same taps as `detect_edges`
// reads. `at` is a constant at every call, so the taps' indices are too once the call
// is inlined (a dynamic index into a value array may spill it to memory).
fn block_pixel_bits(origin: vec2<i32>, at: vec2<i32>, taps: BlockTaps, texels: BlockTexels) -> u32 {
    let rows = array(taps.row0, taps.row1);
    let columns = array(taps.column0, taps.column1);
    let normals = array(texels.row0, texels.row1, array(texels.row2[0], texels.row2[1], vec4(0.0)));
    let row = rows[at.y];
    let column = columns[at.x];
    let local = origin + at;
    let flags = pixel_edges(local, EdgeTaps(
        row[at.x + 1],
        row[at.x + 2],
        row[at.x],
        select(column[1], rows[1][at.x + 1], at.y == 0),
        select(rows[0][at.x + 1], column[0], at.y == 0),
        row[at.x + 3],
        column[at.y + 1],
        normals[at.y][at.x],
        normals[at.y][at.x + 1],
        normals[at.y + 1][at.x],
    ));
    let bits = dot(select(vec4(0u), vec4(1u, 2u, 4u, 8u), flags > vec4(0.5)), vec4(1u));
    return select(0u, bits, inside(local));
}

// Pass 1 for lines drawn straight from binary flags (`LineSource::EdgeBlocks` in
// pipeline.rs): one fragment per 2x2 block of pixels, into a texture of half the
// viewport's size on each axis. The four pixels share their reads: 16 depths and 8
// normal texels for the block, against up to 28 and 12 for four `detect_edges`
// fragments on creases.
// Each pixel's flags are `pixel_edges` of the same taps, bit for bit: 4 bits a pixel,
// pixel (i, j) of the block at bit 4 (i + 2 j); a pixel beyond the viewport (an odd
// size) has none.
@fragment
fn detect_edge_blocks(@builtin(position) position: vec4<f32>) -> @location(0) vec4<u32> {
    let origin = 2 * vec2<i32>(floor(position.xy));
    let row = origin.y;
    let column = origin.x;
    let taps = BlockTaps(
        array(
            tap(vec2(column - 1, row)), tap(vec2(column, row)), tap(vec2(column + 1, row)),
            tap(vec2(column + 2, row)), tap(vec2(column + 3, row)),
        ),
        array(
            tap(vec2(column - 1, row + 1)), tap(vec2(column, row + 1)), tap(vec2(column + 1, row + 1)),
            tap(vec2(column + 2, row + 1)), tap(vec2(column + 3, row + 1)),
        ),
        array(tap(vec2(column, row - 1)), tap(vec2(column, row + 2)), tap(vec2(column, row + 3))),
        array(tap(vec2(column + 1, row - 1)), tap(vec2(column + 1, row + 2)), tap(vec2(column + 1, row + 3))),
    );
    let texels = BlockTexels(
        array(normal_texel(origin), normal_texel(origin + vec2(1, 0)), normal_texel(origin + vec2(2, 0))),
        array(normal_texel(origin + vec2(0, 1)), normal_texel(origin + vec2(1, 1)), normal_texel(origin + vec2(2, 1))),
        array(normal_texel(origin + vec2(0, 2)), normal_texel(origin + vec2(1, 2))),
    );
    let bits = block_pixel_bits(origin, vec2(0, 0), taps, texels)
        | block_pixel_bits(origin, vec2(1, 0), taps, texels) << 4u
        | block_pixel_bits(origin, vec2(0, 1), taps, texels) << 8u
        | block_pixel_bits(origin, vec2(1, 1), taps, texels) << 12u;
    return vec4(bits, 0u, 0u, 0u);
}

// The (silhouette, ridge, valley) flags pass 1 wrote, at `texel` clamped into the
// viewport. A search may clamp: the border pixel it reads instead is also in its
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

// Pass 2: per class, the key (distance along the row and accent bit) of the nearest
// flagged pixel, over 255.
@fragment
fn horizontal_distance(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let local = vec2<i32>(floor(position.xy));
    // A constant trip count (see `OutlinePass` in lines.rs).
    let radius = #{SEARCH_RADIUS};
    var nearest = vec3(NO_EDGE);
    for (var dx = -radius; dx <= radius; dx++) {
        // Flagged or not: this pass keeps set widths (see `WidthFalloff`).
        let flagged = step(vec4(0.5 / 255.0), edge_flags(local + vec2(dx, 0)));
        nearest = min(nearest, edge_key(f32(abs(dx)), flagged));
    }
    // Keys up to 65 (distances up to 32), 255 for none: exact in the 8-bit texture.
    return vec4(min(nearest, vec3(NO_EDGE)) / NO_EDGE, 1.0);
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

// Pass 3 after pass 2, onto the main texture (premultiplied alpha blending): per class,
// the Euclidean distance to the nearest flagged pixel from the rows' distances.
@fragment
fn draw_lines(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let local = vec2<i32>(floor(position.xy - view.viewport.xy));
    // A constant trip count (see `OutlinePass` in lines.rs).
    let radius = #{SEARCH_RADIUS};
    let height = viewport_size().y;
    var nearest = vec3(NO_KEY);
    for (var dy = -radius; dy <= radius; dy++) {
        let y = local.y + dy;
        if y < 0 || y >= height {
            continue;
        }
        let row = round(textureLoad(input, vec2(local.x, y), 0).rgb * NO_EDGE);
        let dx = key_distance(row);
        // The row's accent bit carried over to the squared distance's key.
        nearest = min(nearest, 2.0 * (dx * dx + f32(dy * dy)) + (row - 2.0 * dx));
    }
    return lines_colour(nearest);
}

// Passes 2 and 3 in one for narrow lines (or any with a width falloff), straight from
// the edge flags: (2r + 1)^2 reads instead of 2 (2r + 1) reads and a pass. With a
// falloff every flagged pixel within the radius covers by its own width; without, the
// nearest flagged pixel decides (the same coverage, in less arithmetic).
@fragment
fn draw_lines_direct(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let local = vec2<i32>(floor(position.xy - view.viewport.xy));
    let radius = #{SEARCH_RADIUS};
#ifdef WIDTH_FALLOFF
    var coverage = vec3(0.0);
    var accent_coverage = vec3(0.0);
    for (var dy = -radius; dy <= radius; dy++) {
        for (var dx = -radius; dx <= radius; dx++) {
            let flags = edge_flags(local + vec2(dx, dy));
            let covers = tap_coverage(settings.line_widths.xyz, flags.rgb, sqrt(f32(dx * dx + dy * dy)));
            coverage = max(coverage, covers);
            accent_coverage = max(accent_coverage, covers * flags.a);
        }
    }
    return coverage_colour(coverage, accent_coverage >= coverage);
#else
    var nearest = vec3(NO_KEY);
    for (var dy = -radius; dy <= radius; dy++) {
        for (var dx = -radius; dx <= radius; dx++) {
            let flags = edge_flags(local + vec2(dx, dy));
            nearest = min(nearest, edge_key(f32(dx * dx + dy * dy), flags));
        }
    }
    return lines_colour(nearest);
#endif
}

// The flag bits of the 2x2 block at `block` (`detect_edge_blocks`), none beyond the
// viewport.
fn block_bits(block: vec2<i32>) -> u32 {
    let blocks = (viewport_size() + 1) / 2;
    let held = all(block >= vec2(0)) && all(block < blocks);
    let bits = textureLoad(edge_blocks, clamp(block, vec2(0), blocks - 1), 0).r;
    return select(0u, bits, held);
}

// `row` (3 pixels of 4 flag bits, the first lowest) with only its accent pixels' bits.
fn accent_pixels(row: u32) -> u32 {
    return row & (((row >> 3u) & 0x111u) * 0xfu);
}

// The key of the nearest flagged pixel of each class (as `edge_key`), among pixels
// `squared` away whose flag bits are ORed in `flags` (`accent_flags`: of the accent
// ones).
fn ring_key(flags: u32, accent_flags: u32, squared: u32) -> vec3<u32> {
    let classes = vec3(1u, 2u, 4u);
    let accent = select(vec3(0u), vec3(1u), (vec3(accent_flags) & classes) != vec3(0u));
    return select(vec3(u32(NO_KEY)), vec3(2u * squared + 1u) - accent, (vec3(flags) & classes) != vec3(0u));
}

// `draw_lines_from_blocks` at radius 1 (the default widths): the 3x3 window's pixels
// fall in three rings, the pixel itself, its four sides and its four corners, each at
// one distance. The nearest key of a class is that of the first ring where any of its
// pixels has the class's bit (an accent one if any of those is): the same key as of
// the nearest pixel, in bit operations on whole rows. `up`, `middle` and `down` are the
// window's rows, 4 bits a pixel from its left pixel.
fn nearest_within_one(up: u32, middle: u32, down: u32) -> vec3<u32> {
    let sides = middle | (middle >> 8u) | (up >> 4u) | (down >> 4u);
    let corners = up | (up >> 8u) | down | (down >> 8u);
    let a_up = accent_pixels(up);
    let a_middle = accent_pixels(middle);
    let a_down = accent_pixels(down);
    return min(
        min(
            ring_key((middle >> 4u) & 0xfu, (a_middle >> 4u) & 0xfu, 0u),
            ring_key(sides & 0xfu, (a_middle | (a_middle >> 8u) | (a_up >> 4u) | (a_down >> 4u)) & 0xfu, 1u),
        ),
        ring_key(corners & 0xfu, (a_up | (a_up >> 8u) | a_down | (a_down >> 8u)) & 0xfu, 2u),
    );
}

// Passes 2 and 3 in one, from pass 1's flags in 2x2 blocks (`detect_edge_blocks`): the
// (r + 1)^2 blocks that hold the (2r + 1)^2 window (4 reads instead of 9 at the default
// widths), each pixel of the window keyed as in `draw_lines_direct`, in integers. A
// pixel beyond the viewport has no flags, where `draw_lines_direct` reads a border
// pixel instead (also in the window, and nearer): the nearest key is the same.
@fragment
fn draw_lines_from_blocks(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let local = vec2<i32>(floor(position.xy - view.viewport.xy));
    let radius = #{SEARCH_RADIUS};
    // The window's first pixel, its block, and where it starts in that block.
    let corner = local - vec2(radius);
    let first = corner >> vec2(1u);
    let start = corner & vec2(1);
    // The pixel rows of the blocks, 4 bits a pixel from the first block's left pixel.
    var rows: array<u32, 2 * (#{SEARCH_RADIUS} + 1)>;
    for (var by = 0; by <= radius; by++) {
        var upper = 0u;
        var lower = 0u;
        for (var bx = 0; bx <= radius; bx++) {
            let bits = block_bits(first + vec2(bx, by));
            upper |= (bits & 0xffu) << (8u * u32(bx));
            lower |= ((bits >> 8u) & 0xffu) << (8u * u32(bx));
        }
        rows[2 * by] = upper;
        rows[2 * by + 1] = lower;
    }
#if SEARCH_RADIUS == 1
    {
        let row = array(
            select(rows[0], rows[1], start.y == 1) >> (4u * u32(start.x)),
            select(rows[1], rows[2], start.y == 1) >> (4u * u32(start.x)),
            select(rows[2], rows[3], start.y == 1) >> (4u * u32(start.x)),
        );
        return lines_colour(vec3<f32>(nearest_within_one(row[0], row[1], row[2])));
    }
#else
    var nearest = vec3(u32(NO_KEY));
    for (var dy = -radius; dy <= radius; dy++) {
        // This row of the window: one of two rows, as the window starts in its block
        // (a choice rather than an index from `start`; the loop index is a constant
        // only once the compiler unrolls the loop).
        let at = dy + radius;
        let row = select(rows[at], rows[at + 1], start.y == 1) >> (4u * u32(start.x));
        for (var dx = -radius; dx <= radius; dx++) {
            let nibble = (row >> (4u * u32(dx + radius))) & 0xfu;
            // `edge_key`: twice the squared distance, plus 1 unless an accent pixel.
            let key = u32(2 * (dx * dx + dy * dy) + 1) - (nibble >> 3u);
            let flagged = (vec3(nibble) & vec3(1u, 2u, 4u)) != vec3(0u);
            nearest = min(nearest, select(vec3(u32(NO_KEY)), vec3(key), flagged));
        }
    }
    return lines_colour(vec3<f32>(nearest));
#endif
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
// `Facing`'s two floats. Binding 1, so it never meets `input`'s type.
@group(1) @binding(1) var facing_input: texture_2d<u32>;

// Pass 1b of suggestive contours, into an Rg32Uint texture: every pixel's `facing`,
// computed once (the flag pass reads 17 of them a pixel).
@fragment
fn facing_ratio(@builtin(position) position: vec4<f32>) -> @location(0) vec4<u32> {
    let f = facing(vec2<i32>(floor(position.xy)));
    return vec4(bitcast<u32>(f.n_dot_v), bitcast<u32>(f.depth), 0u, 0u);
}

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
// `min_dip`, all five taps on one smooth surface (each pair's depths on the line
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

// Pass 1c (`Outlines::suggestive`), into an Rg8Unorm texture: the suggestive-contour
// flag (the pixel's width scale, as the other classes') and the accent bit, where the
// pixel `dips` along one of four directions.
@fragment
fn detect_suggestive(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let local = vec2<i32>(floor(position.xy));
    let mark = line_mark(local, depth_at(local), prepass_normal_texel(vec2<i32>(view.viewport.xy) + local));
    let centre = stored_facing(local);
    if centre.n_dot_v > 1.5 || mark == #{MARK_HIDDEN}u {
        return vec4(0.0);
    }
    let reach = i32(settings.suggestive.z);
    let flagged = dips(local, vec2(1, 0), centre, reach) || dips(local, vec2(0, 1), centre, reach)
        || dips(local, vec2(1, 1), centre, reach) || dips(local, vec2(1, -1), centre, reach);
    // The linear depth back from `screen_linear`'s (1/d under a perspective projection).
    let depth = select(centre.depth, 1.0 / max(centre.depth, 1e-30), is_perspective());
    let scale = select(1.0, clamp(settings.falloff.x / depth, 1.0 / 255.0, 1.0), settings.falloff.x > 0.0);
    return vec4(select(0.0, scale, flagged), select(0.0, 1.0, flagged && mark == #{MARK_ACCENT}u), 0.0, 1.0);
}

// Pass 3b, onto the main texture before the other lines: suggestive contours from
// their flags, each flagged pixel within the radius covering by its own width.
@fragment
fn draw_suggestive_lines(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let local = vec2<i32>(floor(position.xy - view.viewport.xy));
    let radius = #{SEARCH_RADIUS};
    let width = vec3(settings.suggestive.x, 0.0, 0.0);
    var coverage = 0.0;
    var accent_coverage = 0.0;
    for (var dy = -radius; dy <= radius; dy++) {
        for (var dx = -radius; dx <= radius; dx++) {
            let flags = edge_flags(local + vec2(dx, dy));
            let covers = tap_coverage(width, vec3(flags.r, 0.0, 0.0), sqrt(f32(dx * dx + dy * dy))).x;
            coverage = max(coverage, covers);
            accent_coverage = max(accent_coverage, covers * flags.g);
        }
    }
    let colour = select(settings.suggestive_color, settings.accent_color, accent_coverage >= coverage && coverage > 0.0);
    return under(vec4(0.0), colour, coverage);
}
