//! The outline stage's pipelines: the formats of its textures, its passes
//! (`OutlinePass`, one entry point of `outline.wgsl` each) and how they are
//! specialised. `lines.rs` prepares and runs them per view.

use bevy::{
    prelude::*,
    render::render_resource::{
        binding_types::{texture_2d, uniform_buffer},
        *,
    },
    shader::ShaderDefVal,
};

use super::settings::{OutlineSettingsUniform, Outlines};
use crate::fullscreen::fullscreen_pipeline;
use crate::fullscreen::texture_layout;
use crate::prepass::{PrepassKey, view_layout};

/// Edge flags (silhouette, ridge, valley: 0, or the pixel's width scale in (0, 1]) and,
/// in alpha, whether a flagged pixel is on an accent surface: 8 bits each.
pub(super) const EDGES_FORMAT: TextureFormat = TextureFormat::Rgba8Unorm;
/// Binary edge flags in 2x2 blocks (`detect_edge_blocks`), a texel a block: 4 bits a
/// pixel (silhouette, ridge, valley, accent). An integer texture, which WebGL2 renders
/// into without extensions.
pub(super) const EDGE_BLOCKS_FORMAT: TextureFormat = TextureFormat::R32Uint;
/// The same blocks with a width falloff: the flag bits in red, and in green each
/// pixel's width scale in 8 bits (as `EDGES_FORMAT` stores it, bit for bit), so 2 bytes
/// a pixel against its 4.
pub(super) const SCALED_EDGE_BLOCKS_FORMAT: TextureFormat = TextureFormat::Rg32Uint;

/// Group 1 of the line pass from blocked edge flags: the blocks at binding 1
/// (`edge_blocks` in `blocks.wgsl`).
pub(super) fn edge_blocks_layout() -> BindGroupLayoutDescriptor {
    BindGroupLayoutDescriptor::new(
        "npr_outline_edge_blocks_layout",
        &BindGroupLayoutEntries::with_indices(
            ShaderStages::FRAGMENT,
            ((1, texture_2d(TextureSampleType::Uint)),),
        ),
    )
}
/// Per-class row keys (twice the horizontal distance in whole pixels, plus 1 unless the
/// edge pixel is an accent one: at most 65, 255 for none), as `key / 255`: exact in 8
/// bits, and WebGL2 renders into `Rgba8Unorm` without extensions (a 16-bit float target
/// needs `EXT_color_buffer_float`).
pub(super) const DISTANCE_FORMAT: TextureFormat = TextureFormat::Rgba8Unorm;
/// Suggestive-contour flags (the pixel's width scale) and their accent bit.
pub(super) const SUGGESTIVE_FORMAT: TextureFormat = TextureFormat::Rg8Unorm;
/// Every pixel's `n . v` and screen-linear depth as the bits of two 32-bit floats, for
/// the suggestive-contour flags: an integer texture, which WebGL2 renders into without
/// extensions (as the AO G-buffer). Computed once a pixel rather than at each of the
/// flag pass's 17 taps: on the statue at 1024x1024 (llvmpipe) the three suggestive
/// passes cost 12 (facing), 24 (flags) and 15 ms (lines), where the first version, with
/// `n . v` at every tap, added 113 ms.
pub(super) const FACING_FORMAT: TextureFormat = TextureFormat::Rg32Uint;

/// The layout of the flag pass's group 1: the facing texture at binding 1 and, with
/// `entity_mask`, the entity mask at binding 0 (the float input the other passes read
/// there, and the edge pass its mask: `input` in `common.wgsl`, `facing_input` in
/// `suggestive.wgsl`).
pub(super) fn facing_layout(entity_mask: bool) -> BindGroupLayoutDescriptor {
    let facing = (1, texture_2d(TextureSampleType::Uint));
    if entity_mask {
        let mask = (
            0,
            texture_2d(TextureSampleType::Float { filterable: false }),
        );
        BindGroupLayoutDescriptor::new(
            "npr_outline_facing_mask_layout",
            &BindGroupLayoutEntries::with_indices(ShaderStages::FRAGMENT, (mask, facing)),
        )
    } else {
        BindGroupLayoutDescriptor::new(
            "npr_outline_facing_layout",
            &BindGroupLayoutEntries::with_indices(ShaderStages::FRAGMENT, (facing,)),
        )
    }
}

