//! [`SuggestiveStyle`], the fourth line class of
//! [`Outlines`](super::Outlines): its settings (the passes are in `lines.rs` and
//! `outline.wgsl`, `suggestive.wgsl`).

use bevy::prelude::*;

/// Suggestive contours (DeCarlo et al. 2003), found in screen space: a pixel is on one
/// where the surface's facing ratio `n . v` (normal against the direction to the eye)
/// has a minimum across a smooth surface, below the values `reach` pixels away on both
/// sides by more than `min_dip`, along one of four directions. They draw the lines that
/// would continue a contour where it fades out (inside a bunny's ear, the inner side of
/// a torus), where neither a silhouette nor a crease fires; a plane has none. Styled
/// like the other classes (colour, width, `width_falloff`, accent and hidden
/// materials).
///
/// # Cost
/// Nothing while [`Outlines::suggestive`](super::Outlines::suggestive) is `None`. Set:
/// three fullscreen passes. Every pixel's `n . v`
/// and depth (one depth and one normal read) into an `Rg32Uint` texture, the flags (17
/// reads of it) into an `Rg8Unorm` one, and the lines (`(2 * ceil(width / 2) + 1)^2`
/// reads). On the statue at 1024x1024 on llvmpipe: 12, 24 and 15 ms, about what the
/// other line classes cost together.
#[derive(Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Default, Debug, Clone, PartialEq)]
pub struct SuggestiveStyle {
    /// Line colour; alpha is opacity.
    pub color: Color,
    /// Line width in logical pixels, [`Outlines::MIN_WIDTH`](super::Outlines::MIN_WIDTH)`..=8`.
    pub width: f32,
    /// How far below the facing ratio `reach` pixels away on both sides a pixel's must
    /// be, `0..=1`: larger finds only pronounced folds.
    pub min_dip: f32,
    /// How many logical pixels away the sides are compared, `1..=16`: wider finds
    /// broader folds.
    pub reach: u32,
}

impl Default for SuggestiveStyle {
    fn default() -> Self {
        Self {
            color: Color::BLACK,
            width: 1.5,
            min_dip: 0.05,
            reach: 3,
        }
    }
}

impl SuggestiveStyle {
    /// Widest suggestive line, in pixels.
    pub const MAX_WIDTH: f32 = 8.0;
    /// Farthest comparison, in pixels.
    pub const MAX_REACH: u32 = 16;
}
