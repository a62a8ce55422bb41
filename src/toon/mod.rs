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
        render_resource::{
            AsBindGroup, AsBindGroupError, BindGroupLayout, BindGroupLayoutEntry, BindingResources,
            BufferInitDescriptor, BufferUsages, OwnedBindingResource, RenderPipelineDescriptor,
            ShaderStages, ShaderType, SpecializedMeshPipelineError, UnpreparedBindGroup,
            binding_types::uniform_buffer, encase,
        },
        renderer::RenderDevice,
    },
    shader::ShaderRef,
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
        }
    }
}

/// One warning per material and field, when a `ToonMaterial` is added or changed out
/// of range.
fn warn_invalid_toon_materials(
    mut events: MessageReader<AssetEvent<ToonMaterial>>,
    materials: Res<Assets<ToonMaterial>>,
    mut warned: Local<HashSet<(AssetId<ToonMaterial>, &'static str)>>,
) {
    for event in events.read() {
        let (AssetEvent::Added { id } | AssetEvent::Modified { id }) = *event else {
            continue;
        };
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
    }
}

/// Binding of the material's [`ToonShadingUniform`] in `toon.wgsl`.
const SHADING_BINDING: u32 = 100;
/// Binding of the plugin's [`light::ToonLightTable`] in `toon.wgsl`.
const LIGHTS_BINDING: u32 = 101;

/// By hand rather than derived: the derive binds a shared buffer only as storage,
/// which WebGL2-class devices lack; the light table is a uniform here.
impl AsBindGroup for ToonShading {
    type Data = ();
    type Param = Option<SRes<light::ToonLightTable>>;

    fn label() -> &'static str {
        "ToonShading"
    }

    fn bind_group_data(&self) -> Self::Data {}

    fn unprepared_bind_group(
        &self,
        _layout: &BindGroupLayout,
        render_device: &RenderDevice,
        lights: &mut SystemParamItem<'_, '_, Self::Param>,
        _force_no_bindless: bool,
    ) -> Result<UnpreparedBindGroup, AsBindGroupError> {
        let Some(lights) = lights else {
            return Err(AsBindGroupError::RetryNextUpdate);
        };
        let mut shading = encase::UniformBuffer::new(Vec::new());
        shading
            .write(&ToonShadingUniform::from(self))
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

    fn specialize(
        _pipeline: &MaterialExtensionPipeline,
        descriptor: &mut RenderPipelineDescriptor,
        _layout: &MeshVertexBufferLayoutRef,
        _key: MaterialExtensionKey<Self>,
    ) -> Result<(), SpecializedMeshPipelineError> {
        if let Some(fragment) = &mut descriptor.fragment {
            fragment.shader_defs.extend(light::shader_defs());
        }
        Ok(())
    }
}

pub(crate) struct ToonPlugin;

impl Plugin for ToonPlugin {
    fn build(&self, app: &mut App) {
        bevy::shader::load_shader_library!(app, "lab.wgsl");
        embedded_asset!(app, "toon.wgsl");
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
