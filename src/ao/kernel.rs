//! Deterministic SSAO sample kernel and rotation noise, generated on the CPU.
//!
//! The kernel is a low-discrepancy set of points in the unit hemisphere around +Z
//! (tangent space: +Z is the surface normal): directions on a golden-angle spiral,
//! cosine-distributed, lengths `0.1 + 0.9 sqrt(t)` with `t` from a van der Corput
//! sequence. Per unit volume that is denser near the shaded point than a uniform
//! spread (density falling as `1/r`), but far less so than the common `t^2`: measured
//! against a ray-traced reference (`examples/tradeoff`), `t^2` starves the outer
//! half ball and reads wide corners too light (RMSE 0.135 on the room, bias +0.08, at
//! the settings `Ssao::high()` had when it was a hemisphere preset; it is the horizon
//! method now and uses no kernel, `low()` does); `sqrt(t)` gives 0.094 (bias +0.06)
//! there and 0.099 -> 0.077 on the statue, at the same cost.

use bevy::math::{Vec3, Vec4};

/// Samples never point closer than this to the tangent plane (as the Z component of
/// the unit direction): grazing samples only measure the surface's own tessellation.
const MIN_ELEVATION: f32 = 0.15;
/// Shortest sample, as a fraction of the radius.
const MIN_LENGTH: f32 = 0.1;

/// `count` kernel points in the unit hemisphere `z > 0`, all of length `<= 1`.
/// Same input, same output, on every machine.
pub fn hemisphere_kernel(count: u32) -> Vec<Vec3> {
    phase_kernel(count, 0, 1)
}

/// Phase `phase` of `phases` kernels of `count` points that together are one kernel of
/// `count * phases` points (directions every `phases`-th of that kernel's, lengths one
/// contiguous block of its van der Corput sequence, so each phase alone is spread from
/// short to long): what temporal accumulation cycles through, one phase a frame.
pub fn phase_kernel(count: u32, phase: u32, phases: u32) -> Vec<Vec3> {
    let golden_angle = core::f32::consts::PI * (3.0 - 5.0f32.sqrt());
    let (phases, phase) = (phases.max(1), phase % phases.max(1));
    let total = count * phases;
    (0..count)
        .map(|j| {
            let i = j * phases + phase;
            let u = (i as f32 + 0.5) / total as f32;
            // Cosine-weighted elevation: z = sqrt(1 - u), clamped off the tangent plane.
            let z = (1.0 - u).sqrt().max(MIN_ELEVATION);
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = golden_angle * i as f32;
            let direction = Vec3::new(r * phi.cos(), r * phi.sin(), z).normalize();
            let t = van_der_corput(phase * count + j + 1);
            direction * (MIN_LENGTH + (1.0 - MIN_LENGTH) * t.sqrt())
        })
        .collect()
}

/// Radical inverse of `i` in base 2: a well-spread sequence in `[0, 1)`.
fn van_der_corput(i: u32) -> f32 {
    i.reverse_bits() as f32 / 4_294_967_296.0
}

/// Side of the rotation-noise tile, in pixels: the AO passes index the tile by
/// `pixel % NOISE_TILE` and the box blur averages one tile. Reaches WGSL as the shader
/// def `NOISE_TILE` (`resources.rs`).
pub const NOISE_TILE: usize = 4;
/// Texels of the noise tile.
pub const NOISE_TEXELS: usize = NOISE_TILE * NOISE_TILE;

/// The tile of unit rotation vectors in the tangent plane (Z = 0) that turns the
/// kernel per pixel; the box blur averages exactly one tile.
pub fn rotation_noise() -> [Vec4; NOISE_TEXELS] {
    phase_noise(0, 1)
}