/// The defs of a pass that may read the entity mask (`ENTITY_MASK`).
fn entity_mask_defs(entity_mask: bool) -> Vec<ShaderDefVal> {
    let mut defs = vec![ShaderDefVal::UInt(
        "HIDDEN_SLOT".into(),
        super::entity::HIDDEN_SLOT.into(),
    )];
    if entity_mask {
        defs.push("ENTITY_MASK".into());
    }
    defs
}

pub(super) fn outline_view_layout(key: PrepassKey) -> BindGroupLayoutDescriptor {
    view_layout(
        "npr_outline_view_layout",
        Some(uniform_buffer::<OutlineSettingsUniform>(false)),
        key,
    )
}

fullscreen_pipeline!(
    pub(super) OutlinePipeline,
    "outline.wgsl"
);

/// One of the outline passes. The distance passes are specialised on their
/// search radius (half the widest line, 0..=32), so their loops have a constant trip
/// count: a loop bounded by a uniform made Mesa's lavapipe recompile the lines shader
/// every frame and keep every copy (1.5 MB a frame; `tests/render/lifecycle.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) enum OutlinePass {
    /// `entity_mask`: the view draws an `EntityOutline::Hidden` mesh into its entity
    /// mask, which the pass then reads (group 1) to leave those meshes unflagged.
    /// `merged_creases`: ridges and valleys are styled alike, so every crease is
    /// flagged a ridge and no convexity test is made (`MERGED_CREASES`). `layout`: a
    /// pixel a texel or 2x2 blocks (`LineSource::flag_layout`).
    Edges {
        entity_mask: bool,
        merged_creases: bool,
        layout: FlagLayout,
    },
    Distance {
        radius: u32,
    },
    /// Onto the main texture, whose format varies (HDR or not), from what `source`
    /// says the view's edge and distance passes wrote.
    Lines {
        format: TextureFormat,
        radius: u32,
        source: LineSource,
    },
    /// Every pixel's `n . v` and depth, for the suggestive-contour flags.
    Facing,
    /// Suggestive-contour flags (`Outlines::suggestive`); `entity_mask` as for `Edges`.
    Suggestive {
        entity_mask: bool,
    },
    /// Suggestive contours onto the main texture, straight from their flags.
    SuggestiveLines {
        format: TextureFormat,
        radius: u32,
    },
}

/// Search radii up to this draw the lines straight from the edge flags, in one pass of
/// (2r + 1)^2 reads; wider lines take the separable two passes (2 (2r + 1) reads). At
/// the default widths (radius 1) the direct pass is the cheaper (`forest --bench`).
const DIRECT_SEARCH_MAX_RADIUS: u32 = 2;
// `draw_lines_from_blocks` without a falloff packs a row of its window's (r + 1)
// blocks, 8 bits each, into one u32: a wider search would shift past 32 bits.
const _: () = assert!(8 * (DIRECT_SEARCH_MAX_RADIUS + 1) <= 32);
/// With a width falloff, radii up to this take the direct pass too (lines up to
/// `2 * FALLOFF_SEARCH_MAX_RADIUS` = 16 px: 81 block reads a pixel, 289 from per-pixel
/// flags); wider lines keep their set widths in the separable passes.
const FALLOFF_SEARCH_MAX_RADIUS: u32 = 8;

/// How a view's edge flags are stored, which the edge pass's entry point, target and
/// defs follow.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) enum FlagLayout {
    /// A pixel a texel (`detect_edges`, `EDGES_FORMAT`).
    Pixels,
    /// Binary flags in 2x2 blocks (`detect_edge_blocks`, `EDGE_BLOCKS_FORMAT`).
    Blocks,
    /// Blocks with each pixel's width scale (`detect_edge_blocks` with
    /// `WIDTH_FALLOFF`, `SCALED_EDGE_BLOCKS_FORMAT`).
    ScaledBlocks,
}

impl FlagLayout {
    /// The format of the flags: one choice for the edge pass's target and its texture.
    fn format(self) -> TextureFormat {
        match self {
            Self::Pixels => EDGES_FORMAT,
            Self::Blocks => EDGE_BLOCKS_FORMAT,
            Self::ScaledBlocks => SCALED_EDGE_BLOCKS_FORMAT,
        }
    }
}

