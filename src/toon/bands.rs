//! The band arithmetic of `toon.wgsl` on the CPU: how a diffuse term `N.L` becomes
//! one of `n` band levels, and how many bands occlusion lowers a pixel by
//! (`AoApply::BandShift`). CPU twins of the WGSL functions of the same names,
//! property-tested here and compared with the GPU by rendering in the tests
//! (`tests/render/toon.rs`).
//!
//! Public for those tests (an integration test sees only public items) and for a game
//! that wants to know on the CPU which band a surface falls in (an AI reading a
//! stealth game's light levels, a UI swatch); not needed to use the material.

/// `floor(x)`, stepping up to the next whole number over the last `width` (in
/// `(0, 1]`) before it: the anti-aliased step of bands, ramp texels and lowered bands.
pub fn stepped_floor(x: f32, width: f32) -> f32 {
    let whole = x.floor();
    whole + smoothstep(1.0 - width, 1.0, x - whole)
}

/// GLSL/WGSL `smoothstep`.
fn smoothstep(edge0: f32, edge1: f32, x: f32) -> f32 {
    let t = ((x - edge0) / (edge1 - edge0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The width of a band edge, in band units, for `n` bands over a pixel whose normal
/// changes by `normal_change` (`|fwidth(N)|`) with `smoothness`: clamped to
/// `[1e-4, 1]`.
pub fn edge_width(change: f32, n: f32, smoothness: f32) -> f32 {
    (change * n * smoothness).clamp(1e-4, 1.0)
}

/// The banded level of a diffuse term `n_dot_l` in `[-1, 1]`: 0 where unlit, else one
/// of `1/n, 2/n, ..., 1` (the first band starts right at the terminator), with
/// anti-aliased steps of `width` (see [`edge_width`]).
pub fn band_level(n_dot_l: f32, n: f32, width: f32) -> f32 {
    let scaled = n_dot_l.clamp(0.0, 1.0) * n;
    let stepped = stepped_floor(scaled, width);
    let terminator = smoothstep(0.0, width, scaled);
    (stepped + 1.0).min(n) / n * terminator
}

/// Whole bands (of `n`) that an occlusion in `[0, 1]` lowers a pixel by:
/// `round(occlusion * n)`, the step centred on each half and `width` wide.
pub fn lowered_bands(occlusion: f32, n: f32, width: f32) -> f32 {
    stepped_floor(occlusion * n + 0.5 - 0.5 * width, width)
}

#[cfg(test)]
mod tests {
    use super::*;

    const WIDTHS: [f32; 5] = [1e-4, 0.1, 0.5, 0.9, 1.0];

    #[test]
    fn no_occlusion_lowers_nothing_and_full_occlusion_every_band() {
        for n in [1.0, 3.0, 16.0] {
            for width in WIDTHS {
                assert_eq!(lowered_bands(0.0, n, width), 0.0, "n {n} width {width}");
                assert_eq!(lowered_bands(1.0, n, width), n, "n {n} width {width}");
            }
        }
    }

    #[test]
    fn lowered_bands_round_and_never_fall_with_occlusion() {
        for width in WIDTHS {
            let mut last = 0.0;
            for i in 0..=1000 {
                let occlusion = i as f32 / 1000.0;
                let lowered = lowered_bands(occlusion, 3.0, width);
                assert!(lowered >= last - 1e-6, "width {width} at {occlusion}");
                last = lowered;
                // Away from the steps (half a width around each k + 1/2), a whole
                // number: round(occlusion * 3).
                let scaled = occlusion * 3.0;
                if (scaled - scaled.floor() - 0.5).abs() > 0.5 * width + 1e-3 {
                    assert_eq!(lowered, scaled.round(), "width {width} at {occlusion}");
                }
            }
        }
    }

    #[test]
    fn band_levels_are_multiples_of_one_over_n_away_from_edges() {
        let n = 3.0;
        let width = 0.05;
        for i in 0..=1000 {
            let n_dot_l = i as f32 / 500.0 - 1.0;
            let level = band_level(n_dot_l, n, width);
            let scaled = n_dot_l.max(0.0) * n;
            let near_edge = scaled > 1e-3 && scaled < width
                || (scaled - scaled.floor() > 1.0 - width && scaled < n);
            if n_dot_l <= 0.0 {
                assert_eq!(level, 0.0, "unlit at {n_dot_l}");
            } else if !near_edge {
                let expected = (scaled.floor() + 1.0).min(n) / n;
                assert!((level - expected).abs() < 1e-6, "{level} at {n_dot_l}");
            }
        }
        // The terminator and every step are continuous: no jump bigger than a pixel's
        // worth of change would give.
        let mut last = band_level(-1.0, n, width);
        for i in 1..=100_000 {
            let level = band_level(i as f32 / 50_000.0 - 1.0, n, width);
            assert!((level - last).abs() < 0.01, "a jump at {i}");
            last = level;
        }
    }
}
