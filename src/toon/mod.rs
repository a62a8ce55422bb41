//! The paper's stage 5: toon-shaded lit geometry.
//!
//! [`ToonMaterial`] is Bevy's `StandardMaterial` extended with [`ToonShading`]: the
//! standard material keeps textures, normal maps, alpha modes and the depth/normal
//! prepass working (so SSAO and outlines see toon meshes) with no code of ours, and
//! the extension replaces the lighting: the diffuse term of every directional, point
//! and spot light quantised into bands, received shadows dropping to the lowest lit
//! band, and the texture quantised on L* (hue kept).

pub mod lab;
pub mod light;

pub use light::ToonLight;

use crate::validation::{Fixes, Sanitize};

use bevy::{
    asset::{embedded_asset, embedded_path},
    ecs::system::{SystemParamItem, lifetimeless::SRes},
    mesh::MeshVertexBufferLayoutRef,
    pbr::{
        ExtendedMaterial, MaterialExtension, MaterialExtensionKey, MaterialExtensionPipeline,
        MaterialPlugin,
    },
    platform::collections::HashSet,
    prelude::*,
    render::{
        render_asset::RenderAssets,
        render_resource::{
            AsBindGroup, AsBindGroupError, BindGroupLayout, BindGroupLayoutEntry, BindingResources,
            BufferInitDescriptor, BufferUsages, OwnedBindingResource, RenderPipelineDescriptor,
            ShaderStages, ShaderType, SpecializedMeshPipelineError, TextureDescriptor,
            TextureDimension, TextureSampleType, TextureViewDimension, UnpreparedBindGroup,
            binding_types::{texture_2d, uniform_buffer},
            encase,
        },
        renderer::RenderDevice,
        texture::{FallbackImage, GpuImage},
    },
    shader::{ShaderDefVal, ShaderRef},
};

/// A toon-shaded material: a `StandardMaterial` (`base`: colour, textures, normal map,
/// alpha mode) lit by [`ToonShading`] (`extension`).
///
/// ```no_run
/// # use bevy::prelude::*;
/// # use bevy_npr_ssao::prelude::*;
/// fn spawn(mut commands: Commands, mut materials: ResMut<Assets<ToonMaterial>>, mut meshes: ResMut<Assets<Mesh>>) {
///     commands.spawn((
///         Mesh3d(meshes.add(Sphere::new(1.0))),
///         MeshMaterial3d(materials.add(ToonMaterial {
///             base: StandardMaterial::from_color(Color::srgb(0.9, 0.4, 0.2)),
///             extension: ToonShading::default(),
///         })),
///     ));
/// }
/// ```
pub type ToonMaterial = ExtendedMaterial<StandardMaterial, ToonShading>;

/// The toon part of a [`ToonMaterial`].
///
/// # Cost
/// One loop over the lights like `StandardMaterial`'s, with cheaper shading per light;
/// `texture_levels > 0` adds an sRGB -> L*a*b* -> sRGB round trip per pixel.
///
/// Bound as two uniform buffers (the material's settings and the plugin's table of
/// [`ToonLight`] settings), no storage buffer, so it works on WebGL2-class devices.
#[derive(Asset, Reflect, Debug, Clone, PartialEq)]
#[reflect(Default, Debug, Clone, PartialEq)]
pub struct ToonShading {
    /// Number of discrete lit levels of each light's diffuse term, `1..=16`.
    pub bands: u32,
    /// Width of the anti-aliased edge between bands, in screen-space derivatives of the
    /// banded quantity (`fwidth`): 1 is about one pixel at any distance, 0 is a hard
    /// (aliased) step, `0..=8` (wider edges stop reading as bands).
    pub band_smoothness: f32,
    /// L* levels the base colour (texture times colour) is quantised into, keeping a*
    /// and b*; 0 leaves it as it is.
    pub texture_levels: u32,
    /// Colour multiplied with the base colour where no light reaches: the floor below
    /// the lowest band.
    pub shadow_color: Color,
    /// Colour of the hard specular highlight; black turns it off.
    pub specular_color: Color,
    /// Size of the highlight, `0..=1` (fraction of the half-vector cone).
    pub specular_size: f32,
    /// Colour of the rim light (grazing angles); black turns it off.
    pub rim_color: Color,
    /// Width of the rim, `0..=1` of `1 - n.v`.
    pub rim_width: f32,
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
    /// other is ignored with a warning. Costs two texel reads per banded light
    /// (one per pixel with [`ToonBanding::Summed`]).
    pub ramp: Option<Handle<Image>>,
    /// How this material filters the shadows it receives (see [`ToonShadowFilter`]).
    pub shadow_filter: ToonShadowFilter,
    /// Whether this material's surfaces get [`Outlines`](crate::prelude::Outlines)
    /// lines, and in which colour (see [`MaterialOutline`]). Free: the prepass writes
    /// it into the normal texture's spare alpha bits.
    pub outline: MaterialOutline,
}

