//! [`AoBlur`], how the SSAO is smoothed before it is applied. Part of
//! [`Ssao`](super::settings::Ssao).

use bevy::prelude::*;

use crate::validation::{Fixes, Sanitize};

/// How the noisy SSAO is smoothed before it is applied. Part of [`Ssao`](super::settings::Ssao).
#[derive(Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Default, Debug, Clone, PartialEq)]
pub enum AoBlur {
    /// No blur: the 4x4 noise pattern stays visible. Cheapest; for debugging and for
    /// very high sample counts.
    None,
    /// The paper's blur: the mean of the 4x4 pixels matching the 4x4 noise tile, which
    /// cancels the rotation pattern exactly. One pass of 16 reads; bleeds across
    /// silhouettes by up to 2 pixels.
    Box,
    /// Separable depth- and normal-aware Gaussian: two passes of `2 * radius + 1` reads.
    /// Weights fall off with depth and normal differences, so AO does not bleed across
    /// silhouettes or creases. [`AoBlur::bilateral`] gives tested settings.
    Bilateral {
        /// Half-width of the kernel in AO pixels, `1..=16`. The Gaussian's spatial sigma
        /// is half of it, so the kernel ends at two sigmas.
        radius: u32,
        /// Depth tolerance relative to the centre's depth (0.05 = 5 %): neighbours this
        /// much nearer or farther weigh `e^-0.5`. Relative, so it works at any scale.
        depth_sigma: f32,
        /// Tolerance on the difference of unit normals, `|n_a - n_b|` (0 to 2).
        normal_sigma: f32,
    },
}

/// The box blur, as in every [`Ssao`](super::settings::Ssao) preset but `ultra()` (which takes the bilateral
/// blur at full resolution): at half resolution it is on the measured front of speed
/// against accuracy, where the bilateral blur never was.
impl Default for AoBlur {
    fn default() -> Self {
        AoBlur::Box
    }
}

impl AoBlur {
    /// Largest supported bilateral radius.
    pub const MAX_RADIUS: u32 = 16;

    /// The bilateral blur with settings that keep silhouettes within a pixel on the
    /// test scenes: radius 4, 5 % depth tolerance, normal tolerance 0.4.
    pub const fn bilateral() -> Self {
        AoBlur::Bilateral {
            radius: 4,
            depth_sigma: 0.05,
            normal_sigma: 0.4,
        }
    }

    /// Smallest bilateral sigma: a finite sigma below it clamps to it.
    pub const MIN_SIGMA: f32 = 1e-3;

    pub(super) fn sanitize_into(&mut self, fixes: &mut Fixes) {
        let AoBlur::Bilateral {
            radius,
            depth_sigma,
            normal_sigma,
        } = self
        else {
            return;
        };
        let AoBlur::Bilateral {
            depth_sigma: default_depth,
            normal_sigma: default_normal,
            ..
        } = Self::bilateral()
        else {
            unreachable!("bilateral() is Bilateral")
        };
        fixes.count("blur.radius", radius, 1, Self::MAX_RADIUS);
        let (lo, hi) = (Self::MIN_SIGMA, f32::MAX);
        fixes.float("blur.depth_sigma", depth_sigma, lo, hi, default_depth);
        fixes.float("blur.normal_sigma", normal_sigma, lo, 2.0, default_normal);
    }
}

/// The radius clamps to `1..=16`; a sigma that is not a number falls back to
/// [`AoBlur::bilateral`]'s, one below [`AoBlur::MIN_SIGMA`] clamps to it, a
/// normal sigma above 2 (the largest difference of unit normals) to 2.
impl Sanitize for AoBlur {
    fn sanitized(&self) -> (Self, Vec<&'static str>) {
        let (mut out, mut fixes) = (*self, Fixes::default());
        out.sanitize_into(&mut fixes);
        (out, fixes.0)
    }
}
