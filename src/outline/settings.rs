//! The public settings of the outline stage: [`Outlines`] on a camera, one style per
//! line class, and their GPU form.

use bevy::{
    core_pipeline::prepass::{DepthPrepass, NormalPrepass},
    prelude::*,
    render::render_resource::ShaderType,
};

pub use super::suggestive::SuggestiveStyle;
use crate::validation::{Fixes, Sanitize};

/// Outlines on silhouettes, ridges (convex creases) and valleys (concave creases),
/// each styled on its own, or left out (`None`: the class is neither found nor drawn).
/// A camera component; `Default` draws black lines of the three classes. Without the
/// component, a camera draws no lines and pays nothing.
///
/// Requires [`DepthPrepass`] and [`NormalPrepass`] (added automatically). With MSAA,
/// edges are found from sample 0 of the prepass and the lines drawn on the resolved
/// image, as anti-aliased as without it.
///
/// A [`ToonMaterial`](crate::prelude::ToonMaterial) may hide its surfaces' lines or draw
/// them in [`Outlines::accent_color`] (`ToonShading::outline`).
///
/// # Cost
/// Edge detection (7 depth and 3 normal reads per pixel, the outline mark in the
/// normals' alpha), then the lines. For lines up to 4 pixels wide (the defaults; 16
/// with a [`WidthFalloff`]) the edges are found a 2x2 block of pixels at a time (the
/// block's pixels share 16 depth and 8 normal reads) and one pass draws the lines from
/// the `(ceil(widest / 2) + 1)^2` blocks around each pixel; the blocks are at half the
/// viewport's size on each axis, 1 byte a pixel (`R32Uint`; 2 bytes, `Rg32Uint`, with
/// a falloff). Wider lines take a separable distance search of
/// `2 * ceil(widest / 2) + 1` reads per pixel in each direction (two passes) from flags
/// a pixel a texel, with two `Rgba8Unorm` textures at the viewport's size (as
/// [`NprDebugView::Edges`](crate::prelude::NprDebugView::Edges) takes one). Where
/// [`ridge`](Self::ridge) and [`valley`](Self::valley) are styled alike (the default;
/// [`Outlines::creases_alike`]) every crease is found as one class, with no test of
/// which way it bends: the edge pass costs about a fifth less, and where a ridge meets a
/// valley the two lines are drawn as one (the nearest crease pixel's coverage instead
/// of two overlapping lines, which only changes pixels within a pixel of such a meeting).
/// [`NprDebugView::Edges`](crate::prelude::NprDebugView::Edges) still shows them apart.
/// [`SuggestiveStyle`] adds three passes, an `Rg32Uint` and an `Rg8Unorm` texture when
/// set.
/// Cameras without this component pay nothing.
#[derive(Component, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Component, Default, Debug, Clone, PartialEq)]
#[require(DepthPrepass, NormalPrepass)]
pub struct Outlines {
    /// Lines where a surface ends in front of something farther (or the sky); `None`:
    /// none.
    pub silhouette: Option<SilhouetteStyle>,
    /// Lines on convex creases: the surface bends away from the viewer; `None`: none.
    pub ridge: Option<CreaseStyle>,
    /// Lines on concave creases: the surface bends toward the viewer; `None`: none.
    pub valley: Option<CreaseStyle>,
    /// The colour of every class's lines on surfaces whose material is marked
    /// [`MaterialOutline::Accent`](crate::prelude::MaterialOutline::Accent); its alpha is
    /// the lines' opacity. Default: a dark warm brown.
    pub accent_color: Color,
    /// Lines thinning with distance, so far objects do not turn into clumps of
    /// lines; `None` (the default): every line has its set width.
    pub width_falloff: Option<WidthFalloff>,
    /// Suggestive contours: lines where a smooth surface almost turns away; `None`
    /// (the default): none, at no cost.
    pub suggestive: Option<SuggestiveStyle>,
}