/// How a view's lines are drawn, decided once from its settings (`LineSource::of`):
/// what its edge pass writes, whether a horizontal distance pass runs, and which line
/// pass reads what: the edge, distance and line passes of the view, their textures and
/// bind groups follow from it (the suggestive contours, the entity mask and merged
/// creases are decided apart).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) enum LineSource {
    /// Flags in 2x2 blocks (`detect_edge_blocks`, at half the viewport's size on each
    /// axis), the lines straight from them (`draw_lines_from_blocks`). The block's
    /// pixels share their depth and normal reads, and the line pass reads (r + 1)^2
    /// texels instead of (2r + 1)^2 (4 instead of 9 at the default widths): the same
    /// lines as `EdgeFlags` of the same `falloff`, bit for bit (on llvmpipe, where the
    /// tests compare them: with a falloff that rests on the 8-bit scales rounding and
    /// reading back as an `Rgba8Unorm` texel's do). `falloff`: each pixel's width scale
    /// is stored beside its bits (`SCALED_EDGE_BLOCKS_FORMAT`) and the line pass takes
    /// `WIDTH_FALLOFF`, each flagged pixel covering by its own width, and draws no line
    /// where none of the blocks holds a flag; without, binary flags
    /// (`EDGE_BLOCKS_FORMAT`) and the nearest flagged pixel decides.
    EdgeBlocks { falloff: bool },
    /// Flags a pixel (`detect_edges`, `EDGES_FORMAT`), the lines straight from them
    /// (`draw_lines_direct`), `falloff` as for `EdgeBlocks`: for the debug view, which
    /// shows the flags a pixel a texel, and `PerPixelEdgeFlags`, the blocks' oracle.
    EdgeFlags { falloff: bool },
    /// Flags a pixel, then each row's nearest edge (`horizontal_distance`,
    /// `DISTANCE_FORMAT`), and the lines from those (`draw_lines`): the separable
    /// search, for lines wider than the direct passes draw.
    Distances,
}

impl LineSource {
    /// The source of a view's lines, in this order: lines wider than the direct passes
    /// draw (search radius past `FALLOFF_SEARCH_MAX_RADIUS` with a width falloff, past
    /// `DIRECT_SEARCH_MAX_RADIUS` without) keep their set widths in the separable
    /// passes (widths per edge pixel need the direct search; see `WidthFalloff`); the
    /// rest are drawn straight from flags, a pixel a texel where `per_pixel_flags` (the
    /// debug view shows the flags, or `PerPixelEdgeFlags`), in blocks
    /// otherwise.
    pub(super) fn of(outlines: &OutlineSettingsUniform, per_pixel_flags: bool) -> Self {
        let falloff = outlines.has_falloff();
        let direct_limit = if falloff {
            FALLOFF_SEARCH_MAX_RADIUS
        } else {
            DIRECT_SEARCH_MAX_RADIUS
        };
        if outlines.search_radius() > direct_limit {
            Self::Distances
        } else if per_pixel_flags {
            Self::EdgeFlags { falloff }
        } else {
            Self::EdgeBlocks { falloff }
        }
    }

    /// How the edge pass stores the flags.
    pub(super) fn flag_layout(self) -> FlagLayout {
        match self {
            Self::EdgeBlocks { falloff: false } => FlagLayout::Blocks,
            Self::EdgeBlocks { falloff: true } => FlagLayout::ScaledBlocks,
            Self::EdgeFlags { .. } | Self::Distances => FlagLayout::Pixels,
        }
    }

    /// Whether the edge flags are found in 2x2 blocks.
    pub(super) fn blocked(self) -> bool {
        matches!(self, Self::EdgeBlocks { .. })
    }

    /// Whether the line pass covers by each edge pixel's own width (`WIDTH_FALLOFF`).
    fn falloff(self) -> bool {
        matches!(
            self,
            Self::EdgeBlocks { falloff: true } | Self::EdgeFlags { falloff: true }
        )
    }

