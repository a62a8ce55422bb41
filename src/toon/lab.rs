//! sRGB <-> linear RGB <-> CIE XYZ (D65) <-> CIE L*a*b*, and quantisation of L* that
//! keeps a* and b* (hue and chroma). CPU twin of `lab.wgsl`; the two are compared by
//! rendering in the tests.
//!
//! Public for those tests (an integration test sees only public items) and for a game
//! that quantises a colour on the CPU the way `ToonShading::texture_levels` does (a
//! palette, a UI swatch matching the material); not needed to use the material.
//!
//! Exact CIE constants: epsilon = 216/24389, kappa = 24389/27. The white point is the
//! image of RGB white under the same RGB->XYZ matrix, so white maps to a* = b* = 0.
//! Inputs are clamped to [0, 1] (HDR values above 1 count as 1) and NaN counts as 0;
//! the way back is clamped to the RGB gamut.

use bevy::math::{Mat3, Vec3};

/// CIE epsilon, `(6/29)^3`.
pub const EPSILON: f32 = 216.0 / 24389.0;
/// CIE kappa, `(29/3)^3`.
pub const KAPPA: f32 = 24389.0 / 27.0;

/// Linear sRGB (D65) to CIE XYZ, IEC 61966-2-1.
pub const RGB_TO_XYZ: Mat3 = Mat3::from_cols_array(&[
    0.412_456_4,
    0.212_672_9,
    0.019_333_9, // column R
    0.357_576_1,
    0.715_152_2,
    0.119_192, // column G
    0.180_437_5,
    0.072_175,
    0.950_304_1, // column B
]);

/// White point: `RGB_TO_XYZ * (1, 1, 1)`.
pub fn white() -> Vec3 {
    RGB_TO_XYZ * Vec3::ONE
}

/// Inputs outside [0, 1] clamped, NaN as 0.
fn sanitize(c: Vec3) -> Vec3 {
    Vec3::from_array(
        c.to_array()
            .map(|v| if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) }),
    )
}

