//! How far an AO buffer is from the ray-traced reference (`ao_reference.rs`): RMSE,
//! bias and SSIM over the pixels where both see the same surface, and the depth read
//! back from the GPU that decides which pixels those are.

/// How an AO estimate compares with the reference over the masked pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AoError {
    /// Root-mean-square difference.
    pub rmse: f32,
    /// Mean of (estimate - reference): negative = too dark.
    pub bias: f32,
    /// Mean structural similarity (7x7 windows, constants for a [0, 1] signal).
    pub ssim: f32,
    /// Pixels compared.
    pub pixels: usize,
    /// Root-mean-square difference over the compared pixels near a depth discontinuity
    /// (silhouettes, contacts; [`compare_with_edges`]); NaN where not measured.
    pub edge_rmse: f32,
}

/// Compares `estimate` with `reference` over the pixels where `mask` is true. Both are
/// row-major images of width `width`.
pub fn compare(reference: &[f32], estimate: &[f32], mask: &[bool], width: usize) -> AoError {
    let (rmse, bias, pixels) = differences(reference, estimate, mask);
    AoError {
        rmse,
        bias,
        ssim: ssim(reference, estimate, mask, width),
        pixels,
        edge_rmse: f32::NAN,
    }
}

/// RMSE and mean of (estimate - reference) over the pixels where `mask` is true, and
/// how many those are.
fn differences(reference: &[f32], estimate: &[f32], mask: &[bool]) -> (f32, f32, usize) {
    assert_eq!(reference.len(), estimate.len());
    assert_eq!(reference.len(), mask.len());
    let pixels: Vec<usize> = (0..mask.len()).filter(|&i| mask[i]).collect();
    let n = pixels.len().max(1) as f64;
    let (mut squared, mut difference) = (0.0f64, 0.0f64);
    for &i in &pixels {
        let d = (estimate[i] - reference[i]) as f64;
        squared += d * d;
        difference += d;
    }
    (
        (squared / n).sqrt() as f32,
        (difference / n) as f32,
        pixels.len(),
    )
}

/// [`compare`], and the RMSE over the compared pixels that are also in `band` (the
/// pixels near a depth discontinuity: `ReferenceAo::edge_band`); NaN if there are none.
pub fn compare_with_edges(
    reference: &[f32],
    estimate: &[f32],
    mask: &[bool],
    band: &[bool],
    width: usize,
) -> AoError {
    assert_eq!(band.len(), mask.len());
    let edge_mask: Vec<bool> = mask.iter().zip(band).map(|(m, b)| *m && *b).collect();
    let (edge_rmse, _, edge_pixels) = differences(reference, estimate, &edge_mask);
    AoError {
        edge_rmse: if edge_pixels == 0 {
            f32::NAN
        } else {
            edge_rmse
        },
        ..compare(reference, estimate, mask, width)
    }
}

/// Mean SSIM over masked pixels, each with the statistics of the masked pixels of its
/// 7x7 window (windows with fewer than 10 such pixels are skipped).
fn ssim(a: &[f32], b: &[f32], mask: &[bool], width: usize) -> f32 {
    const C1: f64 = 0.01 * 0.01;
    const C2: f64 = 0.03 * 0.03;
    let height = a.len() / width;
    let (mut total, mut windows) = (0.0f64, 0usize);
    for y in 0..height {
        for x in 0..width {
            if !mask[y * width + x] {
                continue;
            }
            let (mut n, mut sa, mut sb, mut saa, mut sbb, mut sab) =
                (0.0f64, 0.0, 0.0, 0.0, 0.0, 0.0);
            for wy in y.saturating_sub(3)..(y + 4).min(height) {
                for wx in x.saturating_sub(3)..(x + 4).min(width) {
                    let i = wy * width + wx;
                    if !mask[i] {
                        continue;
                    }
                    let (va, vb) = (a[i] as f64, b[i] as f64);
                    n += 1.0;
                    sa += va;
                    sb += vb;
                    saa += va * va;
                    sbb += vb * vb;
                    sab += va * vb;
                }
            }
            if n < 10.0 {
                continue;
            }
            let (ma, mb) = (sa / n, sb / n);
            let (va, vb, cov) = (saa / n - ma * ma, sbb / n - mb * mb, sab / n - ma * mb);
            total += ((2.0 * ma * mb + C1) * (2.0 * cov + C2))
                / ((ma * ma + mb * mb + C1) * (va + vb + C2));
            windows += 1;
        }
    }
    if windows == 0 {
        f32::NAN
    } else {
        (total / windows as f64) as f32
    }
}

/// The radius the G-buffer depth is shown with when read back through
/// `NprDebugView::Depth` for masking (value 0.5 at 16 radii = 8 units away).
pub const DEPTH_VIEW_RADIUS: f32 = 0.5;

/// The settings the G-buffer depth is shown with for masking: [`DEPTH_VIEW_RADIUS`] at
/// full resolution (one depth per pixel, as the reference has).
pub fn depth_view_ssao() -> bevy_npr_ssao::prelude::Ssao {
    use bevy_npr_ssao::prelude::*;
    Ssao {
        radius: DEPTH_VIEW_RADIUS,
        resolution: AoResolution::Full,
        ..Ssao::high()
    }
}

/// View depths read back from an `NprDebugView::Depth` image rendered with
/// `Ssao::radius = DEPTH_VIEW_RADIUS` (it shows `1 / (1 + depth / (16 radius))`): for
/// each pixel the depth and the depth one byte step spans there (infinite for sky).
pub fn depths_from_debug_view(rgba: &[u8]) -> Vec<(f32, f32)> {
    let scale = 16.0 * DEPTH_VIEW_RADIUS;
    rgba.chunks_exact(4)
        .map(|p| {
            let v = p[0] as f32 / 255.0;
            (scale * (1.0 / v - 1.0), scale / (255.0 * v * v))
        })
        .collect()
}

/// Whether the GPU (depths from [`depths_from_debug_view`]) saw the reference's
/// surface at a pixel: view depths within 5% and one byte step.
pub fn same_surface(gpu_depths: &[(f32, f32)]) -> impl Fn(usize, f32) -> bool + '_ {
    |i, depth| {
        let (gpu, step) = gpu_depths[i];
        gpu.is_finite() && (gpu - depth).abs() <= 0.05 * depth + step
    }
}