    /// Whether the horizontal distance pass runs, with its texture.
    pub(super) fn needs_distances(self) -> bool {
        self == Self::Distances
    }

    /// The size and format of the edge flags for a viewport of `size`.
    pub(super) fn edge_texture(self, size: UVec2) -> (UVec2, TextureFormat) {
        let size = if self.blocked() { (size + 1) / 2 } else { size };
        (size, self.flag_layout().format())
    }

    /// The layout of the line pass's input (group 1): the blocks, or a float texture
    /// (the flags a pixel, or the distances).
    fn lines_input_layout(self) -> BindGroupLayoutDescriptor {
        if self.blocked() {
            edge_blocks_layout()
        } else {
            texture_layout()
        }
    }
}

/// A line pass's target: the main texture, premultiplied alpha blending.
fn onto_main(format: TextureFormat) -> ColorTargetState {
    ColorTargetState {
        format,
        blend: Some(BlendState::PREMULTIPLIED_ALPHA_BLENDING),
        write_mask: ColorWrites::ALL,
    }
}

/// The widest line's search radius, in pixels.
const MAX_SEARCH_RADIUS: u32 = (Outlines::MAX_WIDTH as u32).div_ceil(2);
/// The row key of "no edge within the search radius": the largest an 8-bit texel holds
/// (`DISTANCE_FORMAT`), beyond the key of the farthest flagged pixel (`2 r + 1`).
const NO_EDGE: u32 = u8::MAX as u32;
const _: () = assert!(2 * MAX_SEARCH_RADIUS + 1 < NO_EDGE);
/// The search key of a class that is not flagged: beyond the key of the farthest
/// flagged pixel (`2 (r^2 + r^2) + 1`), and exact in f32.
const NO_KEY: u32 = 1_000_000;
const _: () = assert!(4 * MAX_SEARCH_RADIUS * MAX_SEARCH_RADIUS + 1 < NO_KEY);
const _: () = assert!(NO_KEY < 1 << f32::MANTISSA_DIGITS);

impl SpecializedRenderPipeline for OutlinePipeline {
    type Key = (OutlinePass, PrepassKey);