/// How [`Outlines`]' widths fall off with distance: a line on a surface `d` metres in
/// front of the camera (along its view axis) is `width * full_width_distance / d` pixels
/// wide, but never wider than its set width nor thinner than `min_width` (or the set
/// width, if that is smaller). Under an orthographic projection too: there distance does
/// not shrink objects on screen, but lines still thin with depth.
///
/// # Cost
/// Widths are per edge pixel, so the line pass takes the direct search (every flagged
/// pixel within the widest line's reach, from the `(ceil(widest / 2) + 1)^2` 2x2 blocks
/// of flags around each pixel) for lines up to 16 pixels wide, where lines without a
/// falloff take the separable passes past 4; wider lines keep the separable passes and
/// their set widths. The blocks hold each pixel's width scale beside its flags: 2 bytes
/// a pixel instead of 1.
#[derive(Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Default, Debug, Clone, PartialEq)]
pub struct WidthFalloff {
    /// Distance in metres up to which lines have their set width, `> 0`.
    pub full_width_distance: f32,
    /// The thinnest a line gets, in logical pixels, `0..=64`.
    pub min_width: f32,
}

impl Default for WidthFalloff {
    fn default() -> Self {
        Self {
            full_width_distance: 10.0,
            min_width: 1.0,
        }
    }
}

impl Default for Outlines {
    fn default() -> Self {
        Self {
            silhouette: Some(SilhouetteStyle::default()),
            ridge: Some(CreaseStyle::default()),
            valley: Some(CreaseStyle::default()),
            accent_color: Self::DEFAULT_ACCENT,
            width_falloff: None,
            suggestive: None,
        }
    }
}

/// How silhouette lines are found and drawn.
#[derive(Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Default, Debug, Clone, PartialEq)]
pub struct SilhouetteStyle {
    /// Line colour; its alpha is the line's opacity.
    pub color: Color,
    /// Line width in logical pixels (multiplied by the target's scale factor),
    /// [`Outlines::MIN_WIDTH`]`..=64`.
    pub width: f32,
    /// Smallest depth jump that makes a silhouette, relative to the pixel's depth
    /// (0.05 = 5 %), `0..=10`. Relative, so it means the same near and far and at any
    /// scale.
    pub depth_threshold: f32,
}

impl Default for SilhouetteStyle {
    fn default() -> Self {
        Self {
            color: Color::BLACK,
            width: 2.0,
            depth_threshold: 0.05,
        }
    }
}

/// How ridge or valley lines are found and drawn.
#[derive(Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Default, Debug, Clone, PartialEq)]
pub struct CreaseStyle {
    /// Line colour; its alpha is the line's opacity.
    pub color: Color,
    /// Line width in logical pixels (multiplied by the target's scale factor),
    /// [`Outlines::MIN_WIDTH`]`..=64`.
    pub width: f32,
    /// Smallest angle between the normals on the two sides of a crease, in degrees,
    /// `0..=180`.
    pub angle_degrees: f32,
}

impl Default for CreaseStyle {
    fn default() -> Self {
        Self {
            color: Color::BLACK,
            width: 1.5,
            angle_degrees: 35.0,
        }
    }
}

impl Outlines {
    /// Whether ridges and valleys are both drawn, in the same style (colour, width and
    /// angle): then they are found as one crease class (see the type's "Cost").
    pub fn creases_alike(&self) -> bool {
        self.ridge.is_some() && self.ridge == self.valley
    }

    /// Widest supported line, in physical pixels.
    pub const MAX_WIDTH: f32 = 64.0;
    /// Thinnest line a class's style may set, in logical pixels: a class without lines
    /// is `None`, not a width of 0.
    pub const MIN_WIDTH: f32 = 0.1;
    /// Largest supported silhouette depth threshold (a 1000 % jump).
    pub const MAX_DEPTH_THRESHOLD: f32 = 10.0;
    /// [`Outlines::accent_color`]'s default.
    pub const DEFAULT_ACCENT: Color = Color::srgb(0.32, 0.16, 0.08);
}

