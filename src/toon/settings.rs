//! [`ToonShading`], the toon part of a [`ToonMaterial`](super::ToonMaterial): its
//! settings, their enums, sanitizing and GPU form.

use bevy::{prelude::*, render::render_resource::ShaderType};

use crate::validation::{Fixes, Sanitize};

/// The toon part of a [`ToonMaterial`](super::ToonMaterial).
///
/// # Cost
/// One loop over the lights like `StandardMaterial`'s, with cheaper shading per light;
/// `texture_levels` adds an sRGB -> L*a*b* -> sRGB round trip per pixel.
///
/// Bound as two uniform buffers (the material's settings and the plugin's table of
/// [`ToonLight`](super::ToonLight) settings) and the ramp texture (a 1x1 fallback without one), no
/// storage buffer, so it works on WebGL2-class devices.
#[derive(Asset, Reflect, Debug, Clone, PartialEq)]
#[reflect(Default, Debug, Clone, PartialEq)]
pub struct ToonShading {
    /// Number of discrete lit levels of each light's diffuse term (of the lights' sum
    /// with [`ToonBanding::Summed`]), `1..=16`; unused with a `ramp`.
    pub bands: u32,
    /// Width of the anti-aliased edge between bands, in screen-space derivatives of the
    /// banded quantity (`fwidth`): 1 is about one pixel at any distance, 0 is a hard
    /// (aliased) step, `0..=8` (wider edges stop reading as bands).
    pub band_smoothness: f32,
    /// L* levels the base colour (texture times colour) is quantised into, keeping a*
    /// and b*, `1..=64` (`MAX_TEXTURE_LEVELS`); `None` (the default) leaves it as it
    /// is.
    pub texture_levels: Option<u32>,
    /// Colour multiplied with the base colour where no light reaches: the floor below
    /// the lowest band. Used with [`ToonAmbient::Fixed`] only.
    pub shadow_color: Color,
    /// What lights the side no light reaches: `shadow_color`, or the scene's own
    /// ambient light (see [`ToonAmbient`]).
    pub ambient: ToonAmbient,
    /// A hard specular highlight of every light; `None` (the default): none.
    pub specular: Option<ToonHighlight>,
    /// A rim light at grazing angles; `None` (the default): none.
    pub rim: Option<ToonRim>,
    /// Whether each light's diffuse term is banded on its own or the banded lights'
    /// sum is (see [`ToonBanding`]).
    pub banding: ToonBanding,
    /// A 1D gradient (an image of any height; its middle row is read) that replaces
    /// the uniform bands: the diffuse term `u` in `0..=1` picks texel `u * width`, each
    /// texel a band of its colour, edges anti-aliased like bands
    /// (`band_smoothness`). Shadowed surfaces take the first texel. `None`: `bands`
    /// uniform bands.
    ///
    /// Needs a 2D image with a float format (any 8-bit or float colour image); any
    /// other is ignored with a warning. Costs three texel reads per banded light
    /// (two per pixel with [`ToonBanding::Summed`]).
    pub ramp: Option<Handle<Image>>,
    /// How this material filters the shadows it receives (see [`ToonShadowFilter`]).
    pub shadow_filter: ToonShadowFilter,
    /// Whether this material's surfaces get [`Outlines`](crate::prelude::Outlines)
    /// lines, and in which colour (see [`MaterialOutline`]). Free: the prepass writes
    /// it into the normal texture's spare alpha bits.
    pub outline: MaterialOutline,
}

/// A [`ToonShading`]'s hard specular highlight: a disc of `color` where the half
/// vector is within `size` of the normal, anti-aliased over a pixel.
#[derive(Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Default, Debug, Clone, PartialEq)]
pub struct ToonHighlight {
    /// The highlight's colour (times each light's).
    pub color: Color,
    /// Its size, [`ToonShading::MIN_HIGHLIGHT`]`..=1` (fraction of the half-vector
    /// cone).
    pub size: f32,
}

