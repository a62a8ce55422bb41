//! The paper's stage 6: lines on silhouettes, ridges and valleys (and optionally
//! suggestive contours), from the prepass depth and normals, drawn over the colour
//! before tonemapping.
//!
//! Fullscreen passes at the viewport's resolution (`pipeline.rs`, `lines.rs`; the
//! entry points in `outline.wgsl`, which imports `common.wgsl`, `edges.wgsl`,
//! `blocks.wgsl` and `suggestive.wgsl`):
//! 1. **edges**: each pixel is flagged as silhouette (a neighbour is farther than the
//!    plane through this pixel and its opposite neighbour predicts, by more than a
//!    relative depth jump: flat floors at grazing angles give no edge), ridge or valley
//!    (the normals of two neighbours differ by more than an angle; convex when
//!    `(n_b - n_a) . (p_b - p_a) > 0`). Seven depths and three normals a pixel, each
//!    read once.
//! 2. **lines**: per class, the Euclidean distance to the nearest flagged pixel within
//!    half the widest line, turned into anti-aliased coverage of a line of the class's
//!    width, alpha-blended onto the main texture. For lines up to 4 pixels wide (the
//!    defaults are 2 and 1.5) a brute-force search of the flags; for wider ones a
//!    separable exact distance transform: first a pass of distances along each row,
//!    then the lines from a search down the column of those. With
//!    `Outlines::width_falloff` each flag is its pixel's width scale and the
//!    brute-force search (up to 16 px) covers by each edge pixel's own width.
//!
//! For the brute-force search the edge pass finds the flags a 2x2 block of pixels at a
//! time (the block's pixels share their reads), 4 bits a pixel (and, with a falloff,
//! each pixel's width scale in 8), and the line pass reads the blocks around a pixel
//! instead of every flag texel. The same lines, bit for bit, as flags a pixel a texel,
//! which the debug view and `PerPixelEdgeFlags` take.
//!
//! With `Outlines::suggestive`, three more passes draw suggestive contours: every
//! pixel's `n . v` and depth (an `Rg32Uint` texture), flags where `n . v` has a
//! minimum across a smooth surface (their own `Rg8Unorm` texture: the edge texture's
//! four channels are taken), then their lines, under the others.
//!
//! A `ToonMaterial` marks its surfaces in the normal prepass's alpha
//! (`MaterialOutline`): hidden surfaces get no flags (nor creases beside them), and
//! flags on or beside accent surfaces carry an accent bit (the edge texture's alpha, a
//! fourth search channel) that colours their lines in `Outlines::accent_color`.
//!
//! A fused compute version (one workgroup classifying a tile from shared memory) drew
//! the same pixels but cost more on Mesa's lavapipe (statue at 1024x1024: 375-399 ms a
//! frame against 345-355 ms); it is not here. Nor is a compute edge pass alone (the
//! fragment line pass kept): its 8x8 or 16x16 tiles read each depth and normal once
//! into workgroup memory and gave the same pixels, but the forest's outlines cost
//! 57-80 ms against 53-70 ms for this fragment pass (1024x1024, lavapipe, alternating
//! runs). Nor a copy of the depths into an `Rg32Uint` texture before the edge pass:
//! integer texels cost lavapipe as much to fetch as depth ones, and the copy added
//! 10 ms.

mod debug;
mod entity;
pub(crate) mod lines;
mod node;
mod pipeline;
mod settings;
mod suggestive;

pub use entity::EntityOutline;
pub use settings::{CreaseStyle, Outlines, SilhouetteStyle, SuggestiveStyle, WidthFalloff};

use bevy::prelude::*;

/// On a camera with [`Outlines`]: its lines are drawn from edge flags a pixel a
/// texel, never from flags in 2x2 blocks. The same lines, bit for bit, at a higher
/// cost: the blocks' oracle in the rendering tests, not for games.
#[doc(hidden)]
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct PerPixelEdgeFlags;

/// The outline stage.
pub(crate) struct OutlinePlugin;

impl Plugin for OutlinePlugin {
    fn build(&self, app: &mut App) {
        app.register_type::<Outlines>().add_plugins((
            lines::OutlineLinesPlugin,
            node::OutlineNodePlugin,
            entity::EntityOutlinePlugin,
            debug::OutlineDebugPlugin,
        ));
    }
}
