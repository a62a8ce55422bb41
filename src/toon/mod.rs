//! The paper's stage 5: toon-shaded lit geometry.
//!
//! [`ToonMaterial`] is Bevy's `StandardMaterial` extended with [`ToonShading`]: the
//! standard material keeps textures, normal maps and alpha modes working, and the
//! extension replaces the lighting: the diffuse term of every directional, point and
//! spot light (or their sum) quantised into bands or a ramp's texels, received shadows
//! dropping to the lowest lit band, and the texture quantised on L* (hue kept). Its
//! prepass (`prepass.wgsl`) writes the normals StandardMaterial's would, so SSAO and
//! outlines see toon meshes, plus the material's outline mark in the normal's alpha.

pub mod bands;
pub mod lab;
mod light;

mod forward;
mod scene;
mod settings;

pub use light::ToonLight;
pub use scene::{
    ToonChoice, ToonConverted, ToonMaterialExt, ToonOverrides, ToonScene, ToonSceneCache,
    ToonSource,
};
pub use settings::{
    MaterialOutline, ToonAmbient, ToonBanding, ToonHighlight, ToonPipelineKey, ToonRim,
    ToonShading, ToonShadowFilter,
};

use settings::ToonShadingUniform;

use crate::material_ao::{MaterialAo, MaterialAoSizing};
use crate::prepass;
use crate::validation::Sanitize;