    fn specialize(&self, (pass, key): Self::Key) -> RenderPipelineDescriptor {
        let view = outline_view_layout(key);
        let radius_def = |radius: u32| {
            vec![
                ShaderDefVal::Int("SEARCH_RADIUS".into(), radius as i32),
                ShaderDefVal::UInt("NO_EDGE".into(), NO_EDGE),
                ShaderDefVal::UInt("NO_KEY".into(), NO_KEY),
            ]
        };
        let (label, entry, layout, defs, target) = match pass {
            OutlinePass::Edges {
                entity_mask,
                merged_creases,
                layout,
            } => (
                "npr_outline_edges_pipeline",
                if layout == FlagLayout::Pixels {
                    "detect_edges"
                } else {
                    "detect_edge_blocks"
                },
                if entity_mask {
                    vec![view, texture_layout()]
                } else {
                    vec![view]
                },
                // The radius is unused by this entry point, but the module names it.
                [
                    radius_def(0),
                    entity_mask_defs(entity_mask),
                    merged_creases
                        .then(|| "MERGED_CREASES".into())
                        .into_iter()
                        .collect(),
                    (layout == FlagLayout::ScaledBlocks)
                        .then(|| "WIDTH_FALLOFF".into())
                        .into_iter()
                        .collect(),
                ]
                .concat(),
                ColorTargetState::from(layout.format()),
            ),
            OutlinePass::Distance { radius } => (
                "npr_outline_distance_pipeline",
                "horizontal_distance",
                vec![view, texture_layout()],
                radius_def(radius),
                ColorTargetState::from(DISTANCE_FORMAT),
            ),
            OutlinePass::Lines {
                format,
                radius,
                source,
            } => (
                "npr_outline_lines_pipeline",
                match source {
                    LineSource::EdgeBlocks { .. } => "draw_lines_from_blocks",
                    LineSource::EdgeFlags { .. } => "draw_lines_direct",
                    LineSource::Distances => "draw_lines",
                },
                vec![view, source.lines_input_layout()],
                {
                    let mut defs = radius_def(radius);
                    if source.falloff() {
                        defs.push("WIDTH_FALLOFF".into());
                    }
                    defs
                },
                onto_main(format),
            ),
            OutlinePass::Facing => (
                "npr_outline_facing_pipeline",
                "facing_ratio",
                vec![view],
                radius_def(0),
                ColorTargetState::from(FACING_FORMAT),
            ),
            OutlinePass::Suggestive { entity_mask } => (
                "npr_outline_suggestive_pipeline",
                "detect_suggestive",
                vec![view, facing_layout(entity_mask)],
                [radius_def(0), entity_mask_defs(entity_mask)].concat(),
                ColorTargetState::from(SUGGESTIVE_FORMAT),
            ),
            OutlinePass::SuggestiveLines { format, radius } => (
                "npr_outline_suggestive_lines_pipeline",
                "draw_suggestive_lines",
                vec![view, texture_layout()],
                radius_def(radius),
                onto_main(format),
            ),
        };
        self.0
            .descriptor(label, Some(entry), layout, key, defs, target)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::outline::settings::{SilhouetteStyle, WidthFalloff};
    use crate::validation::Sanitize;

    /// Outlines whose widest line (the silhouette's) is `width` logical pixels.
    fn widest(width: f32, falloff: bool) -> Outlines {
        Outlines {
            silhouette: Some(SilhouetteStyle { width, ..default() }),
            width_falloff: falloff.then_some(WidthFalloff {
                full_width_distance: 25.0,
                min_width: 0.75,
            }),
            ..default()
        }
    }

    /// What each view's lines are drawn from, by the widest line in physical pixels
    /// (the search radius is half of it, rounded up): blocks up to 4 px without a
    /// falloff and up to 16 px with one, per-pixel flags as far in the debug view (or
    /// with `PerPixelEdgeFlags`), the separable passes beyond.
    #[test]
    fn line_source_follows_width_falloff_and_debug_view() {
        use LineSource::*;
        let blocks = EdgeBlocks { falloff: false };
        let scaled_blocks = EdgeBlocks { falloff: true };
        let cases = [
            // (outlines, scale factor, flags a pixel a texel, expected)
            (Outlines::default(), 1.0, false, blocks),
            (Outlines::default(), 1.0, true, EdgeFlags { falloff: false }),
            // Widths in physical pixels: the default 2 px are 4 at a scale of 2, 5 at
            // 2.5 (radius 3).
            (Outlines::default(), 2.0, false, blocks),
            (Outlines::default(), 2.5, false, Distances),
            (widest(4.0, false), 1.0, false, blocks),
            (widest(5.0, false), 1.0, false, Distances),
            (widest(5.0, false), 1.0, true, Distances),
            (widest(2.0, true), 1.0, false, scaled_blocks),
            (widest(2.0, true), 1.0, true, EdgeFlags { falloff: true }),
            (widest(16.0, true), 1.0, false, scaled_blocks),
            (widest(16.0, true), 1.0, true, EdgeFlags { falloff: true }),
            (widest(17.0, true), 1.0, false, Distances),
        ];
        for (outlines, scale, per_pixel_flags, expected) in cases {
            let settings = OutlineSettingsUniform::new(&outlines.sanitized().0, scale);
            let source = LineSource::of(&settings, per_pixel_flags);
            let width = outlines.silhouette.map(|s| s.width * scale);
            assert_eq!(
                source,
                expected,
                "widest {width:?} px, falloff {}, flags a pixel a texel {per_pixel_flags}",
                outlines.width_falloff.is_some()
            );
            assert_eq!(source.needs_distances(), expected == Distances);
            let falloff = outlines.width_falloff.is_some() && expected != Distances;
            assert_eq!(source.falloff(), falloff, "WIDTH_FALLOFF");
            let (size, format) = source.edge_texture(UVec2::new(101, 64));
            let half = UVec2::new(51, 32);
            let expected_texture = match expected {
                EdgeBlocks { falloff: false } => (half, EDGE_BLOCKS_FORMAT),
                EdgeBlocks { falloff: true } => (half, SCALED_EDGE_BLOCKS_FORMAT),
                _ => (UVec2::new(101, 64), EDGES_FORMAT),
            };
            assert_eq!((size, format), expected_texture);
        }
    }
}
