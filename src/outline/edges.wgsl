// The edge flags of one pixel (`pixel_edges`: silhouette, ridge, valley, accent) and
// of a 2x2 block's pixels from the block's shared taps (`block_pixel_flags`), with the
// outline marks and the entity mask that leave pixels unflagged.
#define_import_path bevy_npr_ssao::outline_edges
#import bevy_npr_ssao::prepass::{
    view, is_sky, view_step, prepass_normal_texel, normal_of_texel, mark_of_texel,
}
#import bevy_npr_ssao::outline_common::{
    settings, input, SKY_JUMP, viewport_size, inside, target_texel, depth_at, is_perspective,
    is_outside,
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
// The entity mask (`outline/entity`) is group 1's `input` of the edge and suggestive
// flag passes, bound only for views that draw a hidden mesh into it; it is the target's
// size, as the prepass.
fn mask_slot(local: vec2<i32>) -> u32 {
    return u32(round(textureLoad(input, target_texel(local), 0).r * 255.0));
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
    return prepass_normal_texel(target_texel(local));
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

// The depth taps a 2x2 block's pixels read, from its first pixel (0, 0): the block,
// the pixels around it but the corners, and one more step right of and below it.
struct BlockTaps {
    // Rows 0 and 1, columns -1 to 3. (No field name ends in a digit: naga_oil refuses
    // such names in an imported module.)
    first_row: array<vec2<f32>, 5>,
    second_row: array<vec2<f32>, 5>,
    // Columns 0 and 1 at rows -1, 2 and 3.
    first_column: array<vec2<f32>, 3>,
    second_column: array<vec2<f32>, 3>,
}

// The normal prepass texels of a 2x2 block and of the pixels right of and below it:
// rows 0 and 1 at columns 0 to 2, and row 2 at columns 0 and 1.
struct BlockTexels {
    first_row: array<vec4<f32>, 3>,
    second_row: array<vec4<f32>, 3>,
    third_row: array<vec4<f32>, 2>,
}

// The flags of pixel `at` of the block at `origin` (`pixel_edges`, none beyond the
// viewport), from the block's taps: the same taps as `detect_edges` reads. `at` is a
// constant at every call, so the taps' indices are too once the call is inlined (a
// dynamic index into a value array may spill it to memory).
fn block_pixel_flags(origin: vec2<i32>, at: vec2<i32>, taps: BlockTaps, texels: BlockTexels) -> vec4<f32> {
    let rows = array(taps.first_row, taps.second_row);
    let columns = array(taps.first_column, taps.second_column);
    let normals = array(texels.first_row, texels.second_row, array(texels.third_row[0], texels.third_row[1], vec4(0.0)));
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
    return select(vec4(0.0), flags, inside(local));
}

// A pixel's 4 flag bits (silhouette, ridge, valley, accent) from its `pixel_edges`:
// a class is flagged where its width scale is above 0 (at least 1/255 when flagged).
fn flag_bits(flags: vec4<f32>) -> u32 {
    return dot(select(vec4(0u), vec4(1u, 2u, 4u, 8u), flags > vec4(0.0)), vec4(1u));
}

// A pixel's width scale from its `pixel_edges`: each flagged class holds it, the others
// 0 (0 where none is flagged).
fn width_scale(flags: vec4<f32>) -> f32 {
    return max(flags.r, max(flags.g, flags.b));
}

// `pack4x8unorm`, which is GLSL ES 3.1 and so not in WebGL2: each value rounded to 8
// bits as an `Rgba8Unorm` target stores it, the first in the lowest byte.
fn pack_unorm_bytes(values: vec4<f32>) -> u32 {
    let bytes = vec4<u32>(floor(clamp(values, vec4(0.0), vec4(1.0)) * 255.0 + 0.5));
    return bytes.x | (bytes.y << 8u) | (bytes.z << 16u) | (bytes.w << 24u);
}