/// sRGB transfer function, decoding one channel.
pub fn srgb_to_linear_channel(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// sRGB transfer function, encoding one channel.
pub fn linear_to_srgb_channel(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

fn lab_f(t: f32) -> f32 {
    if t > EPSILON {
        t.cbrt()
    } else {
        (KAPPA * t + 16.0) / 116.0
    }
}

fn lab_f_inverse(f: f32) -> f32 {
    let cube = f * f * f;
    if cube > EPSILON {
        cube
    } else {
        (116.0 * f - 16.0) / KAPPA
    }
}

/// Linear RGB to L*a*b* (L* in 0..=100).
pub fn linear_to_lab(rgb: Vec3) -> Vec3 {
    let xyz = (RGB_TO_XYZ * sanitize(rgb)) / white();
    let f = xyz.to_array().map(lab_f);
    Vec3::new(
        116.0 * f[1] - 16.0,
        500.0 * (f[0] - f[1]),
        200.0 * (f[1] - f[2]),
    )
}

/// L*a*b* to linear RGB, clamped to the gamut.
pub fn lab_to_linear(lab: Vec3) -> Vec3 {
    sanitize(lab_to_linear_unclamped(lab))
}

/// L*a*b* to linear RGB without the gamut clamp: components may leave [0, 1] (or be
/// NaN for NaN input).
pub fn lab_to_linear_unclamped(lab: Vec3) -> Vec3 {
    let fy = (lab.x + 16.0) / 116.0;
    let fx = fy + lab.y / 500.0;
    let fz = fy - lab.z / 200.0;
    // L* below kappa * epsilon (= 8) is on the linear segment; using f^3 there would
    // be discontinuous.
    let y = if lab.x > KAPPA * EPSILON {
        fy * fy * fy
    } else {
        lab.x / KAPPA
    };
    let xyz = Vec3::new(lab_f_inverse(fx), y, lab_f_inverse(fz)) * white();
    RGB_TO_XYZ.inverse() * xyz
}

/// sRGB-encoded colour to L*a*b*.
pub fn srgb_to_lab(srgb: Vec3) -> Vec3 {
    linear_to_lab(sanitize(srgb).to_array().map(srgb_to_linear_channel).into())
}

/// L*a*b* to sRGB-encoded colour, clamped to the gamut.
pub fn lab_to_srgb(lab: Vec3) -> Vec3 {
    lab_to_linear(lab)
        .to_array()
        .map(linear_to_srgb_channel)
        .into()
}

/// L* quantised into `levels` equal bands of 0..=100, each replaced by its middle;
/// `levels = 0` leaves L* as it is.
pub fn quantize_lightness(lightness: f32, levels: u32) -> f32 {
    if levels == 0 {
        return lightness;
    }
    let n = levels as f32;
    let band = (lightness.clamp(0.0, 100.0) / 100.0 * n)
        .floor()
        .min(n - 1.0);
    (band + 0.5) * 100.0 / n
}

/// A linear RGB colour with its L* quantised into `levels` (0 = unchanged), a* and b*
/// kept: the paper's texture thresholding that keeps colour.
pub fn quantize_linear(rgb: Vec3, levels: u32) -> Vec3 {
    let lab = linear_to_lab(rgb);
    lab_to_linear(Vec3::new(quantize_lightness(lab.x, levels), lab.y, lab.z))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Against independent code, `bevy_color`'s `Laba` (L*, a* and b* over 100, D65
    /// white written out as (0.95047, 1, 1.08883) where ours is derived from the RGB to
    /// XYZ matrix: the whites differ by 2e-4 relative at most, which moves L* by under
    /// 0.01 and a*, b* by under 0.05 on the sRGB cube).
    #[test]
    fn lab_matches_bevy_color() {
        use bevy::color::{Laba, LinearRgba};
        let mut worst = Vec3::ZERO;
        // The cube, and channels down in the linear segment below L* = 8.
        let steps: Vec<f32> = (0..17)
            .map(|i| i as f32 / 16.0)
            .chain([0.0005, 0.002, 0.006])
            .collect();
        for &r in &steps {
            for &g in &steps {
                for &b in &steps {
                    let linear = Vec3::new(r, g, b);
                    let ours = linear_to_lab(linear);
                    let theirs = Laba::from(LinearRgba::rgb(linear.x, linear.y, linear.z));
                    let theirs = 100.0 * Vec3::new(theirs.lightness, theirs.a, theirs.b);
                    worst = worst.max((ours - theirs).abs());
                }
            }
        }
        assert!(
            worst.x < 0.01 && worst.y < 0.05 && worst.z < 0.05,
            "{worst}"
        );
    }

    #[test]
    fn white_and_black_are_neutral() {
        let white = srgb_to_lab(Vec3::ONE);
        assert!((white.x - 100.0).abs() < 1e-4, "{white}");
        assert!(white.y.abs() < 1e-5 && white.z.abs() < 1e-5, "{white}");
        let black = srgb_to_lab(Vec3::ZERO);
        assert_eq!(black, Vec3::ZERO);
        assert_eq!(lab_to_srgb(Vec3::ZERO), Vec3::ZERO);
    }

    #[test]
    fn hdr_and_nan_inputs_are_defined() {
        assert_eq!(linear_to_lab(Vec3::splat(7.0)), linear_to_lab(Vec3::ONE));
        assert_eq!(
            linear_to_lab(Vec3::new(f32::NAN, f32::NAN, f32::NAN)),
            Vec3::ZERO
        );
        let partly = linear_to_lab(Vec3::new(f32::NAN, 0.5, f32::INFINITY));
        assert!(partly.is_finite());
        assert!(lab_to_linear(Vec3::new(100.0, 500.0, -500.0)).is_finite());
    }

    #[test]
    fn round_trip_over_the_srgb_cube() {
        let mut worst = 0.0f32;
        for r in 0..33 {
            for g in 0..33 {
                for b in 0..33 {
                    let c = Vec3::new(r as f32, g as f32, b as f32) / 32.0;
                    let back = lab_to_srgb(srgb_to_lab(c));
                    worst = worst.max((back - c).abs().max_element());
                }
            }
        }
        println!("Lab round trip over the 33^3 sRGB grid: max error {worst:e}");
        assert!(worst < 1e-4, "round-trip error {worst}");
    }

    #[test]
    fn quantisation_has_the_requested_levels() {
        let levels: std::collections::BTreeSet<u32> = (0..=1000)
            .map(|i| (quantize_lightness(i as f32 / 10.0, 4) * 100.0).round() as u32)
            .collect();
        assert_eq!(
            levels.into_iter().collect::<Vec<_>>(),
            [1250, 3750, 6250, 8750]
        );
        assert_eq!(quantize_lightness(42.0, 0), 42.0);
    }

    proptest! {
        #[test]
        fn lightness_grows_with_luminance(grey in 0.0f32..1.0, step in 1e-3f32..0.5) {
            let lower = linear_to_lab(Vec3::splat(grey)).x;
            let higher = linear_to_lab(Vec3::splat((grey + step).min(1.0))).x;
            prop_assert!(higher >= lower);
            // And for any colour scaled up (more luminance, same chromaticity).
            let colour = Vec3::new(0.3, 0.6, 0.1) * grey;
            prop_assert!(linear_to_lab(colour * 1.5).x >= linear_to_lab(colour).x);
        }

        #[test]
        fn quantisation_keeps_hue(r in 0.05f32..0.95, g in 0.05f32..0.95, b in 0.05f32..0.95, levels in 1u32..16) {
            let lab = srgb_to_lab(Vec3::new(r, g, b));
            let chroma = lab.y.hypot(lab.z);
            prop_assume!(chroma > 5.0);
            let quantized = Vec3::new(quantize_lightness(lab.x, levels), lab.y, lab.z);
            // In Lab the hue angle is kept exactly; after the gamut clamp on the way
            // back it may drift only where the colour left the gamut.
            prop_assert_eq!(quantized.z.atan2(quantized.y), lab.z.atan2(lab.y));
            let back = linear_to_lab(lab_to_linear(quantized));
            let rgb = lab_to_linear_unclamped(quantized);
            let in_gamut = rgb.min_element() >= 0.0 && rgb.max_element() <= 1.0;
            if in_gamut {
                let drift = (back.z.atan2(back.y) - lab.z.atan2(lab.y)).abs();
                prop_assert!(drift < 1e-3, "hue drifted by {}", drift);
            }
        }
    }
}
