// Stage 6: outlines. An entry point per pass (`LineSource` in pipeline.rs says which a
// view runs, lines.rs runs them): edge flags (a pixel or a 2x2 block a texel), distances
// along rows, and lines from those distances or straight from the flags; and the
// suggestive contours' passes.
#import bevy_npr_ssao::prepass::view
#import bevy_npr_ssao::outline_common::{
    settings, input, NO_EDGE, NO_KEY, viewport_size, depth_at, is_perspective, tap,
    edge_flags, edge_key, key_distance, under, coverage_colour, tap_coverage, lines_colour,
}
#import bevy_npr_ssao::outline_edges::{
    EdgeTaps, BlockTaps, BlockTexels, line_mark, normal_texel, pixel_edges, block_pixel_flags,
    flag_bits, width_scale, pack_unorm_bytes,
}
#import bevy_npr_ssao::outline_blocks::{
    block_texel, block_bits, nearest_within_one, scaled_lines_within_one, block_pixel_coverage,
}
#import bevy_npr_ssao::outline_suggestive::{facing, stored_facing, dips}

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

// Pass 1 for lines drawn straight from flags in blocks (`LineSource::EdgeBlocks` in
// pipeline.rs): one fragment per 2x2 block of pixels, into a texture of half the
// viewport's size on each axis. The four pixels share their reads: 16 depths and 8
// normal texels for the block, against up to 28 and 12 for four `detect_edges`
// fragments on creases.
// Each pixel's flags are `pixel_edges` of the same taps, bit for bit: 4 bits a pixel,
// pixel (i, j) of the block at bit 4 (i + 2 j); a pixel beyond the viewport (an odd
// size) has none. With `WIDTH_FALLOFF`, green holds each pixel's width scale in byte
// i + 2 j, rounded to 8 bits as `detect_edges`'s `Rgba8Unorm` target rounds it.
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
    let flags = array(
        block_pixel_flags(origin, vec2(0, 0), taps, texels),
        block_pixel_flags(origin, vec2(1, 0), taps, texels),
        block_pixel_flags(origin, vec2(0, 1), taps, texels),
        block_pixel_flags(origin, vec2(1, 1), taps, texels),
    );
    let bits = flag_bits(flags[0]) | flag_bits(flags[1]) << 4u | flag_bits(flags[2]) << 8u
        | flag_bits(flags[3]) << 12u;
#ifdef WIDTH_FALLOFF
    let scales = vec4(width_scale(flags[0]), width_scale(flags[1]), width_scale(flags[2]), width_scale(flags[3]));
    return vec4(bits, pack_unorm_bytes(scales), 0u, 0u);
#else
    return vec4(bits, 0u, 0u, 0u);
#endif
}

// Pass 2: per class, the key (distance along the row and accent bit) of the nearest
// flagged pixel, over 255.
@fragment
fn horizontal_distance(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let local = vec2<i32>(floor(position.xy));
    // A constant trip count (see `OutlinePass` in pipeline.rs).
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

// Pass 3 after pass 2, onto the main texture (premultiplied alpha blending): per class,
// the Euclidean distance to the nearest flagged pixel from the rows' distances.
@fragment
fn draw_lines(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let local = vec2<i32>(floor(position.xy - view.viewport.xy));
    // A constant trip count (see `OutlinePass` in pipeline.rs).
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

// Passes 2 and 3 in one for narrow lines (or any up to 16 px with a width falloff), straight from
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

// Passes 2 and 3 in one, from pass 1's flags in 2x2 blocks (`detect_edge_blocks`): the
// (r + 1)^2 blocks that hold the (2r + 1)^2 window (4 reads instead of 9 at the default
// widths), each pixel of the window keyed as in `draw_lines_direct`, in integers (or,
// with `WIDTH_FALLOFF`, covering by its own width as there). A pixel beyond the
// viewport has no flags, where `draw_lines_direct` reads a border pixel instead (also
// in the window, and nearer): the nearest key, and the most coverage, are the same.
@fragment
fn draw_lines_from_blocks(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let local = vec2<i32>(floor(position.xy - view.viewport.xy));
    let radius = #{SEARCH_RADIUS};
    // The window's first pixel, its block, and where it starts in that block.
    let corner = local - vec2(radius);
    let first = corner >> vec2(1u);
#ifdef WIDTH_FALLOFF
#if SEARCH_RADIUS == 1
    let start = corner & vec2(1);
    let texels = array(
        block_texel(first), block_texel(first + vec2(1, 0)),
        block_texel(first + vec2(0, 1)), block_texel(first + vec2(1, 1)),
    );
    // Most pixels have no flagged pixel near: no line (what `coverage_colour` gives
    // for no coverage), and none of the work below.
    if (texels[0].x | texels[1].x | texels[2].x | texels[3].x) == 0u {
        return vec4(0.0);
    }
    return scaled_lines_within_one(texels, start);
#else
    // The blocks' pixels outside the window are r + 1 away along a row or a column,
    // where no line of width up to 2r covers (`line_coverage`): every pixel of every
    // block is taken. The blocks are read first, and a pixel with no flagged pixel near
    // (most) draws no line.
    const BLOCKS = #{SEARCH_RADIUS} + 1;
    var texels: array<vec2<u32>, BLOCKS * BLOCKS>;
    var flagged = 0u;
    for (var i = 0; i < BLOCKS * BLOCKS; i++) {
        texels[i] = block_texel(first + vec2(i % BLOCKS, i / BLOCKS));
        flagged |= texels[i].x;
    }
    if flagged == 0u {
        return vec4(0.0);
    }
    var coverage = vec3(0.0);
    var accent_coverage = vec3(0.0);
    for (var i = 0; i < BLOCKS * BLOCKS; i++) {
        let texel = texels[i];
        let scales = unpack4x8unorm(texel.y);
        // The block's first pixel from this one.
        let offset = 2 * (first + vec2(i % BLOCKS, i / BLOCKS)) - local;
        let covers = array(
            block_pixel_coverage(texel.x, scales, 0u, offset),
            block_pixel_coverage(texel.x, scales, 1u, offset + vec2(1, 0)),
            block_pixel_coverage(texel.x, scales, 2u, offset + vec2(0, 1)),
            block_pixel_coverage(texel.x, scales, 3u, offset + vec2(1, 1)),
        );
        coverage = max(coverage, max(max(covers[0][0], covers[1][0]), max(covers[2][0], covers[3][0])));
        accent_coverage = max(
            accent_coverage,
            max(max(covers[0][1], covers[1][1]), max(covers[2][1], covers[3][1])),
        );
    }
    return coverage_colour(coverage, accent_coverage >= coverage);
#endif
#else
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
#endif
}

// Pass 1b of suggestive contours, into an Rg32Uint texture: every pixel's `facing`,
// computed once (the flag pass reads 17 of them a pixel).
@fragment
fn facing_ratio(@builtin(position) position: vec4<f32>) -> @location(0) vec4<u32> {
    let f = facing(vec2<i32>(floor(position.xy)));
    return vec4(bitcast<u32>(f.n_dot_v), bitcast<u32>(f.depth), 0u, 0u);
}

// Pass 1c (`Outlines::suggestive`), into an Rg8Unorm texture: the suggestive-contour
// flag (the pixel's width scale, as the other classes') and the accent bit, where the
// pixel `dips` along one of four directions.
@fragment
fn detect_suggestive(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let local = vec2<i32>(floor(position.xy));
    let mark = line_mark(local, depth_at(local), normal_texel(local));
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
