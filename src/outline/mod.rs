//! The paper's stage 6: lines on silhouettes, ridges and valleys, from the prepass
//! depth and normals, drawn over the colour before tonemapping.
//!
//! Three fullscreen passes at the viewport's resolution (`lines.rs`, `outline.wgsl`):
//! 1. **edges**: each pixel is flagged as silhouette (a neighbour is farther than the
//!    plane through this pixel and its opposite neighbour predicts, by more than a
//!    relative depth jump: flat floors at grazing angles give no edge), ridge or valley
//!    (the normals of two neighbours differ by more than an angle; convex when
//!    `(n_b - n_a) . (p_b - p_a) > 0`).
//! 2. **horizontal distance**: per class, the distance to the nearest flagged pixel in
//!    the row (up to the widest line's half-width).
//! 3. **lines**: per class, the Euclidean distance to the nearest flagged pixel (the
//!    separable exact distance transform, brute force within the radius) turned into
//!    anti-aliased coverage of a line of the class's width, alpha-blended onto the
//!    main texture.

pub(crate) mod lines;
mod settings;

pub use settings::{CreaseStyle, Outlines, SilhouetteStyle};

use bevy::prelude::*;

/// The outline stage.
pub(crate) struct OutlinePlugin;

impl Plugin for OutlinePlugin {
    fn build(&self, app: &mut App) {
        app.register_type::<Outlines>()
            .add_plugins(lines::OutlineLinesPlugin);
    }
}
