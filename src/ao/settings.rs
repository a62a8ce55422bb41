//! The public settings of the AO chain: [`Ssao`] on a camera, with its
//! [`AoMethod`], [`AoResolution`] and [`AoBlur`].

use bevy::{
    core_pipeline::prepass::{DepthPrepass, NormalPrepass},
    prelude::*,
};

pub use super::blur_settings::AoBlur;
pub use super::method::AoMethod;
use crate::validation::{Fixes, Sanitize};

/// Screen-space ambient occlusion for a 3D camera, multiplied into the lit colour of
/// opaque geometry (the paper multiplies AO, it does not add it).
///
/// With the paper's [`AoMethod::Hemisphere`], for every pixel `samples` points are
/// taken in the hemisphere of radius `radius` around the surface normal; a point is
/// occluded when the depth buffer holds a surface in front of it. With
/// [`AoMethod::Horizon`] the depth buffer is marched along a few screen-space
/// directions instead, for the cosine-weighted visibility within `radius`. The noisy
/// result is blurred (see [`AoBlur`]) and applied after the
/// opaque main pass, before transparent geometry, so glass is not darkened.
///
/// Requires [`DepthPrepass`] and [`NormalPrepass`] (added automatically). Works with
/// MSAA: the AO is computed from sample 0 of the multisampled prepass and multiplied
/// into every sample, so edges stay anti-aliased (on wasm, where WebGL2 cannot read
/// multisampled textures, MSAA is switched off with one warning). Out-of-range fields
/// are clamped when the settings are extracted, with one warning per field.
///
/// # Cost
/// Per frame: one G-buffer pass, one SSAO pass of `samples` depth reads per pixel
/// (`2 * directions * steps` with [`AoMethod::Horizon`]),
/// one or two blur passes, and one blended fullscreen pass over the colour target.
/// At [`AoResolution::Half`] the first three run on a quarter of the pixels.
/// Textures at the AO resolution: one 64-bit G-buffer (linear depth + packed normal)
/// and two or three `R8Unorm` AO textures. Cameras without this component pay nothing.
/// A `tint` costs nothing: the composite blends a colour either way.
#[derive(Component, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Component, Default, Debug, Clone, PartialEq)]
#[require(DepthPrepass, NormalPrepass)]
pub struct Ssao {
    /// Radius of the sampled hemisphere, in world units. Occluders farther than this
    /// from the shaded point fade out (the paper's range check, made smooth).
    pub radius: f32,
    /// Exponent applied to the visibility, at least [`Ssao::MIN_INTENSITY`]: 1 is the
    /// raw estimate, larger values darken creases more, smaller lighten them. To turn
    /// the AO off, remove the component (which costs nothing), not the intensity.
    pub intensity: f32,
    /// Depth tolerance as a fraction of `radius`: a sample is occluded only when the
    /// depth buffer is in front of it by more than `bias * radius`. Hides self-occlusion
    /// on flat and finely tessellated surfaces; being relative, it means the same at any
    /// scene scale.
    pub bias: f32,
    /// How thick, in radii, whatever the depth buffer shows is taken to be, by
    /// [`AoMethod::Horizon`] (the hemisphere ignores it): a surface blocks the
    /// directions between its front and a point this far behind it along the view
    /// ray. Large values suit solid scenes (bodies, walls, terrain: 2, the default);
    /// thin geometry in front of other geometry (branches, fences, foliage) wants
    /// about 0.5, or every thin thing casts a shadow as if it were a wall. At least
    /// [`Ssao::MIN_THICKNESS`]. Costs nothing either way.
    pub thickness: f32,
    /// Which estimator computes the AO, with its sample counts.
    pub method: AoMethod,
    /// Resolution at which AO is computed.
    pub resolution: AoResolution,
    /// How the noisy AO is smoothed before it is applied.
    pub blur: AoBlur,
    /// The colour full occlusion darkens towards: the lit colour is multiplied by
    /// `mix(tint, white, visibility)`, per channel. Black (the default) is the paper's
    /// plain darkening; a cool blue makes creases read as painted shade instead of
    /// dirt. Channels clamp to `0..=1`; alpha is ignored.
    pub tint: Color,
    /// How the AO meets the lit colour of [`ToonMaterial`](crate::toon::ToonMaterial)
    /// meshes: multiplied in (the paper, the default), darkening only their ambient
    /// light, or lowering their bands. Other materials are always multiplied.
    pub apply: AoApply,
}

