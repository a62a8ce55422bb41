// Per-entity lines (lines.rs): every pixel outside a marked shape of the mask, within
// its style's width of it, takes the style's colour; coverage falls off over the last
// pixel, so the line is anti-aliased at any width.

// Mirrors `EntityLineStylesUniform` in lines.rs, whose sizes arrive as shader defs.
struct Styles {
    // Slot i's line colour (linear, straight alpha); slot 0 is no marked mesh.
    colors: array<vec4<f32>, #{STYLE_SLOTS}>,
    // Slot i's width in pixels: widths[i / 4][i % 4].
    widths: array<vec4<f32>, #{STYLE_WIDTH_ROWS}>,
}

@group(0) @binding(0) var mask: texture_2d<f32>;
@group(0) @binding(1) var<uniform> styles: Styles;

fn slot_at(texel: vec2<i32>, last: vec2<i32>) -> u32 {
    // The mask is the target's size; texels past it read as its border, which is in
    // the window too, so the nearest slot found is the same.
    return u32(round(textureLoad(mask, clamp(texel, vec2(0), last), 0).r * 255.0));
}

@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let texel = vec2<i32>(floor(position.xy));
    let last = vec2<i32>(textureDimensions(mask)) - 1;
    let here = slot_at(texel, last);
    var coverage = 0.0;
    var colour = vec4(0.0);
    for (var dy = -#{SEARCH_RADIUS}; dy <= #{SEARCH_RADIUS}; dy++) {
        for (var dx = -#{SEARCH_RADIUS}; dx <= #{SEARCH_RADIUS}; dx++) {
            let slot = slot_at(texel + vec2(dx, dy), last);
            // A shape draws no line over itself, and a hidden one none at all.
            if slot == 0u || slot == here || slot == #{HIDDEN_SLOT}u {
                continue;
            }
            let width = styles.widths[slot / 4u][slot % 4u];
            // Full over `width - 0.5` pixels from the shape, falling to 0 over the next.
            let covered = saturate(width + 0.5 - length(vec2<f32>(f32(dx), f32(dy))));
            if covered > coverage {
                coverage = covered;
                colour = styles.colors[slot];
            }
        }
    }
    let alpha = colour.a * coverage;
    // Premultiplied.
    return vec4(colour.rgb * alpha, alpha);
}