impl Default for ToonHighlight {
    /// A white highlight a tenth of the cone.
    fn default() -> Self {
        Self {
            color: Color::WHITE,
            size: 0.1,
        }
    }
}

/// A [`ToonShading`]'s rim light: `color` added where `1 - n.v` exceeds `1 - width`.
#[derive(Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Default, Debug, Clone, PartialEq)]
pub struct ToonRim {
    /// The rim's colour (added, whatever the lights).
    pub color: Color,
    /// Its width, [`ToonShading::MIN_HIGHLIGHT`]`..=1` of `1 - n.v`.
    pub width: f32,
}

impl Default for ToonRim {
    /// A soft grey rim, a fifth of `1 - n.v` wide.
    fn default() -> Self {
        Self {
            color: Color::srgb(0.5, 0.5, 0.55),
            width: 0.2,
        }
    }
}

/// How a [`ToonMaterial`](super::ToonMaterial) filters received shadows.
#[derive(Reflect, Clone, Copy, Debug, Default, PartialEq, Eq)]
#[reflect(Default, Debug, Clone, PartialEq)]
pub enum ToonShadowFilter {
    /// One hardware 2x2 comparison read per light (Bevy's `Hardware2x2`) whatever the
    /// camera's filter: a crisp edge a shadow-map texel wide, which the bands quantise
    /// anyway. The statue at 768x576 differs from `Camera` on 0.4 % of its pixels, at
    /// shadow edges, by at most 27/255. Two reads where a directional light's cascades
    /// overlap, which blend. The material makes these reads itself: Bevy's lookups
    /// with its `Hardware2x2` filter (the same pixels), without their soft-shadow
    /// path, so percentage-closer soft shadows (Bevy's `experimental_pbr_pcss`
    /// feature: `DirectionalLight::soft_shadow_size`, `soft_shadows_enabled` on point
    /// and spot lights) do not soften a hard shadow. That path costs every pixel on a
    /// driver that runs both sides of a branch (the software driver does): on the
    /// 200k-triangle frame of the README at 1024x1024 the toon opaque pass costs 0.53x
    /// `StandardMaterial`'s (0.80x with Bevy's lookups).
    #[default]
    Hard,
    /// The camera's `ShadowFilteringMethod`, as `StandardMaterial` does (Bevy's default
    /// is `Gaussian`: a wider soft edge from many shadow-map reads), through Bevy's
    /// lookups: the filter that honours soft shadows.
    Camera,
}

/// What lights the unlit side of a [`ToonMaterial`](super::ToonMaterial): the floor
/// below its lowest band, where no light reaches (facing away or in shadow).
///
/// `Fixed` is the default because a toon look is art-directed: the shade is a colour the
/// artist picked (a cool `shadow_color`), the same under any sky, and Bevy's default
/// ambient (`GlobalAmbientLight`, 80 cd/m^2 of white) would draw it a flat, nearly black
/// grey at Bevy's default exposure. A game whose ambient changes (a day/night cycle, a
/// cave, an environment map) picks `Scene` or `SceneBanded` and lights it as its
/// `StandardMaterial`s are lit.
#[derive(Reflect, Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[reflect(Default, Debug, Clone, PartialEq)]
pub enum ToonAmbient {
    /// The shade is `ToonShading::shadow_color` times the base colour, whatever the
    /// scene's ambient light.
    #[default]
    Fixed,
    /// The shade is lit by the scene's diffuse ambient light as `StandardMaterial`
    /// receives it: the camera's `AmbientLight` (or `GlobalAmbientLight`), the diffuse
    /// part of an `EnvironmentMapLight` or irradiance volume, and a mesh's `Lightmap`
    /// (which, as in Bevy, replaces the environment's diffuse light), times the
    /// camera's exposure. `shadow_color` is not used. Costs the environment map's one
    /// cube-map read per pixel where the camera has one.
    Scene,
    /// As `Scene`, with the ambient light quantised on L* into `bands` levels (hue
    /// kept, as `texture_levels` quantises textures; the light is clamped to 1 first):
    /// an environment map's gradient across a surface becomes bands. One more
    /// L*a*b* round trip per pixel.
    SceneBanded,
}