/// How a camera's AO meets the lit colour of its
/// [`ToonMaterial`](crate::toon::ToonMaterial) meshes. Every other material (Bevy's
/// `StandardMaterial` too) has its colour multiplied by the AO whatever this says: its
/// lighting is finished before the AO is applied, so it cannot be split afterwards.
///
/// A material that writes its own normal prepass with an alpha below 1 (other than
/// `ToonMaterial`) is taken for a toon one by the composite and gets no AO in the two
/// other modes: Bevy's prepass writes 1.
///
/// # Who applies it, and the cost
/// Each frame, from the meshes the camera sees (`VisibleEntities`, and meshes with
/// `NoCpuCulling`):
/// - only toon meshes (a blended `StandardMaterial` does not count: it draws after
///   the AO): the toon materials apply the AO in every mode, [`Multiply`](Self::Multiply)
///   included, and no composite pass runs. The AO's texels, with the G-buffer's depth
///   and normal at each, are copied by one pass at the AO's resolution into a shared
///   `Rg32Uint` texture, from which toon materials upsample the AO depth-aware as the
///   composite would; that costs less than the composite's fullscreen blend over the
///   main texture (every sample with MSAA): the README's frame table. With MSAA each
///   surface along an edge takes the AO of its own texels (the composite takes one
///   surface's for the pixel);
/// - toon meshes and others: under `Multiply` the composite alone (drawing the AO for
///   the toon materials as well costs more); under the two others both, the composite
///   testing each pixel's mark to skip toon pixels;
/// - no toon mesh: the composite alone, whatever the mode.
///
/// Opaque toon materials always read four texels of the material AO texture per pixel
/// and its use texel (one texel of no occlusion while no camera with `Ssao` sees toon
/// meshes). The texture is held at the largest AO size of the cameras with `Ssao` that
/// see toon meshes, whoever applies their AO, so that a mesh moving in and out of view
/// reallocates nothing. While it is larger than a texel, a 3D camera whose toon
/// materials do not apply its AO clears it (once, until a camera draws into it again),
/// so that its toon meshes read "no occlusion". The first such camera (or the last to
/// go), or an AO growing past the texture, rebuilds every toon material's bind group
/// once, in the render world (no asset event, no new pipelines).
#[derive(Reflect, Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[reflect(Default, Debug, Clone, PartialEq, Hash)]
pub enum AoApply {
    /// The paper: the lit colour times the AO (towards [`Ssao::tint`]): by the
    /// composite after the opaque pass, or by the toon materials themselves where they
    /// are all the camera sees (below).
    #[default]
    Multiply,
    /// The AO darkens only light that is not direct: the material's ambient
    /// (`ToonShading::shadow_color`), by the share of the lights' brightness that does
    /// not reach the pixel (all of it in the shade of every light, none in full sun),
    /// and the lowest band that shadowed pixels keep. A sun-lit crease stays as bright
    /// as without AO; the same crease in shadow darkens (towards [`Ssao::tint`]). Close
    /// to Bevy's own meaning of AO (which darkens indirect light everywhere).
    AmbientOnly,
    /// Occlusion lowers a pixel's banded light by whole bands (ramp texels) instead of
    /// darkening it smoothly: an occlusion of `o` lowers `round(o * bands)` bands, so
    /// the AO reads as drawn shading and the pixel keeps one of the band colours. The
    /// ambient and smooth [`ToonLight`](crate::toon::ToonLight)s are left as they are;
    /// [`Ssao::tint`] has no effect on toon meshes.
    BandShift,
}

