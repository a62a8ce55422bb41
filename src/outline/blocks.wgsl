// Reading the edge flags in 2x2 blocks (`detect_edge_blocks`) for
// `draw_lines_from_blocks`: a block's bits (and width scales), and the nearest key
// within one pixel in bit operations on whole rows.
#define_import_path bevy_npr_ssao::outline_blocks
#import bevy_npr_ssao::outline_common::{
    NO_KEY, settings, viewport_size, tap_coverage, coverage_colour,
}

// The line pass from blocked flags reads them here (`draw_lines_from_blocks`).
@group(1) @binding(1) var edge_blocks: texture_2d<u32>;

// The texel of the 2x2 block at `block` (`detect_edge_blocks`): its flag bits and,
// with a width falloff, its pixels' width scales; none beyond the viewport.
fn block_texel(block: vec2<i32>) -> vec2<u32> {
    let blocks = (viewport_size() + 1) / 2;
    let held = all(block >= vec2(0)) && all(block < blocks);
    let texel = textureLoad(edge_blocks, clamp(block, vec2(0), blocks - 1), 0).rg;
    return select(vec2(0u), texel, held);
}

// The flag bits of the 2x2 block at `block`.
fn block_bits(block: vec2<i32>) -> u32 {
    return block_texel(block).x;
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

// Pixel `i` of a row of the window (`nibbles`: 4 flag bits a pixel, `scales`: the
// pixels' width scales, both from the window's left pixel): per class its width scale,
// 0 where the class is not flagged, and in w 1 for an accent pixel.
fn row_pixel(nibbles: u32, scales: vec4<f32>, i: u32) -> vec4<f32> {
    let nibble = (nibbles >> (4u * i)) & 0xfu;
    let flagged = (vec3(nibble) & vec3(1u, 2u, 4u)) != vec3(0u);
    return vec4(select(vec3(0.0), vec3(scales[i]), flagged), f32(nibble >> 3u));
}

// The coverage of each class's line, and the same of an accent pixel only (0 where
// not), from pixel `pixel` of a block (its flag `bits`, the block's `scales`) that is
// `offset` from the pixel drawn: as `draw_lines_direct` covers from a flagged pixel.
fn block_pixel_coverage(bits: u32, scales: vec4<f32>, pixel: u32, offset: vec2<i32>) -> array<vec3<f32>, 2> {
    let nibble = (bits >> (4u * pixel)) & 0xfu;
    let flagged = (vec3(nibble) & vec3(1u, 2u, 4u)) != vec3(0u);
    let scale = select(vec3(0.0), vec3(scales[pixel]), flagged);
    let distance = sqrt(f32(offset.x * offset.x + offset.y * offset.y));
    let covers = tap_coverage(settings.line_widths.xyz, scale, distance);
    return array(covers, covers * f32(nibble >> 3u));
}

// Per class, the largest scale of the ring's pixels (`row_pixel`s), and of its accent
// pixels in the second.
fn ring_scales(a: vec4<f32>, b: vec4<f32>, c: vec4<f32>, d: vec4<f32>) -> array<vec3<f32>, 2> {
    return array(
        max(max(a.rgb, b.rgb), max(c.rgb, d.rgb)),
        max(max(a.rgb * a.w, b.rgb * b.w), max(c.rgb * c.w, d.rgb * d.w)),
    );
}

// `draw_lines_from_blocks` at radius 1 with a width falloff, from the window's 2x2
// blocks (`texels`, row by row) and where the window starts in the first (`start`).
// The 3x3 window's pixels fall in three rings (the pixel, its sides, its corners),
// each at one distance, and a line's coverage grows with its edge pixel's scale: a
// ring covers a class as its largest scale for that class does, so three
// `tap_coverage`s instead of nine give the same floats as `draw_lines_direct`.
fn scaled_lines_within_one(texels: array<vec2<u32>, 4>, start: vec2<i32>) -> vec4<f32> {
    // The blocks' four pixel rows: flag bits (4 a pixel) and scales (8 bits a pixel),
    // pixel (i, j) of a block at nibble and byte i + 2 j.
    let nibble_rows = array(
        (texels[0].x & 0xffu) | ((texels[1].x & 0xffu) << 8u),
        ((texels[0].x >> 8u) & 0xffu) | (((texels[1].x >> 8u) & 0xffu) << 8u),
        (texels[2].x & 0xffu) | ((texels[3].x & 0xffu) << 8u),
        ((texels[2].x >> 8u) & 0xffu) | (((texels[3].x >> 8u) & 0xffu) << 8u),
    );
    let scale_rows = array(
        (texels[0].y & 0xffffu) | (texels[1].y << 16u),
        (texels[0].y >> 16u) | (texels[1].y & 0xffff0000u),
        (texels[2].y & 0xffffu) | (texels[3].y << 16u),
        (texels[2].y >> 16u) | (texels[3].y & 0xffff0000u),
    );
    // The window's rows, from its left pixel (a choice rather than an index from
    // `start`, as in `draw_lines_from_blocks`).
    let down = start.y == 1;
    let nibble_shift = 4u * u32(start.x);
    let scale_shift = 8u * u32(start.x);
    let up = select(nibble_rows[0], nibble_rows[1], down) >> nibble_shift;
    let middle = select(nibble_rows[1], nibble_rows[2], down) >> nibble_shift;
    let below = select(nibble_rows[2], nibble_rows[3], down) >> nibble_shift;
    let up_scales = unpack4x8unorm(select(scale_rows[0], scale_rows[1], down) >> scale_shift);
    let middle_scales = unpack4x8unorm(select(scale_rows[1], scale_rows[2], down) >> scale_shift);
    let below_scales = unpack4x8unorm(select(scale_rows[2], scale_rows[3], down) >> scale_shift);
    let centre = row_pixel(middle, middle_scales, 1u);
    let sides = ring_scales(
        row_pixel(up, up_scales, 1u), row_pixel(middle, middle_scales, 0u),
        row_pixel(middle, middle_scales, 2u), row_pixel(below, below_scales, 1u),
    );
    let corners = ring_scales(
        row_pixel(up, up_scales, 0u), row_pixel(up, up_scales, 2u),
        row_pixel(below, below_scales, 0u), row_pixel(below, below_scales, 2u),
    );
    let widths = settings.line_widths.xyz;
    let coverage = max(
        max(tap_coverage(widths, centre.rgb, 0.0), tap_coverage(widths, sides[0], 1.0)),
        tap_coverage(widths, corners[0], sqrt(2.0)),
    );
    let accent_coverage = max(
        max(tap_coverage(widths, centre.rgb * centre.w, 0.0), tap_coverage(widths, sides[1], 1.0)),
        tap_coverage(widths, corners[1], sqrt(2.0)),
    );
    return coverage_colour(coverage, accent_coverage >= coverage);
}