/// What a [`ToonMaterial`](super::ToonMaterial)'s pipelines are specialised on.
/// Public only because it is `ToonShading`'s `AsBindGroup::Data`, which Bevy hands to
/// anyone specialising a pipeline on a `ToonMaterial` (`MaterialExtensionKey`); not
/// meant to be built by hand.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ToonPipelineKey {
    /// [`ToonShadowFilter::Hard`].
    pub hard_shadows: bool,
    /// [`ToonShading::ambient`]: the scene's ambient light is only read, and compiled
    /// in, where a material asks for it.
    pub ambient: ToonAmbient,
}

/// How the outline stage draws a [`ToonMaterial`](super::ToonMaterial)'s surfaces. The material's prepass
/// writes it into the alpha of Bevy's normal prepass texture (`Rgb10a2Unorm`: two
/// spare bits; a toon `Drawn` writes 0 and Bevy's materials 1, which also reads as
/// `Drawn`; a custom material writing another alpha there reads as `Hidden` or
/// `Accent`, and as a toon material to the AO composite); the outline
/// stage reads it at each edge pixel. A silhouette belongs to the nearer surface and a
/// crease to both its sides, so a `Hidden` object has no silhouette in front of a drawn
/// one and no crease where it rests on one; an `Accent` one colours its silhouettes and
/// the creases it takes part in.
#[derive(Reflect, Clone, Copy, Debug, Default, PartialEq, Eq)]
#[reflect(Default, Debug, Clone, PartialEq)]
pub enum MaterialOutline {
    /// Lines in the camera's colours.
    #[default]
    Drawn,
    /// No lines on these surfaces.
    Hidden,
    /// Lines of every class in the camera's `Outlines::accent_color` (for example a
    /// character's warm-brown lines among black ones).
    Accent,
}

impl MaterialOutline {
    /// The normal texture's alpha for this mark: 2-bit levels, `round(alpha * 3)` is
    /// 0 (drawn), 2 (hidden) or 1 (accent). Every other material writes 3
    /// (`prepass::OTHER_MATERIALS_MARK`), which also reads as drawn: the AO composite
    /// tells toon pixels by any other mark.
    pub fn prepass_alpha(self) -> f32 {
        use crate::prepass::{MARK_ACCENT, MARK_DRAWN, MARK_HIDDEN, MARK_LEVELS};
        let mark = match self {
            Self::Drawn => MARK_DRAWN,
            Self::Hidden => MARK_HIDDEN,
            Self::Accent => MARK_ACCENT,
        };
        mark as f32 / MARK_LEVELS as f32
    }
}

/// What [`ToonShading`] bands.
#[derive(Reflect, Clone, Copy, Debug, Default, PartialEq, Eq)]
#[reflect(Default, Debug, Clone, PartialEq)]
pub enum ToonBanding {
    /// Every banded light's `N.L` is banded alone and the results add: two
    /// overlapping lights give more levels than `bands` where both reach (the look
    /// of one band set per light).
    #[default]
    PerLight,
    /// The banded lights' diffuse light is summed first and the sum banded: the
    /// fraction of the lights' total brightness a pixel receives (0 unlit, 1 every
    /// banded light head-on) becomes one of `bands` levels (or ramp texels) of the
    /// lights' summed colour, so any number of lights gives `bands` levels. A
    /// [`ToonLight`](super::ToonLight)'s own band count does not apply; smooth lights
    /// (`ToonLight::banded: false`) still add on top. Shadowed surfaces that face a
    /// light keep at least the lowest band, as with `PerLight`.
    ///
    /// The levels are fractions of all the banded lights together, so they are coarse
    /// for lights that do not overlap: a surface facing only one of two equal lights
    /// receives half the total and shows the level above it (2/3 of both lights with
    /// three bands, brighter than that light alone). Suits a key and a fill light that
    /// light the same side.
    Summed,
}