/// Resolution at which AO is computed, relative to the camera's viewport. The default
/// is `Half`, as in [`Ssao::default`] and every preset but `ultra()`: on the measured
/// trade of time against error (`docs/tradeoff.md`) half-resolution points make the
/// front everywhere but at its most accurate end.
#[derive(Reflect, Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[reflect(Default, Debug, Clone, PartialEq, Hash)]
pub enum AoResolution {
    /// One AO sample per pixel.
    Full,
    /// One AO sample per 2x2 pixels (a quarter of the cost), upsampled depth-aware.
    #[default]
    Half,
}

impl AoResolution {
    /// Full-resolution pixels per AO pixel along each axis.
    pub fn divisor(self) -> u32 {
        match self {
            AoResolution::Full => 1,
            AoResolution::Half => 2,
        }
    }

    /// Size of the AO textures for a viewport: rounded up, never zero.
    pub fn texture_size(self, viewport: UVec2) -> UVec2 {
        let divisor = self.divisor();
        UVec2::new(viewport.x.div_ceil(divisor), viewport.y.div_ceil(divisor)).max(UVec2::ONE)
    }
}

impl Default for Ssao {
    fn default() -> Self {
        Self::high()
    }
}

impl Ssao {
    /// Smallest radius: a finite radius at or below zero clamps to it (a micron in a
    /// metre-scale scene).
    pub const MIN_RADIUS: f32 = 1e-6;

    /// Smallest intensity: a finite intensity below it clamps to it (a crease of AO
    /// 0.5 then reads 0.993).
    pub const MIN_INTENSITY: f32 = 0.01;

    /// Smallest thickness, in radii: a finite thickness below it clamps to it (at 0
    /// nothing would occlude).
    pub const MIN_THICKNESS: f32 = 0.01;

    /// Largest thickness, in radii: beyond it nothing changes (every read blocks down
    /// to the edge of its slice), and an infinite one would be no direction.
    pub const MAX_THICKNESS: f32 = 1000.0;

