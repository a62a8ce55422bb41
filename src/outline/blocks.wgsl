// Reading the edge flags in 2x2 blocks (`detect_edge_blocks`) for
// `draw_lines_from_blocks`: a block's bits, and the nearest key within one pixel in
// bit operations on whole rows.
#define_import_path bevy_npr_ssao::outline_blocks
#import bevy_npr_ssao::outline_common::{NO_KEY, viewport_size}

// The line pass from blocked flags reads them here (`draw_lines_from_blocks`).
@group(1) @binding(1) var edge_blocks: texture_2d<u32>;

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