impl Default for ToonShading {
    fn default() -> Self {
        Self {
            bands: 3,
            band_smoothness: 1.0,
            texture_levels: None,
            shadow_color: Color::srgb(0.18, 0.18, 0.24),
            ambient: ToonAmbient::Fixed,
            specular: None,
            rim: None,
            banding: ToonBanding::PerLight,
            ramp: None,
            shadow_filter: ToonShadowFilter::Hard,
            outline: MaterialOutline::Drawn,
        }
    }
}

impl ToonShading {
    /// Largest supported band count.
    pub const MAX_BANDS: u32 = 16;
    /// Largest supported L* level count.
    pub const MAX_TEXTURE_LEVELS: u32 = 64;
    /// The least highlight size and rim width: a highlight or rim that is not wanted
    /// is `None`, not a size of 0.
    pub const MIN_HIGHLIGHT: f32 = 0.01;
    /// Widest band edge, in pixels: past it a band is mostly its ramp.
    pub const MAX_BAND_SMOOTHNESS: f32 = 8.0;
}

/// `ToonShadingUniform::banding` of [`ToonBanding::PerLight`].
pub(crate) const BANDING_PER_LIGHT: u32 = 0;
/// `ToonShadingUniform::banding` of [`ToonBanding::Summed`]; the shader def
/// `TOON_BANDING_SUMMED` in `toon.wgsl`.
pub(crate) const BANDING_SUMMED: u32 = 1;

/// GPU layout of [`ToonShading`]; matches `ToonShading` in `bindings.wgsl`.
#[derive(ShaderType, Clone, Debug)]
pub(crate) struct ToonShadingUniform {
    shadow_color: Vec4,
    specular_color: Vec4,
    rim_color: Vec4,
    bands: u32,
    texture_levels: u32,
    band_smoothness: f32,
    specular_size: f32,
    rim_width: f32,
    /// [`BANDING_PER_LIGHT`] or [`BANDING_SUMMED`].
    banding: u32,
    /// Texels in the ramp's row; 0 without a (usable) ramp.
    pub(crate) ramp_width: u32,
    /// [`MaterialOutline::prepass_alpha`].
    outline_mark: f32,
}

/// Counts clamp to their ranges; a float or colour that is not a number falls back to
/// [`ToonShading::default`]'s, a finite float out of range clamps to the nearest bound.
impl Sanitize for ToonShading {
    fn sanitized(&self) -> (Self, Vec<&'static str>) {
        let defaults = ToonShading::default();
        let (mut out, mut fixes) = (self.clone(), Fixes::default());
        fixes.count("bands", &mut out.bands, 1, Self::MAX_BANDS);
        if let Some(levels) = &mut out.texture_levels {
            fixes.count("texture_levels", levels, 1, Self::MAX_TEXTURE_LEVELS);
        }
        let smoothness = (Self::MAX_BAND_SMOOTHNESS, defaults.band_smoothness);
        fixes.float(
            "band_smoothness",
            &mut out.band_smoothness,
            0.0,
            smoothness.0,
            smoothness.1,
        );
        fixes.color("shadow_color", &mut out.shadow_color, defaults.shadow_color);
        let least = Self::MIN_HIGHLIGHT;
        if let Some(specular) = &mut out.specular {
            let default = ToonHighlight::default();
            fixes.color("specular.color", &mut specular.color, default.color);
            fixes.float(
                "specular.size",
                &mut specular.size,
                least,
                1.0,
                default.size,
            );
        }
        if let Some(rim) = &mut out.rim {
            let default = ToonRim::default();
            fixes.color("rim.color", &mut rim.color, default.color);
            fixes.float("rim.width", &mut rim.width, least, 1.0, default.width);
        }
        (out, fixes.0)
    }
}