    /// The presets by name, cheapest first: what the inspector's buttons and the
    /// tradeoff sweep offer.
    pub const PRESETS: [(&'static str, Ssao); 4] = [
        ("low", Self::low()),
        ("medium", Self::medium()),
        ("high", Self::high()),
        ("ultra", Self::ultra()),
    ];

    // The presets come from the measured trade of GPU time against error
    // (`examples/tradeoff`, six scenes at 320x240, and the presets alone at 1024x1024
    // in docs/1024/; re-measured with the visibility bitmask and its evenly spread
    // reads, README "Speed for accuracy"): at half resolution with the box blur,
    // horizon 2x4 is as accurate as 4x4 (mean RMSE 0.060 against 0.059, worst 0.126
    // against 0.125) at 0.28-0.41 of Bevy High's time against 0.38-0.51, so it is
    // `high()`; 1x4 (mean 0.066, worst 0.124, 0.21-0.29x) is `medium()`. `ultra()` is
    // 2x8 at full resolution with the bilateral blur, the most accurate on the five
    // solid scenes (mean 0.036); on thin branches it needs a smaller `thickness`
    // (0.207 at 2). Temporal accumulation barely moves any point (what error is left
    // is bias, not noise), so no preset turns it on.

    /// Cheapest: the paper's hemisphere estimator, 16 samples at half resolution, the
    /// paper's 4x4 box blur.
    pub const fn low() -> Self {
        Self {
            method: AoMethod::hemisphere(16),
            ..Self::high()
        }
    }

    /// The horizon method, 1 direction of 4 steps (8 reads), half resolution, box
    /// blur.
    pub const fn medium() -> Self {
        Self {
            method: AoMethod::horizon(1, 4),
            ..Self::high()
        }
    }

    /// The horizon method, 2 directions of 4 steps (16 reads), half resolution, box
    /// blur. The default.
    pub const fn high() -> Self {
        Self {
            radius: 0.5,
            intensity: 1.5,
            bias: 0.05,
            thickness: 2.0,
            method: AoMethod::horizon(2, 4),
            resolution: AoResolution::Half,
            blur: AoBlur::Box,
            tint: Color::BLACK,
            apply: AoApply::Multiply,
        }
    }

    /// The horizon method, 2 directions of 8 steps (32 reads) at full resolution,
    /// bilateral blur: the most accurate preset on five of six scenes (RMSE 0.025 on
    /// the room, 0.030 on rocks, 0.035 on the statue at 320x240); on thin branches
    /// set `thickness` to about 0.5 (at 2, 0.207 against `high()`'s 0.126).
    pub const fn ultra() -> Self {
        Self {
            method: AoMethod::horizon(2, 8),
            resolution: AoResolution::Full,
            blur: AoBlur::bilateral(),
            ..Self::high()
        }
    }

    /// Depth reads per AO pixel the estimator makes: the cost of the SSAO pass.
    pub const fn reads_per_pixel(&self) -> u32 {
        self.method.reads_per_pixel()
    }
}

/// A radius, intensity or bias that is not a number falls back to [`Ssao::high`]'s;
/// out of range, it clamps: the radius to at least [`Ssao::MIN_RADIUS`], the
/// intensity to at least [`Ssao::MIN_INTENSITY`], the bias to `0..=1`, the thickness
/// to [`Ssao::MIN_THICKNESS`]`..=`[`Ssao::MAX_THICKNESS`] (not finite: `high()`'s);
/// the hemisphere's sample count to
/// `1..=256`, the horizon method's directions to `1..=16` and steps to `1..=32`; a tint with a
/// channel that is not a number falls back to black, and its channels clamp to `0..=1`
/// (above 1 it would brighten creases).
impl Sanitize for Ssao {
    fn sanitized(&self) -> (Self, Vec<&'static str>) {
        let defaults = Self::high();
        let (mut out, mut fixes) = (*self, Fixes::default());
        let max = f32::MAX;
        fixes.float(
            "radius",
            &mut out.radius,
            Self::MIN_RADIUS,
            max,
            defaults.radius,
        );
        fixes.float(
            "intensity",
            &mut out.intensity,
            Self::MIN_INTENSITY,
            max,
            defaults.intensity,
        );
        fixes.float("bias", &mut out.bias, 0.0, 1.0, defaults.bias);
        fixes.float(
            "thickness",
            &mut out.thickness,
            Self::MIN_THICKNESS,
            Self::MAX_THICKNESS,
            defaults.thickness,
        );
        out.method.sanitize_into(&mut fixes);
        out.blur.sanitize_into(&mut fixes);
        // Occlusion darkens: a tint channel above 1 would brighten creases.
        fixes.unit_color("tint", &mut out.tint, defaults.tint);
        (out, fixes.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_in_cost_order() {
        for (name, preset) in Ssao::PRESETS {
            assert_eq!(preset.sanitized().1, Vec::<&str>::new(), "{name}");
        }
        // Reads of the two estimators cost differently (`low()`'s 16 hemisphere reads
        // and `medium()`'s 8 horizon reads take about the same time): the horizon
        // presets are in order among themselves.
        let cost =
            |s: Ssao| s.reads_per_pixel() / (s.resolution.divisor() * s.resolution.divisor());
        let costs: Vec<u32> = Ssao::PRESETS[1..].iter().map(|(_, s)| cost(*s)).collect();
        assert!(costs.windows(2).all(|w| w[0] <= w[1]), "{costs:?}");
        assert_eq!(Ssao::default(), Ssao::high());
        assert_eq!(Ssao::default().blur, AoBlur::default());
        assert_eq!(Ssao::default().method, AoMethod::default());
        assert_eq!(Ssao::default().resolution, AoResolution::default());
    }

    #[test]
    fn sanitize_falls_back_to_defaults_and_clamps_counts() {
        let wild = Ssao {
            radius: f32::NAN,
            intensity: -1.0,
            bias: f32::INFINITY,
            thickness: 0.0,
            method: AoMethod::horizon(0, 99),
            resolution: AoResolution::Half,
            blur: AoBlur::Bilateral {
                radius: 99,
                depth_sigma: 0.0,
                normal_sigma: f32::NAN,
            },
            tint: Color::linear_rgb(f32::NAN, 0.2, 0.3),
            apply: AoApply::Multiply,
        };
        let (fixed, fields) = wild.sanitized();
        assert_eq!(
            fields,
            [
                "radius",
                "intensity",
                "bias",
                "thickness",
                "method.directions",
                "method.steps",
                "blur.radius",
                "blur.depth_sigma",
                "blur.normal_sigma",
                "tint"
            ]
        );
        assert_eq!(fixed.tint.to_linear(), Color::BLACK.to_linear());
        assert_eq!(fixed.thickness, Ssao::MIN_THICKNESS);
        let huge = Ssao {
            thickness: 1e9,
            ..default()
        };
        assert_eq!(huge.sanitized().0.thickness, Ssao::MAX_THICKNESS);
        // A tint brighter than white would lighten creases: clamped.
        let bright = Ssao {
            tint: Color::linear_rgb(2.0, 0.5, 0.0),
            ..default()
        };
        let (bright_fixed, bright_fields) = bright.sanitized();
        assert_eq!(bright_fields, ["tint"]);
        assert_eq!(
            bright_fixed.tint.to_linear(),
            LinearRgba::rgb(1.0, 0.5, 0.0)
        );
        // Not a number: the default.
        assert_eq!(fixed.radius, 0.5);
        assert_eq!(fixed.bias, 0.05);
        // Finite and out of range: the nearest bound.
        assert_eq!(fixed.intensity, Ssao::MIN_INTENSITY);
        assert_eq!(fixed.resolution, AoResolution::Half);
        assert_eq!(fixed.method, AoMethod::horizon(1, AoMethod::MAX_STEPS));
        assert_eq!(
            fixed.blur,
            AoBlur::Bilateral {
                radius: AoBlur::MAX_RADIUS,
                depth_sigma: AoBlur::MIN_SIGMA,
                normal_sigma: 0.4
            }
        );
        let negative = Ssao {
            radius: -2.0,
            bias: 7.0,
            ..default()
        };
        let (fixed, _) = negative.sanitized();
        assert_eq!((fixed.radius, fixed.bias), (Ssao::MIN_RADIUS, 1.0));
        let hemisphere = |samples| Ssao {
            method: AoMethod::hemisphere(samples),
            ..default()
        };
        let (none, fields) = hemisphere(0).sanitized();
        assert_eq!(
            (none.method, fields),
            (AoMethod::hemisphere(1), vec!["method.samples"])
        );
        assert_eq!(
            hemisphere(10_000).sanitized().0.method,
            AoMethod::hemisphere(AoMethod::MAX_SAMPLES)
        );
        // Valid extremes are kept as they are.
        let edge = Ssao {
            intensity: Ssao::MIN_INTENSITY,
            bias: 0.0,
            method: AoMethod::hemisphere(AoMethod::MAX_SAMPLES),
            ..default()
        };
        assert_eq!(edge.sanitized(), (edge, vec![]));
        assert_eq!(AoBlur::None.sanitized(), (AoBlur::None, vec![]));
        assert_eq!(
            AoBlur::bilateral().sanitized(),
            (AoBlur::bilateral(), vec![])
        );
    }

    #[test]
    fn ao_textures_round_up_and_never_vanish() {
        assert_eq!(
            AoResolution::Half.texture_size(UVec2::new(5, 1)),
            UVec2::new(3, 1)
        );
        assert_eq!(AoResolution::Half.texture_size(UVec2::ZERO), UVec2::ONE);
        assert_eq!(
            AoResolution::Full.texture_size(UVec2::new(7, 3)),
            UVec2::new(7, 3)
        );
    }
}