/// The classes' widths clamp to [`Outlines::MIN_WIDTH`]`..=64` pixels (the suggestive
/// contours' to `..=8`), the falloff's least width to `0..=64`, the depth threshold
/// to `0..=10`, angles to `0..=180`, the falloff's distance to `1e-3..=1e9` m; any of
/// them that is not a number, and a colour (the classes' and `accent_color`) with a
/// channel that is not, falls back to its default.
impl Sanitize for Outlines {
    fn sanitized(&self) -> (Self, Vec<&'static str>) {
        let (mut out, mut fixes) = (*self, Fixes::default());
        let (silhouette, crease) = (SilhouetteStyle::default(), CreaseStyle::default());
        let (min, max) = (Self::MIN_WIDTH, Self::MAX_WIDTH);
        if let Some(s) = &mut out.silhouette {
            fixes.color("silhouette.color", &mut s.color, silhouette.color);
        }
        fixes.color("accent_color", &mut out.accent_color, Self::DEFAULT_ACCENT);
        if let Some(g) = &mut out.suggestive {
            let suggestive = SuggestiveStyle::default();
            fixes.color("suggestive.color", &mut g.color, suggestive.color);
            let widest = SuggestiveStyle::MAX_WIDTH;
            fixes.float(
                "suggestive.width",
                &mut g.width,
                min,
                widest,
                suggestive.width,
            );
            let dip = suggestive.min_dip;
            fixes.float("suggestive.min_dip", &mut g.min_dip, 0.0, 1.0, dip);
            let farthest = SuggestiveStyle::MAX_REACH;
            fixes.count("suggestive.reach", &mut g.reach, 1, farthest);
        }
        if let Some(falloff) = &mut out.width_falloff {
            let defaults = WidthFalloff::default();
            fixes.float(
                "width_falloff.full_width_distance",
                &mut falloff.full_width_distance,
                1e-3,
                1e9,
                defaults.full_width_distance,
            );
            fixes.float(
                "width_falloff.min_width",
                &mut falloff.min_width,
                0.0,
                max,
                defaults.min_width,
            );
        }
        if let Some(s) = &mut out.silhouette {
            fixes.float("silhouette.width", &mut s.width, min, max, silhouette.width);
            fixes.float(
                "silhouette.depth_threshold",
                &mut s.depth_threshold,
                0.0,
                Self::MAX_DEPTH_THRESHOLD,
                silhouette.depth_threshold,
            );
        }
        for (class, style) in [("ridge", &mut out.ridge), ("valley", &mut out.valley)] {
            let Some(style) = style else {
                continue;
            };
            let [color, width, angle] = match class {
                "ridge" => ["ridge.color", "ridge.width", "ridge.angle_degrees"],
                _ => ["valley.color", "valley.width", "valley.angle_degrees"],
            };
            fixes.color(color, &mut style.color, crease.color);
            fixes.float(width, &mut style.width, min, max, crease.width);
            fixes.float(
                angle,
                &mut style.angle_degrees,
                0.0,
                180.0,
                crease.angle_degrees,
            );
        }
        (out, fixes.0)
    }
}

/// Per-view constants of the outline passes. Field order and types match
/// `OutlineSettings` in `common.wgsl`.
#[derive(ShaderType, Clone, Copy, Debug, PartialEq)]
pub struct OutlineSettingsUniform {
    /// Linear RGB, alpha = opacity, of silhouette, ridge and valley lines.
    pub silhouette_color: Vec4,
    pub ridge_color: Vec4,
    pub valley_color: Vec4,
    /// Linear RGB, alpha = opacity, of lines on accent-marked surfaces.
    pub accent_color: Vec4,
    /// Line widths in physical pixels (silhouette, ridge, valley; 0 = off) and, in
    /// `w`, the search radius of the distance passes.
    pub line_widths: Vec4,
    /// Silhouette relative depth jump, ridge and valley cosines of the crease angle.
    pub edge_thresholds: Vec4,
    /// Width falloff: the full-width distance in metres (0: no falloff) and the least
    /// width in physical pixels.
    pub falloff: Vec4,
    /// Linear RGB, alpha = opacity, of suggestive contours.
    pub suggestive_color: Vec4,
    /// Suggestive contours: width in physical pixels (0: off), least dip of `n . v`,
    /// reach in physical pixels, search radius of their line pass.
    pub suggestive: Vec4,
}

impl OutlineSettingsUniform {
    /// The distance passes' search radius in pixels: half the widest line, rounded up.
    pub fn search_radius(&self) -> u32 {
        self.line_widths.w as u32
    }

    /// Whether widths fall off with distance.
    pub fn has_falloff(&self) -> bool {
        self.falloff.x > 0.0
    }