/// [`rotation_noise`] turned by `phase / phases` of the step between its angles: over
/// the phases the tile covers `16 * phases` evenly spread angles.
pub fn phase_noise(phase: u32, phases: u32) -> [Vec4; NOISE_TEXELS] {
    let offset = (phase % phases.max(1)) as f32 / phases.max(1) as f32;
    // A 4x4 ordered (Bayer) permutation of 16 evenly spread angles, so neighbouring
    // pixels get very different rotations and one tile covers the full circle.
    const BAYER: [u32; NOISE_TEXELS] = [0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5];
    core::array::from_fn(|i| {
        let angle = (BAYER[i] as f32 + 0.5 + offset) / NOISE_TEXELS as f32 * core::f32::consts::TAU;
        Vec4::new(angle.cos(), angle.sin(), 0.0, 0.0)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernel_is_deterministic() {
        assert_eq!(hemisphere_kernel(64), hemisphere_kernel(64));
    }

    #[test]
    fn kernel_points_lie_in_unit_hemisphere() {
        for count in [1, 2, 7, 32, 256] {
            let kernel = hemisphere_kernel(count);
            assert_eq!(kernel.len(), count as usize);
            for p in kernel {
                assert!(p.is_finite());
                assert!(p.z > 0.0, "{p} below the tangent plane");
                assert!(p.length() <= 1.0 + 1e-6, "{p} longer than 1");
                assert!(p.length() >= MIN_LENGTH - 1e-6);
                assert!(p.z / p.length() >= MIN_ELEVATION - 1e-6);
            }
        }
    }

    #[test]
    fn kernel_is_denser_near_the_centre() {
        let kernel = hemisphere_kernel(256);
        let inner = kernel.iter().filter(|p| p.length() < 0.5).count();
        // Lengths 0.1 + 0.9 sqrt(t) with t uniform: P(length < 0.5) = (0.4/0.9)^2 ~ 0.2,
        // above the 0.125 of points spread uniformly through the half ball.
        assert!(inner as f32 / 256.0 > 0.16, "{inner} of 256 inside r = 0.5");
        let outer = kernel.iter().filter(|p| p.length() > 0.75).count();
        assert!(outer as f32 / 256.0 > 0.4, "{outer} of 256 beyond r = 0.75");
    }

    #[test]
    fn kernel_covers_all_azimuths() {
        let kernel = hemisphere_kernel(32);
        let mut quadrants = [0; 4];
        for p in &kernel {
            quadrants[(p.x >= 0.0) as usize * 2 + (p.y >= 0.0) as usize] += 1;
        }
        assert!(quadrants.iter().all(|&q| q >= 5), "{quadrants:?}");
    }

    #[test]
    fn phases_together_are_one_kernel_and_each_is_spread() {
        let (count, phases) = (8, 8);
        let mut directions: Vec<Vec3> = Vec::new();
        for phase in 0..phases {
            let kernel = phase_kernel(count, phase, phases);
            assert_eq!(kernel.len(), count as usize);
            let lengths: Vec<f32> = kernel.iter().map(|p| p.length()).collect();
            let (short, long) = lengths
                .iter()
                .fold((1.0f32, 0.0f32), |(a, b), &l| (a.min(l), b.max(l)));
            // van der Corput blocks of 8: each phase has short and long samples.
            assert!(short < 0.5 && long > 0.8, "phase {phase}: {lengths:?}");
            for p in &kernel {
                assert!(p.z > 0.0 && p.length() <= 1.0 + 1e-6);
            }
            directions.extend(kernel.iter().map(|p| p.normalize()));
        }
        // The phases' directions are the 64-point kernel's.
        let full: Vec<Vec3> = hemisphere_kernel(count * phases)
            .iter()
            .map(|p| p.normalize())
            .collect();
        for d in &full {
            assert!(directions.iter().any(|e| (*e - *d).length() < 1e-5));
        }
        assert_eq!(phase_kernel(32, 0, 1), hemisphere_kernel(32));
    }

    #[test]
    fn noise_phases_turn_the_tile() {
        let angles = |phase| -> Vec<f32> {
            phase_noise(phase, 8)
                .iter()
                .map(|v| v.y.atan2(v.x))
                .collect()
        };
        assert_eq!(phase_noise(0, 8), rotation_noise());
        let (a, b) = (angles(0), angles(1));
        let step = core::f32::consts::TAU / 16.0 / 8.0;
        for (x, y) in a.iter().zip(&b) {
            let d = (y - x).rem_euclid(core::f32::consts::TAU);
            assert!((d - step).abs() < 1e-5, "{d} vs {step}");
        }
    }

    #[test]
    fn noise_vectors_are_unit_and_tangent() {
        let noise = rotation_noise();
        for v in noise {
            assert!((v.truncate().length() - 1.0).abs() < 1e-6);
            assert_eq!(v.z, 0.0);
        }
        let mut sorted: Vec<_> = noise.iter().map(|v| v.y.atan2(v.x)).collect();
        sorted.sort_by(f32::total_cmp);
        sorted.dedup();
        assert_eq!(sorted.len(), 16, "all 16 rotations distinct");
    }
}