use bevy::{
    asset::{embedded_asset, embedded_path},
    ecs::system::{SystemParamItem, lifetimeless::SRes},
    mesh::MeshVertexBufferLayoutRef,
    pbr::{
        ExtendedMaterial, MaterialExtension, MaterialExtensionKey, MaterialExtensionPipeline,
        MaterialPlugin, MeshMaterial3d,
    },
    platform::collections::HashSet,
    prelude::*,
    render::{
        Extract, ExtractSchedule, RenderApp,
        erased_render_asset::{AssetExtractionSystems, ExtractedAssets},
        render_asset::RenderAssets,
        render_resource::{
            AsBindGroup, AsBindGroupError, BindGroupLayout, BindGroupLayoutEntry, BindingResources,
            BufferInitDescriptor, BufferUsages, OwnedBindingResource, RenderPipelineDescriptor,
            ShaderStages, SpecializedMeshPipelineError, TextureDescriptor, TextureDimension,
            TextureSampleType, TextureViewDimension, UnpreparedBindGroup,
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

/// A toon material as its user knows it: its asset path (with its label), the path of
/// the `StandardMaterial` a [`ToonScene`] converted it from, or `ToonMaterial` and its
/// index.
fn material_name(
    id: AssetId<ToonMaterial>,
    server: &AssetServer,
    scenes: Option<&ToonSceneCache>,
) -> String {
    if let Some(path) = server.get_path(id) {
        return format!("ToonMaterial \"{path}\"");
    }
    let source = scenes.and_then(|cache| cache.source_of(id));
    if let Some(path) = source.and_then(|source| server.get_path(source)) {
        return format!("ToonMaterial converted from \"{path}\"");
    }
    // `AssetId<...full generic type...>{ index: 3, generation: 0}`: the part after the type.
    let id = id.to_string();
    let tail = id.rfind('>').map_or(id.as_str(), |end| &id[end + 1..]);
    format!("ToonMaterial {tail}")
}

/// One warning per material and field, when a `ToonMaterial` is added or changed out
/// of range, or its ramp (when it loads) cannot be bound; forgotten when the material
/// is removed.
fn warn_invalid_toon_materials(
    mut events: MessageReader<AssetEvent<ToonMaterial>>,
    mut image_events: MessageReader<AssetEvent<Image>>,
    materials: Res<Assets<ToonMaterial>>,
    images: Res<Assets<Image>>,
    server: Res<AssetServer>,
    scenes: Option<Res<ToonSceneCache>>,
    mut warned: Local<HashSet<(AssetId<ToonMaterial>, &'static str)>>,
) {
    let mut changed = HashSet::new();
    for event in events.read() {
        match *event {
            AssetEvent::Added { id } | AssetEvent::Modified { id } => {
                changed.insert(id);
            }
            AssetEvent::Removed { id } => warned.retain(|(warned, _)| *warned != id),
            _ => {}
        }
    }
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
    let name = |id| material_name(id, &server, scenes.as_deref());
    for id in changed {
        let Some(material) = materials.get(id) else {
            continue;
        };
        for field in material.extension.sanitized().1 {
            if warned.insert((id, field)) {
                warn!(
                    "{}: ToonShading::{field} is out of range or not a number; clamped",
                    name(id)
                );
            }
        }
        let ramp = material.extension.ramp.as_ref().and_then(|r| images.get(r));
        if let Some(reason) = ramp.and_then(|image| unusable_ramp(&image.texture_descriptor))
            && warned.insert((id, "ramp"))
        {
            warn!(
                "{}: ToonShading::ramp is ignored ({reason}); it needs a 2D image with a \
                 colour format, e.g. a PNG; uniform bands are drawn instead",
                name(id)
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
/// Binding of the material AO texture (`crate::material_ao`; one texel of no occlusion while
/// no camera has toon materials apply their AO) in `toon.wgsl`.
const MATERIAL_AO_BINDING: u32 = 103;
/// Binding of the material AO's use texel (how the camera applies it) in `toon.wgsl`.
const MATERIAL_AO_USE_BINDING: u32 = 104;

/// Bevy's shader def that has a forward fragment load its normal from the prepass.
const LOAD_PREPASS_NORMALS_DEF: &str = "LOAD_PREPASS_NORMALS";

/// Whether `def` is Bevy's [`LOAD_PREPASS_NORMALS_DEF`].
fn loads_prepass_normals(def: &ShaderDefVal) -> bool {
    match def {
        ShaderDefVal::Bool(name, _) => name == LOAD_PREPASS_NORMALS_DEF,
        _ => false,
    }
}

/// The shader def that has `toon.wgsl` read shadows with `hard_shadows.wgsl`.
const HARD_SHADOWS_DEF: &str = "TOON_HARD_SHADOWS";

/// By hand rather than derived: the derive binds a shared buffer only as storage,
/// which WebGL2-class devices lack; the light table is a uniform here.
impl AsBindGroup for ToonShading {
    type Data = ToonPipelineKey;
    type Param = (
        Option<SRes<light::ToonLightTable>>,
        SRes<RenderAssets<GpuImage>>,
        SRes<FallbackImage>,
        SRes<MaterialAo>,
    );

    fn label() -> &'static str {
        "ToonShading"
    }

    fn bind_group_data(&self) -> Self::Data {
        ToonPipelineKey {
            hard_shadows: self.shadow_filter == ToonShadowFilter::Hard,
            ambient: self.ambient,
        }
    }

    fn unprepared_bind_group(
        &self,
        _layout: &BindGroupLayout,
        render_device: &RenderDevice,
        (lights, images, fallback, material_ao): &mut SystemParamItem<'_, '_, Self::Param>,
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
        let (material_ao, material_ao_use) =
            (material_ao.view.clone(), material_ao.use_view.clone());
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
                (
                    MATERIAL_AO_BINDING,
                    OwnedBindingResource::TextureView(TextureViewDimension::D2, material_ao),
                ),
                (
                    MATERIAL_AO_USE_BINDING,
                    OwnedBindingResource::TextureView(TextureViewDimension::D2, material_ao_use),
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
            texture_2d(TextureSampleType::Uint).build(MATERIAL_AO_BINDING, ShaderStages::FRAGMENT),
            texture_2d(TextureSampleType::Float { filterable: false })
                .build(MATERIAL_AO_USE_BINDING, ShaderStages::FRAGMENT),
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
            // With a normal prepass (any camera with `NormalPrepass`, which `Ssao` and
            // `Outlines` add) and no MSAA, Bevy's fragment of an opaque mesh loads N
            // from the prepass texture. Its derivatives then reach across edges into
            // other surfaces' texels, and the band, highlight and rim ramps, whose width
            // follows `fwidth(N)`, light up along geometric edges. The interpolated
            // normal, as without a prepass, keeps toon shading the same whichever
            // passes the camera runs.
            fragment
                .shader_defs
                .retain(|def| !loads_prepass_normals(def));
            fragment.shader_defs.extend(light::shader_defs());
            // `read_material_ao` tells the AO texels of the sky apart.
            fragment.shader_defs.push(prepass::sky_depth_def());
            fragment.shader_defs.push(ShaderDefVal::UInt(
                "TOON_BANDING_SUMMED".into(),
                settings::BANDING_SUMMED,
            ));
            // Blended (transparent) meshes draw after the AO's composite and get none,
            // whatever `Ssao::apply` says: the AO texture holds what lies behind them.
            // Every other toon mesh reads the material AO texture, no occlusion where
            // no camera asks for it.
            let blended = fragment
                .targets
                .first()
                .and_then(|target| target.as_ref())
                .is_some_and(|target| target.blend.is_some());
            if blended {
                fragment.shader_defs.push("TOON_WITHOUT_AO".into());
            }
            match key.bind_group_data.ambient {
                ToonAmbient::Fixed => {}
                ToonAmbient::Scene => fragment.shader_defs.push("TOON_SCENE_AMBIENT".into()),
                ToonAmbient::SceneBanded => fragment.shader_defs.extend([
                    "TOON_SCENE_AMBIENT".into(),
                    "TOON_SCENE_AMBIENT_BANDED".into(),
                ]),
            }
            if key.bind_group_data.hard_shadows {
                // One hardware 2x2 read a light, whatever the view's filter: Bevy's
                // textures and comparison sampler, with `hard_shadows.wgsl`'s lookups
                // (Bevy's without their soft-shadow path). Bevy's own stay compiled
                // with their cheapest filter, as `shadows.wgsl` is imported either way.
                fragment.shader_defs.retain(|def| {
                    !matches!(def, ShaderDefVal::Bool(name, _) if name.starts_with("SHADOW_FILTER_METHOD_"))
                });
                fragment.shader_defs.extend([
                    "SHADOW_FILTER_METHOD_HARDWARE_2X2".into(),
                    HARD_SHADOWS_DEF.into(),
                ]);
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
        bevy::shader::load_shader_library!(app, "hard_shadows.wgsl");
        bevy::shader::load_shader_library!(app, "material_ao.wgsl");
        embedded_asset!(app, "toon.wgsl");
        embedded_asset!(app, "prepass.wgsl");
        app.add_plugins((
            MaterialPlugin::<ToonMaterial>::default(),
            light::ToonLightPlugin,
            scene::ToonScenePlugin,
            forward::ToonForwardPlugin,
        ))
        .add_systems(PostUpdate, warn_invalid_toon_materials);
        if let Some(render_app) = app.get_sub_app_mut(RenderApp) {
            render_app.add_systems(
                ExtractSchedule,
                rebind_material_ao
                    .after(MaterialAoSizing)
                    .after(AssetExtractionSystems),
            );
        }
    }
}

/// Every toon material rebuilds its bind group when the material AO texture is
/// reallocated, to bind the new one: when a camera first asks for it, a target outgrows
/// it, or no camera needs it any more. Done in the render world, by handing the
/// materials to this frame's asset preparation as if they had changed, so the game's
/// world sees no `AssetEvent::Modified` it did not cause. The pipelines stay: their key
/// does not depend on the texture.
fn rebind_material_ao(
    material_ao: Res<MaterialAo>,
    materials: Extract<Res<Assets<ToonMaterial>>>,
    mut extracted: ResMut<ExtractedAssets<MeshMaterial3d<ToonMaterial>>>,
) {
    if !material_ao.is_changed() || material_ao.is_added() {
        return;
    }
    for (id, material) in materials.iter() {
        // Those the game changed this frame are extracted already.
        if extracted.added.insert(id) {
            extracted.extracted.push((id, material.clone()));
        }
    }
}

#[cfg(test)]
mod tests {
    /// A def the shader never tests would leave the hard filter on Bevy's lookups, with
    /// no pixel to tell (the render test `shadows::` finds them equal): the import and
    /// each of the three lights' lookups test it.
    #[test]
    fn the_toon_shader_tests_the_hard_shadows_def() {
        let tests = include_str!("toon.wgsl")
            .matches(&format!("#ifdef {}\n", super::HARD_SHADOWS_DEF))
            .count();
        assert_eq!(tests, 4);
    }
}