/// How a [`ToonMaterial`] filters received shadows.
#[derive(Reflect, Clone, Copy, Debug, Default, PartialEq, Eq)]
#[reflect(Default, Debug, Clone, PartialEq)]
pub enum ToonShadowFilter {
    /// One hardware 2x2 comparison read per light (Bevy's `Hardware2x2`) whatever the
    /// camera's filter: a crisp edge a shadow-map texel wide, which the bands quantise
    /// anyway. The statue at 768x576 differs from `Camera` on 0.4 % of its pixels, at
    /// shadow edges, by at most 27/255; its opaque pass at 1024x1024 costs 0.74x
    /// `StandardMaterial`'s on the software driver, against 1.02x with `Camera` (see
    /// the README).
    #[default]
    Hard,
    /// The camera's `ShadowFilteringMethod`, as `StandardMaterial` does (Bevy's default
    /// is `Gaussian`: a wider soft edge from many shadow-map reads).
    Camera,
}

/// What a [`ToonMaterial`]'s pipelines are specialised on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ToonPipelineKey {
    /// [`ToonShadowFilter::Hard`].
    pub hard_shadows: bool,
}

/// How the outline stage draws a [`ToonMaterial`]'s surfaces. The material's prepass
/// writes it into the alpha of Bevy's normal prepass texture (`Rgb10a2Unorm`: two
/// spare bits; 1 for every other material, which reads as `Drawn`); the outline stage
/// reads it at each edge pixel. A silhouette belongs to the nearer surface and a crease
/// to the surface it is flagged on, so a `Hidden` object in front of a drawn one has no
/// silhouette, and a drawn floor may still show its crease where the object rests.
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
    /// 3 (drawn), 2 (hidden) or 1 (accent); 0 also reads as drawn.
    pub fn prepass_alpha(self) -> f32 {
        match self {
            Self::Drawn => 1.0,
            Self::Hidden => 2.0 / 3.0,
            Self::Accent => 1.0 / 3.0,
        }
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
    /// [`ToonLight`]'s own band count does not apply; smooth lights
    /// (`ToonLight::banded: false`) still add on top. Shadowed surfaces that face a
    /// light keep at least the lowest band, as with `PerLight`.
    Summed,
}

impl Default for ToonShading {
    fn default() -> Self {
        Self {
            bands: 3,
            band_smoothness: 1.0,
            texture_levels: 0,
            shadow_color: Color::srgb(0.18, 0.18, 0.24),
            specular_color: Color::BLACK,
            specular_size: 0.1,
            rim_color: Color::BLACK,
            rim_width: 0.2,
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
    /// Widest band edge, in pixels: past it a band is mostly its ramp.
    pub const MAX_BAND_SMOOTHNESS: f32 = 8.0;
}

/// GPU layout of [`ToonShading`]; matches `ToonShading` in `toon.wgsl`.
#[derive(ShaderType, Clone, Debug)]
pub struct ToonShadingUniform {
    shadow_color: Vec4,
    specular_color: Vec4,
    rim_color: Vec4,
    bands: u32,
    texture_levels: u32,
    band_smoothness: f32,
    specular_size: f32,
    rim_width: f32,
    /// 0: [`ToonBanding::PerLight`], 1: [`ToonBanding::Summed`].
    banding: u32,
    /// Texels in the ramp's row; 0 without a (usable) ramp.
    ramp_width: u32,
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
        fixes.count(
            "texture_levels",
            &mut out.texture_levels,
            0,
            Self::MAX_TEXTURE_LEVELS,
        );
        let smoothness = (Self::MAX_BAND_SMOOTHNESS, defaults.band_smoothness);
        fixes.float(
            "band_smoothness",
            &mut out.band_smoothness,
            0.0,
            smoothness.0,
            smoothness.1,
        );
        fixes.float(
            "specular_size",
            &mut out.specular_size,
            0.0,
            1.0,
            defaults.specular_size,
        );
        fixes.float(
            "rim_width",
            &mut out.rim_width,
            0.0,
            1.0,
            defaults.rim_width,
        );
        fixes.color("shadow_color", &mut out.shadow_color, defaults.shadow_color);
        fixes.color(
            "specular_color",
            &mut out.specular_color,
            defaults.specular_color,
        );
        fixes.color("rim_color", &mut out.rim_color, defaults.rim_color);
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
            specular_color: linear(toon.specular_color),
            rim_color: linear(toon.rim_color),
            bands: toon.bands,
            texture_levels: toon.texture_levels,
            band_smoothness: toon.band_smoothness,
            specular_size: toon.specular_size,
            rim_width: toon.rim_width,
            banding: match toon.banding {
                ToonBanding::PerLight => 0,
                ToonBanding::Summed => 1,
            },
            // Set where the ramp's image is known (`unprepared_bind_group`).
            ramp_width: 0,
            outline_mark: toon.outline.prepass_alpha(),
        }
    }
}

