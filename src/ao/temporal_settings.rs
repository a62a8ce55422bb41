//! [`TemporalAo`], the camera component that accumulates a camera's AO over frames
//! (its pass is `temporal.rs`).

use bevy::{core_pipeline::prepass::MotionVectorPrepass, prelude::*};

use super::settings::Ssao;
use crate::validation::{Fixes, Sanitize};

/// Temporal accumulation of a camera's AO: off unless this component is on the camera
/// (beside [`Ssao`], which it requires, with Bevy's [`MotionVectorPrepass`]).
///
/// Each frame the SSAO pass turns its noise tile and, for the hemisphere method, takes
/// the next of [`TemporalAo::KERNEL_PHASES`] kernels that together form one kernel of
/// `KERNEL_PHASES * samples` points; the raw AO is then blended into last frame's,
/// reprojected with the motion vectors. History is rejected where the surface is not
/// the same (depth or normal differ: an object moved away, a disocclusion) and clamped
/// to the range of the current AO around the pixel, so moving objects leave no trail.
/// A still camera's AO converges to the mean of the last `max_frames` frames: 8 samples
/// over 8 frames reach what 64 samples give in one.
///
/// # Cost
/// One fullscreen pass of 10 reads per AO pixel, Bevy's motion-vector prepass, two
/// history textures of 8 bytes per AO pixel (a 1920x1080 camera at full resolution:
/// 2 x 8 x 2,073,600 bytes, 32 MiB; at half resolution 8 MiB) and the accumulated AO
/// (one byte per AO pixel). Cameras without it pay nothing.
#[derive(Component, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Component, Default, Debug, Clone, PartialEq)]
#[require(Ssao, MotionVectorPrepass)]
pub struct TemporalAo {
    /// Most frames a pixel's history averages, `1..=64`: more is smoother on a still
    /// camera, but a change of lighting-independent occlusion (a door opening) takes
    /// as many frames to show. 1 turns accumulation off.
    pub max_frames: u32,
    /// How much the surface's depth may differ from last frame's at the reprojected
    /// pixel, relative to the depth (0.02 = 2 %), before the history is dropped;
    /// `1e-4..=1` (`MIN_DEPTH_TOLERANCE`).
    pub depth_tolerance: f32,
}

impl Default for TemporalAo {
    /// 8 frames (one full turn of the kernel phases), 2 % depth tolerance.
    fn default() -> Self {
        Self {
            max_frames: Self::KERNEL_PHASES,
            depth_tolerance: 0.02,
        }
    }
}

impl TemporalAo {
    /// Frames over which the kernel and the noise tile turn once.
    pub const KERNEL_PHASES: u32 = 8;
    /// Longest history.
    pub const MAX_FRAMES: u32 = 64;
    /// Smallest depth tolerance.
    pub const MIN_DEPTH_TOLERANCE: f32 = 1e-4;
}

/// Frames clamp to `1..=64`; a depth tolerance that is not a number falls back to the
/// default, one out of range clamps to `1e-4..=1`.
impl Sanitize for TemporalAo {
    fn sanitized(&self) -> (Self, Vec<&'static str>) {
        let (mut out, mut fixes) = (*self, Fixes::default());
        fixes.count("max_frames", &mut out.max_frames, 1, Self::MAX_FRAMES);
        fixes.float(
            "depth_tolerance",
            &mut out.depth_tolerance,
            Self::MIN_DEPTH_TOLERANCE,
            1.0,
            Self::default().depth_tolerance,
        );
        (out, fixes.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporal_settings_sanitize() {
        let wild = TemporalAo {
            max_frames: 0,
            depth_tolerance: f32::NAN,
        };
        let (fixed, fields) = wild.sanitized();
        assert_eq!(fields, ["max_frames", "depth_tolerance"]);
        assert_eq!(fixed.max_frames, 1);
        assert_eq!(fixed.depth_tolerance, TemporalAo::default().depth_tolerance);
        let (fixed, _) = TemporalAo {
            max_frames: 1000,
            depth_tolerance: -1.0,
        }
        .sanitized();
        assert_eq!(
            (fixed.max_frames, fixed.depth_tolerance),
            (TemporalAo::MAX_FRAMES, TemporalAo::MIN_DEPTH_TOLERANCE)
        );
        assert_eq!(TemporalAo::default().sanitized().1, Vec::<&str>::new());
    }
}