impl From<&ToonShading> for ToonShadingUniform {
    /// Sanitized here, not rejected: any value must render (no NaN pixel, no
    /// out-of-range loop); `warn_invalid_toon_materials` says what was changed.
    fn from(toon: &ToonShading) -> Self {
        let (toon, _) = toon.sanitized();
        let linear = |c: Color| Vec4::from_array(c.to_linear().to_f32_array());
        Self {
            shadow_color: linear(toon.shadow_color),
            // None: no colour and no size (the shader draws no rim of width 0).
            specular_color: toon.specular.map_or(Vec4::ZERO, |s| linear(s.color)),
            rim_color: toon.rim.map_or(Vec4::ZERO, |r| linear(r.color)),
            bands: toon.bands,
            // 0: not quantised.
            texture_levels: toon.texture_levels.unwrap_or(0),
            band_smoothness: toon.band_smoothness,
            specular_size: toon.specular.map_or(0.0, |s| s.size),
            rim_width: toon.rim.map_or(0.0, |r| r.width),
            banding: match toon.banding {
                ToonBanding::PerLight => BANDING_PER_LIGHT,
                ToonBanding::Summed => BANDING_SUMMED,
            },
            // Set where the ramp's image is known (`unprepared_bind_group`).
            ramp_width: 0,
            outline_mark: toon.outline.prepass_alpha(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_sanitizes_wild_settings() {
        let wild = ToonShading {
            bands: 0,
            band_smoothness: f32::NAN,
            texture_levels: Some(1000),
            specular: Some(ToonHighlight {
                size: -1.0,
                ..default()
            }),
            rim: Some(ToonRim {
                width: f32::INFINITY,
                ..default()
            }),
            ..default()
        };
        let u = ToonShadingUniform::from(&wild);
        assert_eq!(u.bands, 1);
        assert_eq!(u.texture_levels, ToonShading::MAX_TEXTURE_LEVELS);
        let none = ToonShading {
            texture_levels: Some(0),
            ..default()
        };
        assert_eq!(none.sanitized().0.texture_levels, Some(1));
        assert_eq!(
            ToonShadingUniform::from(&ToonShading::default()).texture_levels,
            0
        );
        assert_eq!(u.band_smoothness, 1.0);
        assert_eq!(u.specular_size, ToonShading::MIN_HIGHLIGHT);
        assert_eq!(u.rim_width, ToonRim::default().width);
        assert_eq!(
            ToonShadingUniform::from(&ToonShading {
                bands: 99,
                ..default()
            })
            .bands,
            16
        );
        let (_, fields) = wild.sanitized();
        assert_eq!(
            fields,
            [
                "bands",
                "texture_levels",
                "band_smoothness",
                "specular.size",
                "rim.width"
            ]
        );
        assert_eq!(ToonShading::default().sanitized().1, Vec::<&str>::new());
    }

    #[test]
    fn nan_colours_fall_back_to_the_defaults() {
        let nan = Color::linear_rgb(f32::NAN, 0.5, 0.5);
        let wild = ToonShading {
            shadow_color: nan,
            specular: Some(ToonHighlight {
                color: nan,
                ..default()
            }),
            rim: Some(ToonRim {
                color: Color::linear_rgba(0.5, f32::INFINITY, 0.0, 1.0),
                ..default()
            }),
            ..default()
        };
        let u = ToonShadingUniform::from(&wild);
        for c in [u.shadow_color, u.specular_color, u.rim_color] {
            assert!(c.is_finite(), "{c}");
        }
        let defaults = ToonShadingUniform::from(&ToonShading::default());
        assert_eq!(u.shadow_color, defaults.shadow_color);
        assert_eq!(
            wild.sanitized().1,
            ["shadow_color", "specular.color", "rim.color"]
        );
    }
}