/// Why a ramp image cannot be bound as `texture_2d<f32>`, if it cannot.
fn unusable_ramp(descriptor: &TextureDescriptor<'static>) -> Option<&'static str> {
    if descriptor.dimension != TextureDimension::D2 || descriptor.size.depth_or_array_layers != 1 {
        Some("it is not a single 2D image")
    } else if descriptor.sample_count != 1 {
        Some("it is multisampled")
    } else if !matches!(
        descriptor.format.sample_type(None, None),
        Some(TextureSampleType::Float { .. })
    ) {
        Some("its format is not read as floats (an integer or depth format)")
    } else {
        None
    }
}

/// One warning per material and field, when a `ToonMaterial` is added or changed out
/// of range, or its ramp (when it loads) cannot be bound.
fn warn_invalid_toon_materials(
    mut events: MessageReader<AssetEvent<ToonMaterial>>,
    mut image_events: MessageReader<AssetEvent<Image>>,
    materials: Res<Assets<ToonMaterial>>,
    images: Res<Assets<Image>>,
    mut warned: Local<HashSet<(AssetId<ToonMaterial>, &'static str)>>,
) {
    let mut changed: HashSet<AssetId<ToonMaterial>> = events
        .read()
        .filter_map(|event| match *event {
            AssetEvent::Added { id } | AssetEvent::Modified { id } => Some(id),
            _ => None,
        })
        .collect();
    // A ramp that loads after its material is checked when it does.
    for event in image_events.read() {
        let (AssetEvent::Added { id } | AssetEvent::Modified { id }) = *event else {
            continue;
        };
        changed.extend(
            materials
                .iter()
                .filter(|(_, m)| m.extension.ramp.as_ref().is_some_and(|r| r.id() == id))
                .map(|(material, _)| material),
        );
    }
    for id in changed {
        let Some(material) = materials.get(id) else {
            continue;
        };
        for field in material.extension.sanitized().1 {
            if warned.insert((id, field)) {
                warn!(
                    "ToonMaterial {id}: ToonShading::{field} is out of range or not a number; clamped"
                );
            }
        }
        let ramp = material.extension.ramp.as_ref().and_then(|r| images.get(r));
        if let Some(reason) = ramp.and_then(|image| unusable_ramp(&image.texture_descriptor))
            && warned.insert((id, "ramp"))
        {
            warn!(
                "ToonMaterial {id}: ToonShading::ramp is ignored ({reason}); it needs a 2D \
                 image with a colour format, e.g. a PNG; uniform bands are drawn instead"
            );
        }
    }
}

/// Binding of the material's [`ToonShadingUniform`] in `toon.wgsl`.
const SHADING_BINDING: u32 = 100;
/// Binding of the plugin's [`light::ToonLightTable`] in `toon.wgsl`.
const LIGHTS_BINDING: u32 = 101;
/// Binding of the ramp image (a 1x1 fallback without one) in `toon.wgsl`.
const RAMP_BINDING: u32 = 102;

/// By hand rather than derived: the derive binds a shared buffer only as storage,
/// which WebGL2-class devices lack; the light table is a uniform here.
impl AsBindGroup for ToonShading {
    type Data = ToonPipelineKey;
    type Param = (
        Option<SRes<light::ToonLightTable>>,
        SRes<RenderAssets<GpuImage>>,
        SRes<FallbackImage>,
    );

    fn label() -> &'static str {
        "ToonShading"
    }

    fn bind_group_data(&self) -> Self::Data {
        ToonPipelineKey {
            hard_shadows: self.shadow_filter == ToonShadowFilter::Hard,
        }
    }

    fn unprepared_bind_group(
        &self,
        _layout: &BindGroupLayout,
        render_device: &RenderDevice,
        (lights, images, fallback): &mut SystemParamItem<'_, '_, Self::Param>,
        _force_no_bindless: bool,
    ) -> Result<UnpreparedBindGroup, AsBindGroupError> {
        let Some(lights) = lights else {
            return Err(AsBindGroupError::RetryNextUpdate);
        };
        let mut uniform = ToonShadingUniform::from(self);
        // A ramp that cannot be bound is left out (`warn_invalid_toon_materials` says
        // why); one still loading holds the material back, like a base colour texture.
        let ramp = match &self.ramp {
            Some(handle) => match images.get(handle) {
                Some(image) if unusable_ramp(&image.texture_descriptor).is_none() => {
                    uniform.ramp_width = image.texture_descriptor.size.width;
                    image.texture_view.clone()
                }
                Some(_) => fallback.d2.texture_view.clone(),
                None => return Err(AsBindGroupError::RetryNextUpdate),
            },
            None => fallback.d2.texture_view.clone(),
        };
        let mut shading = encase::UniformBuffer::new(Vec::new());
        shading
            .write(&uniform)
            .expect("a ToonShadingUniform fits its buffer");
        let shading = render_device.create_buffer_with_data(&BufferInitDescriptor {
            label: Some("toon_shading"),
            usage: BufferUsages::UNIFORM | BufferUsages::COPY_DST,
            contents: shading.as_ref(),
        });
        Ok(UnpreparedBindGroup {
            bindings: BindingResources(vec![
                (SHADING_BINDING, OwnedBindingResource::Buffer(shading)),
                (
                    LIGHTS_BINDING,
                    OwnedBindingResource::Buffer(lights.buffer().clone()),
                ),
                (
                    RAMP_BINDING,
                    OwnedBindingResource::TextureView(TextureViewDimension::D2, ramp),
                ),
            ]),
        })
    }

    fn bind_group_layout_entries(
        _render_device: &RenderDevice,
        _force_no_bindless: bool,
    ) -> Vec<BindGroupLayoutEntry> {
        let visibility = ShaderStages::VERTEX | ShaderStages::FRAGMENT;
        vec![
            uniform_buffer::<ToonShadingUniform>(false).build(SHADING_BINDING, visibility),
            uniform_buffer::<light::ToonLightSlots>(false).build(LIGHTS_BINDING, visibility),
            texture_2d(TextureSampleType::Float { filterable: false })
                .build(RAMP_BINDING, visibility),
        ]
    }
}

impl MaterialExtension for ToonShading {
    fn fragment_shader() -> ShaderRef {
        ShaderRef::Path(
            bevy::asset::AssetPath::from_path_buf(embedded_path!("toon.wgsl"))
                .with_source("embedded"),
        )
    }

    /// StandardMaterial's normals, with the outline mark in the alpha.
    fn prepass_fragment_shader() -> ShaderRef {
        ShaderRef::Path(
            bevy::asset::AssetPath::from_path_buf(embedded_path!("prepass.wgsl"))
                .with_source("embedded"),
        )
    }

    fn specialize(
        _pipeline: &MaterialExtensionPipeline,
        descriptor: &mut RenderPipelineDescriptor,
        _layout: &MeshVertexBufferLayoutRef,
        key: MaterialExtensionKey<Self>,
    ) -> Result<(), SpecializedMeshPipelineError> {
        if let Some(fragment) = &mut descriptor.fragment {
            fragment.shader_defs.extend(light::shader_defs());
            if key.bind_group_data.hard_shadows {
                // Bevy's shadow lookups with its cheapest filter, whatever the view's:
                // the same textures and comparison sampler, one sample.
                fragment.shader_defs.retain(|def| {
                    !matches!(def, ShaderDefVal::Bool(name, _) if name.starts_with("SHADOW_FILTER_METHOD_"))
                });
                fragment
                    .shader_defs
                    .push("SHADOW_FILTER_METHOD_HARDWARE_2X2".into());
            }
        }
        Ok(())
    }
}

pub(crate) struct ToonPlugin;

impl Plugin for ToonPlugin {
    fn build(&self, app: &mut App) {
        bevy::shader::load_shader_library!(app, "lab.wgsl");
        bevy::shader::load_shader_library!(app, "bindings.wgsl");
        embedded_asset!(app, "toon.wgsl");
        embedded_asset!(app, "prepass.wgsl");
        app.add_plugins((
            MaterialPlugin::<ToonMaterial>::default(),
            light::ToonLightPlugin,
        ))
        .add_systems(PostUpdate, warn_invalid_toon_materials);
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
            texture_levels: 1000,
            specular_size: -1.0,
            rim_width: f32::INFINITY,
            ..default()
        };
        let u = ToonShadingUniform::from(&wild);
        assert_eq!(u.bands, 1);
        assert_eq!(u.texture_levels, ToonShading::MAX_TEXTURE_LEVELS);
        assert_eq!(u.band_smoothness, 1.0);
        assert_eq!(u.specular_size, 0.0);
        assert_eq!(u.rim_width, 0.2);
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
                "specular_size",
                "rim_width"
            ]
        );
        assert_eq!(ToonShading::default().sanitized().1, Vec::<&str>::new());
    }

    #[test]
    fn nan_colours_fall_back_to_the_defaults() {
        let nan = Color::linear_rgb(f32::NAN, 0.5, 0.5);
        let wild = ToonShading {
            shadow_color: nan,
            specular_color: nan,
            rim_color: Color::linear_rgba(0.5, f32::INFINITY, 0.0, 1.0),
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
            ["shadow_color", "specular_color", "rim_color"]
        );
    }
}
