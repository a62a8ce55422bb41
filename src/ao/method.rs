//! [`AoMethod`], which estimator the SSAO pass runs. Part of
//! [`Ssao`](super::settings::Ssao).

use bevy::prelude::*;

use crate::validation::Fixes;

/// The estimator of the AO pass. Part of [`Ssao`](super::settings::Ssao).
///
/// Which to pick: `Horizon` (the default, and every preset but `low()`) computes the
/// integral a ray tracer computes (the cosine-weighted fraction of the hemisphere not
/// blocked within `radius`) and keeps the contact of a curved body with the floor
/// dark: at half resolution with the box blur, its 1x4 (8 reads, `medium()`) has a
/// mean RMSE of 0.066 over the six measured scenes against the hemisphere's 16
/// samples' 0.097 (`low()`) at about the same time (README, "Speed for accuracy").
/// `Hemisphere` is the paper's look and the cheapest per sample; it measures the
/// occupied fraction of a half ball, so it reads open corners too light and darkens the
/// floor behind a body where the reference is open.
#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[reflect(Default, Debug, Clone, PartialEq, Hash)]
pub enum AoMethod {
    /// The paper's (Crytek-style) estimator: `samples` points in the half ball of
    /// radius [`Ssao::radius`](super::settings::Ssao::radius) around the normal, each
    /// compared with the depth buffer. Fastest per sample; the paper's look.
    Hemisphere {
        /// Points per pixel, `1..=256` ([`AoMethod::MAX_SAMPLES`]). Cost grows
        /// linearly.
        samples: u32,
    },
    /// Horizon-based (GTAO, Jimenez et al. 2016, with the visibility bitmask of
    /// Therrien et al. 2023): along `directions` screen-space slices through the
    /// pixel, `steps` depth reads on each side; each read within the radius blocks the
    /// directions between its front and a point
    /// [`Ssao::thickness`](super::settings::Ssao::thickness) radii behind it, and the
    /// cosine-weighted visibility of the directions left open is integrated in closed
    /// form. Cost: `2 * directions * steps` reads per pixel.
    Horizon {
        /// Slices through the pixel, `1..=16`, each rotated by the noise tile.
        directions: u32,
        /// Depth reads on each side of a slice, `1..=32`, denser near the pixel.
        steps: u32,
    },
}

/// The horizon method with 2 directions of 4 steps, as [`Ssao::high`](super::settings::Ssao::high) (the default)
/// uses it.
impl Default for AoMethod {
    fn default() -> Self {
        AoMethod::horizon(2, 4)
    }
}

impl AoMethod {
    /// Largest supported hemisphere sample count: the length of the kernel array in
    /// the AO uniform, which reaches WGSL as the shader def `MAX_SAMPLES`.
    pub const MAX_SAMPLES: u32 = 256;
    /// Most horizon slices.
    pub const MAX_DIRECTIONS: u32 = 16;
    /// Most horizon steps per side of a slice.
    pub const MAX_STEPS: u32 = 32;

    /// The hemisphere method with `samples` points a pixel.
    pub const fn hemisphere(samples: u32) -> Self {
        AoMethod::Hemisphere { samples }
    }

    /// Depth reads per AO pixel: the cost of the SSAO pass.
    pub const fn reads_per_pixel(self) -> u32 {
        match self {
            AoMethod::Hemisphere { samples } => samples,
            AoMethod::Horizon { directions, steps } => 2 * directions * steps,
        }
    }

    /// The horizon method with `directions` slices of `steps` reads a side.
    pub const fn horizon(directions: u32, steps: u32) -> Self {
        AoMethod::Horizon { directions, steps }
    }

    pub(super) fn sanitize_into(&mut self, fixes: &mut Fixes) {
        match self {
            AoMethod::Hemisphere { samples } => {
                fixes.count("method.samples", samples, 1, Self::MAX_SAMPLES);
            }
            AoMethod::Horizon { directions, steps } => {
                fixes.count("method.directions", directions, 1, Self::MAX_DIRECTIONS);
                fixes.count("method.steps", steps, 1, Self::MAX_STEPS);
            }
        }
    }
}