    /// The search radius of the suggestive contours' line pass, if they are drawn.
    pub fn suggestive_radius(&self) -> Option<u32> {
        (self.suggestive.x > 0.0).then_some(self.suggestive.w as u32)
    }

    /// `o`, already sanitized, for a target with `scale_factor` physical pixels per
    /// logical pixel.
    pub fn new(o: &Outlines, scale_factor: f32) -> Self {
        let scale = if scale_factor.is_finite() && scale_factor > 0.0 {
            scale_factor
        } else {
            1.0
        };
        // A class left out has no width (no lines; the shader tests width > 0) and
        // its defaults' other settings.
        let width =
            |width: Option<f32>| width.map_or(0.0, |w| (w * scale).min(Outlines::MAX_WIDTH));
        let widths = Vec3::new(
            width(o.silhouette.map(|s| s.width)),
            width(o.ridge.map(|r| r.width)),
            width(o.valley.map(|v| v.width)),
        );
        let silhouette = o.silhouette.unwrap_or_default();
        let (ridge, valley) = (o.ridge.unwrap_or_default(), o.valley.unwrap_or_default());
        let linear = |c: Color| Vec4::from_array(c.to_linear().to_f32_array());
        Self {
            silhouette_color: linear(silhouette.color),
            ridge_color: linear(ridge.color),
            valley_color: linear(valley.color),
            accent_color: linear(o.accent_color),
            line_widths: widths.extend((widths.max_element() * 0.5).ceil()),
            edge_thresholds: Vec4::new(
                silhouette.depth_threshold,
                ridge.angle_degrees.to_radians().cos(),
                valley.angle_degrees.to_radians().cos(),
                0.0,
            ),
            falloff: o.width_falloff.map_or(Vec4::ZERO, |f| {
                Vec4::new(f.full_width_distance, f.min_width * scale, 0.0, 0.0)
            }),
            suggestive_color: o.suggestive.map_or(Vec4::ZERO, |g| linear(g.color)),
            suggestive: o.suggestive.map_or(Vec4::ZERO, |g| {
                let width = width(Some(g.width)).min(SuggestiveStyle::MAX_WIDTH * scale);
                let reach = (g.reach as f32 * scale)
                    .round()
                    .clamp(1.0, SuggestiveStyle::MAX_REACH as f32 * 4.0);
                Vec4::new(width, g.min_dip, reach, (width * 0.5).ceil())
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sanitize_clamps_every_field() {
        let wild = Outlines {
            silhouette: Some(SilhouetteStyle {
                width: f32::NAN,
                depth_threshold: -1.0,
                ..default()
            }),
            ridge: Some(CreaseStyle {
                width: 1000.0,
                angle_degrees: 400.0,
                ..default()
            }),
            valley: Some(CreaseStyle {
                width: -3.0,
                angle_degrees: f32::INFINITY,
                ..default()
            }),
            accent_color: Color::linear_rgb(f32::NAN, 0.0, 0.0),
            width_falloff: None,
            suggestive: None,
        };
        let (fixed, fields) = wild.sanitized();
        assert_eq!(fields.len(), 7, "{fields:?}");
        assert_eq!(
            fixed.accent_color.to_linear(),
            Outlines::DEFAULT_ACCENT.to_linear()
        );
        let [silhouette, ridge, valley] = [
            fixed.silhouette.map(|s| (s.width, s.depth_threshold)),
            fixed.ridge.map(|r| (r.width, r.angle_degrees)),
            fixed.valley.map(|v| (v.width, v.angle_degrees)),
        ]
        .map(Option::unwrap);
        // Not a number: the default, never the extreme.
        assert_eq!(silhouette.0, SilhouetteStyle::default().width);
        assert_eq!(valley.1, CreaseStyle::default().angle_degrees);
        // Finite and out of range: the nearest bound (a width never 0: that is `None`).
        assert_eq!(silhouette.1, 0.0);
        assert_eq!(ridge, (Outlines::MAX_WIDTH, 180.0));
        assert_eq!(valley.0, Outlines::MIN_WIDTH);
        assert_eq!(Outlines::default().sanitized().1, Vec::<&str>::new());
    }

    #[test]
    fn sanitize_clamps_the_suggestive_contours() {
        let wild = Outlines {
            suggestive: Some(SuggestiveStyle {
                color: Color::linear_rgb(0.0, f32::NAN, 0.0),
                width: 100.0,
                min_dip: f32::NAN,
                reach: 0,
            }),
            ..default()
        };
        let (fixed, fields) = wild.sanitized();
        assert_eq!(
            fields,
            [
                "suggestive.color",
                "suggestive.width",
                "suggestive.min_dip",
                "suggestive.reach"
            ]
        );
        let g = fixed.suggestive.unwrap();
        assert_eq!(g.width, SuggestiveStyle::MAX_WIDTH);
        assert_eq!(g.min_dip, SuggestiveStyle::default().min_dip);
        assert_eq!(g.reach, 1);
        // None: no width, so no pass; set, the search radius covers half the width.
        let off = OutlineSettingsUniform::new(&Outlines::default(), 1.0);
        assert_eq!(off.suggestive_radius(), None);
        let on = OutlineSettingsUniform::new(&fixed, 2.0);
        assert_eq!(on.suggestive_radius(), Some(8));
        assert_eq!(on.suggestive.z, 2.0);
    }

    #[test]
    fn sanitize_clamps_the_width_falloff() {
        let wild = Outlines {
            width_falloff: Some(WidthFalloff {
                full_width_distance: -5.0,
                min_width: f32::NAN,
            }),
            ..default()
        };
        let (fixed, fields) = wild.sanitized();
        assert_eq!(
            fields,
            [
                "width_falloff.full_width_distance",
                "width_falloff.min_width"
            ]
        );
        let falloff = fixed.width_falloff.unwrap();
        assert_eq!(falloff.full_width_distance, 1e-3);
        assert_eq!(falloff.min_width, WidthFalloff::default().min_width);
        // Physical pixels on a 2x target; no falloff is a zero distance.
        let u = OutlineSettingsUniform::new(&fixed, 2.0);
        assert!(u.has_falloff());
        assert_eq!(u.falloff.y, 2.0);
        assert!(!OutlineSettingsUniform::new(&Outlines::default(), 1.0).has_falloff());
    }

    #[test]
    fn sanitize_replaces_bad_colours_and_keeps_good_ones() {
        let colored = |color| Some(CreaseStyle { color, ..default() });
        let outlines = Outlines {
            silhouette: Some(SilhouetteStyle {
                color: Color::linear_rgba(f32::NAN, 0.0, 0.0, 1.0),
                ..default()
            }),
            ridge: colored(Color::linear_rgba(2.0, -1.0, 0.5, 3.0)),
            valley: colored(Color::srgb(0.2, 0.4, 0.9)),
            ..default()
        };
        let (fixed, fields) = outlines.sanitized();
        assert_eq!(fields, ["silhouette.color", "ridge.color"]);
        let color = |style: Option<CreaseStyle>| style.unwrap().color;
        assert_eq!(
            fixed.silhouette.unwrap().color,
            SilhouetteStyle::default().color
        );
        // HDR channels are kept, negative ones and alpha clamped.
        assert_eq!(
            color(fixed.ridge).to_linear(),
            LinearRgba::new(2.0, 0.0, 0.5, 1.0)
        );
        assert_eq!(color(fixed.valley), color(outlines.valley));
        let uniform = OutlineSettingsUniform::new(&fixed, 1.0);
        assert!(uniform.silhouette_color.is_finite());
    }

    #[test]
    fn uniform_scales_widths_and_turns_angles_into_cosines() {
        let outlines = Outlines {
            valley: None,
            ..default()
        };
        let u = OutlineSettingsUniform::new(&outlines, 2.0);
        assert_eq!(u.line_widths.x, 4.0);
        assert_eq!(u.line_widths.y, 3.0);
        assert_eq!(u.line_widths.z, 0.0, "valleys left out have no width");
        assert_eq!(u.line_widths.w, 2.0, "search radius = ceil(widest / 2)");
        assert!((u.edge_thresholds.y - 35f32.to_radians().cos()).abs() < 1e-6);
        let bad_scale = OutlineSettingsUniform::new(&outlines, f32::NAN);
        assert_eq!(
            bad_scale.line_widths.x, 2.0,
            "a bad scale factor counts as 1"
        );
    }
}
