//! Render-world state shared by every NPR stage of one camera: the extracted settings,
//! the per-view uniform, the textures the camera's components ask for, and the bind
//! groups the stages read them through.

use bevy::{
    camera::Viewport,
    core_pipeline::{FullscreenShader, prepass::ViewPrepassTextures},
    ecs::entity::EntityHashSet,
    image::ToExtents,
    platform::collections::HashSet,
    prelude::*,
    render::{
        Extract, ExtractSchedule, Render, RenderApp, RenderStartup, RenderSystems,
        camera::{CameraRenderGraph, ExtractedCamera},
        render_resource::{
            binding_types::{texture_2d, texture_depth_2d, uniform_buffer},
            *,
        },
        renderer::{RenderContext, RenderDevice, RenderQueue},
        sync_world::RenderEntity,
        texture::{CachedTexture, TextureCache},
        view::{Msaa, ViewUniform, ViewUniforms},
    },
};

use crate::blur::AoBlur;
use crate::debug_view::NprDebugView;
use crate::outline::Outlines;
use crate::ssao::{Ssao, kernel};

/// The G-buffer at AO resolution: world-space unit normal in `xyz`, linear view depth
/// (distance in front of the camera, world units) in `w`. One texture so every blur
/// tap is one read; 32-bit floats so kilometre scenes keep centimetre depth precision.
pub(crate) const GBUFFER_FORMAT: TextureFormat = TextureFormat::Rgba32Float;
/// Ambient visibility in `[0, 1]`; 8 bits are plenty for a multiplier.
pub(crate) const AO_FORMAT: TextureFormat = TextureFormat::R8Unorm;

pub(crate) struct NprViewPlugin;

impl Plugin for NprViewPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(PostUpdate, disable_msaa);
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .add_systems(RenderStartup, init_layouts)
            .add_systems(ExtractSchedule, extract_npr_cameras)
            .add_systems(
                Render,
                (
                    prepare_npr_textures.in_set(RenderSystems::PrepareResources),
                    prepare_npr_uniforms.in_set(RenderSystems::PrepareResources),
                    prepare_npr_bind_groups.in_set(RenderSystems::PrepareBindGroups),
                ),
            );
    }
}

/// Ssao and Outlines read the single-sampled prepass, so, as Bevy does for deferred
/// rendering, MSAA is switched off (with one warning) on cameras that have them.
type NprStageFilter = Or<(With<Ssao>, With<Outlines>)>;

fn disable_msaa(mut cameras: Query<(Entity, &mut Msaa), NprStageFilter>) {
    for (entity, mut msaa) in &mut cameras {
        if *msaa != Msaa::Off {
            warn!(
                "camera {entity}: Ssao and Outlines are incompatible with MSAA ({:?}); \
                 MSAA has been disabled on this camera",
                *msaa
            );
            *msaa = Msaa::Off;
        }
    }
}

/// What one camera asked for, validated, in the render world. Present only on cameras
/// with at least one NPR stage.
#[derive(Component, Clone, Copy, Debug)]
pub(crate) struct ExtractedNpr {
    pub ssao: Option<Ssao>,
    pub outlines: Option<Outlines>,
    pub debug_view: NprDebugView,
    /// Physical pixels per logical pixel of the camera's target (line widths scale).
    pub scale_factor: f32,
}

/// Warnings are logged once per camera and problem, not every frame.
#[derive(Default)]
struct WarnedCameras {
    settings: HashSet<(Entity, &'static str)>,
    debug_without_source: EntityHashSet,
}

/// Every camera that renders a schedule, with what our components ask of it.
type NprCameraQuery<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        RenderEntity,
        &'static Camera,
        Option<&'static Ssao>,
        Option<&'static Outlines>,
        Option<&'static NprDebugView>,
        Option<&'static Msaa>,
        Has<bevy::pbr::ScreenSpaceAmbientOcclusion>,
    ),
    With<CameraRenderGraph>,
>;

fn extract_npr_cameras(
    mut commands: Commands,
    cameras: Extract<NprCameraQuery>,
    mut warned: Local<WarnedCameras>,
) {
    for (main_entity, render_entity, camera, ssao, outlines, debug_view, msaa, bevy_ssao) in
        &cameras
    {
        let Ok(mut target) = commands.get_entity(render_entity) else {
            continue;
        };
        let debug_view = debug_view.copied().unwrap_or_default();
        // `disable_msaa` runs every frame before extraction; this only catches a
        // camera whose Msaa changed after it.
        let msaa_on = msaa.is_some_and(|m| *m != Msaa::Off);
        let usable = camera.is_active && !msaa_on;
        let mut warn_fixed = |component: &str, fixed: Vec<&'static str>| {
            for field in fixed {
                if warned.settings.insert((main_entity, field)) {
                    warn!("camera {main_entity}: {component}::{field} is out of range; clamped");
                }
            }
        };
        let ssao = ssao.filter(|_| usable).map(|ssao| {
            let (ssao, fixed) = ssao.sanitized();
            warn_fixed("Ssao", fixed);
            ssao
        });
        let outlines = outlines.filter(|_| usable).map(|outlines| {
            let (outlines, fixed) = outlines.sanitized();
            warn_fixed("Outlines", fixed);
            outlines
        });
        let has_source = match debug_view {
            NprDebugView::Off => true,
            NprDebugView::Edges => outlines.is_some(),
            NprDebugView::BevySsao => bevy_ssao,
            _ => ssao.is_some(),
        };
        if !has_source && usable && warned.debug_without_source.insert(main_entity) {
            warn!(
                "camera {main_entity}: NprDebugView::{debug_view:?} shows a buffer of a \
                 stage this camera does not run (Ssao for AO, depth and normals; \
                 Outlines for edges; Bevy's ScreenSpaceAmbientOcclusion for BevySsao); \
                 the scene is drawn instead"
            );
        }
        // Showing Bevy's own SSAO needs the view group, nothing else of ours.
        let shows_bevy_ssao = debug_view == NprDebugView::BevySsao && bevy_ssao && usable;
        if ssao.is_none() && outlines.is_none() && !shows_bevy_ssao {
            target.remove::<(
                ExtractedNpr,
                AoTextures,
                AoBindGroups,
                NprUniform,
                NprViewBindGroup,
                crate::outline::OutlineTextures,
                crate::outline::OutlineBindGroups,
            )>();
            continue;
        }
        if ssao.is_none() {
            target.remove::<(AoTextures, AoBindGroups)>();
        }
        if outlines.is_none() {
            target.remove::<(
                crate::outline::OutlineTextures,
                crate::outline::OutlineBindGroups,
            )>();
        }
        target.insert(ExtractedNpr {
            ssao,
            outlines,
            debug_view: if has_source {
                debug_view
            } else {
                NprDebugView::Off
            },
            scale_factor: camera.target_scaling_factor().unwrap_or(1.0),
        });
    }
}

/// The AO textures of one view with `Ssao`, allocated only for what its settings ask for.
#[derive(Component)]
pub(crate) struct AoTextures {
    /// Size of the AO-resolution textures.
    pub ao_size: UVec2,
    /// Normals and linear depth, see [`GBUFFER_FORMAT`].
    pub gbuffer: CachedTexture,
    pub raw_ao: CachedTexture,
    /// Intermediate of the separable bilateral blur.
    pub blur_scratch: Option<CachedTexture>,
    /// `None` when the blur is off: the raw AO is applied directly.
    pub blurred_ao: Option<CachedTexture>,
}

impl AoTextures {
    /// The AO the composite applies.
    pub fn final_ao(&self) -> &CachedTexture {
        self.blurred_ao.as_ref().unwrap_or(&self.raw_ao)
    }
}

/// A 2D texture the NPR passes render into and later passes read, from Bevy's
/// texture cache (reused across frames while the size stays the same).
pub(crate) fn render_target_texture(
    texture_cache: &mut TextureCache,
    render_device: &RenderDevice,
    label: &'static str,
    size: UVec2,
    format: TextureFormat,
) -> CachedTexture {
    texture_cache.get(
        render_device,
        TextureDescriptor {
            label: Some(label),
            size: size.max(UVec2::ONE).to_extents(),
            mip_level_count: 1,
            sample_count: 1,
            dimension: TextureDimension::D2,
            format,
            usage: TextureUsages::RENDER_ATTACHMENT | TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        },
    )
}

/// Size of the AO textures for a viewport: rounded up, never zero.
pub(crate) fn ao_texture_size(viewport: UVec2, divisor: u32) -> UVec2 {
    UVec2::new(viewport.x.div_ceil(divisor), viewport.y.div_ceil(divisor)).max(UVec2::ONE)
}

fn prepare_npr_textures(
    mut commands: Commands,
    mut texture_cache: ResMut<TextureCache>,
    render_device: Res<RenderDevice>,
    views: Query<(Entity, &ExtractedCamera, &ExtractedNpr)>,
) {
    for (entity, camera, npr) in &views {
        let (Some(viewport), Some(ssao)) = (camera.physical_viewport_size, npr.ssao) else {
            continue;
        };
        let ao_size = ao_texture_size(viewport, ssao.resolution.divisor());
        let mut texture = |label: &'static str, format: TextureFormat| {
            render_target_texture(&mut texture_cache, &render_device, label, ao_size, format)
        };
        let gbuffer = texture("npr_gbuffer", GBUFFER_FORMAT);
        let raw_ao = texture("npr_raw_ao", AO_FORMAT);
        let blur_scratch = matches!(ssao.blur, AoBlur::Bilateral { .. })
            .then(|| texture("npr_blur_scratch", AO_FORMAT));
        let blurred_ao = (ssao.blur != AoBlur::None).then(|| texture("npr_blurred_ao", AO_FORMAT));
        commands.entity(entity).insert(AoTextures {
            ao_size,
            gbuffer,
            raw_ao,
            blur_scratch,
            blurred_ao,
        });
    }
}

/// Per-view constants of every stage. Field order and types match `NprSettings` in
/// `common.wgsl`.
#[derive(ShaderType, Clone)]
pub(crate) struct NprSettingsUniform {
    ao_size: Vec2,
    /// Full-resolution pixels per AO pixel.
    ao_divisor: f32,
    radius: f32,
    intensity: f32,
    bias: f32,
    blur_radius: u32,
    depth_sigma: f32,
    normal_sigma: f32,
    /// Linear RGB, alpha = opacity, of silhouette, ridge and valley lines.
    silhouette_color: Vec4,
    ridge_color: Vec4,
    valley_color: Vec4,
    /// Line widths in physical pixels (silhouette, ridge, valley; 0 = off) and, in
    /// `w`, the search radius of the distance passes.
    line_widths: Vec4,
    /// Silhouette relative depth jump, ridge and valley cosines of the crease angle.
    edge_thresholds: Vec4,
    noise: [Vec4; 16],
    kernel: [Vec4; Ssao::MAX_SAMPLES as usize],
}

/// The uniform buffer of one view, rewritten each frame (4 KiB).
#[derive(Component)]
pub(crate) struct NprUniform(UniformBuffer<NprSettingsUniform>);

fn prepare_npr_uniforms(
    mut commands: Commands,
    render_device: Res<RenderDevice>,
    render_queue: Res<RenderQueue>,
    mut views: Query<(
        Entity,
        &ExtractedNpr,
        Option<&AoTextures>,
        Option<&mut NprUniform>,
    )>,
    mut kernel_cache: Local<Option<(u32, [Vec4; Ssao::MAX_SAMPLES as usize])>>,
) {
    for (entity, npr, textures, uniform) in &mut views {
        // Cameras with outlines only still bind the uniform; AO fields are unused.
        let ssao = &npr.ssao.unwrap_or_default();
        let kernel = match *kernel_cache {
            Some((samples, kernel)) if samples == ssao.samples => kernel,
            _ => {
                let mut padded = [Vec4::ZERO; Ssao::MAX_SAMPLES as usize];
                for (slot, point) in padded
                    .iter_mut()
                    .zip(kernel::hemisphere_kernel(ssao.samples))
                {
                    *slot = point.extend(0.0);
                }
                *kernel_cache = Some((ssao.samples, padded));
                padded
            }
        };
        let (blur_radius, depth_sigma, normal_sigma) = match ssao.blur {
            AoBlur::Bilateral {
                radius,
                depth_sigma,
                normal_sigma,
            } => (radius, depth_sigma, normal_sigma),
            _ => (0, 1.0, 1.0),
        };
        let lines = crate::outline::OutlineUniform::new(npr.outlines.as_ref(), npr.scale_factor);
        let value = NprSettingsUniform {
            ao_size: textures.map_or(Vec2::ONE, |t| t.ao_size.as_vec2()),
            ao_divisor: ssao.resolution.divisor() as f32,
            radius: ssao.radius,
            intensity: ssao.intensity,
            bias: ssao.bias,
            blur_radius,
            depth_sigma,
            normal_sigma,
            silhouette_color: lines.colors[0],
            ridge_color: lines.colors[1],
            valley_color: lines.colors[2],
            line_widths: lines.widths,
            edge_thresholds: lines.thresholds,
            noise: kernel::rotation_noise(),
            kernel,
        };
        match uniform {
            Some(mut uniform) => {
                uniform.0.set(value);
                uniform.0.write_buffer(&render_device, &render_queue);
            }
            None => {
                let mut buffer = UniformBuffer::from(value);
                buffer.set_label(Some("npr_settings"));
                buffer.write_buffer(&render_device, &render_queue);
                commands.entity(entity).insert(NprUniform(buffer));
            }
        }
    }
}

/// Bind group layouts shared by the stages:
/// - `view` (group 0 of every pass): Bevy's view uniform, our settings, prepass depth
///   and normals;
/// - `texture` (the later groups): one unfilterable texture, the output of an earlier
///   pass (G-buffer, an AO texture, edges, distances).
#[derive(Resource, Clone)]
pub(crate) struct NprViewLayouts {
    pub view: BindGroupLayoutDescriptor,
    pub texture: BindGroupLayoutDescriptor,
}

pub(crate) fn init_layouts(mut commands: Commands) {
    let unfilterable = TextureSampleType::Float { filterable: false };
    let stages = ShaderStages::FRAGMENT;
    commands.insert_resource(NprViewLayouts {
        view: BindGroupLayoutDescriptor::new(
            "npr_view_layout",
            &BindGroupLayoutEntries::sequential(
                stages,
                (
                    uniform_buffer::<ViewUniform>(true),
                    uniform_buffer::<NprSettingsUniform>(false),
                    texture_depth_2d(),
                    texture_2d(unfilterable),
                ),
            ),
        ),
        texture: BindGroupLayoutDescriptor::new(
            "npr_texture_layout",
            &BindGroupLayoutEntries::single(stages, texture_2d(unfilterable)),
        ),
    });
}

/// Group 0 of every NPR pass of one view.
#[derive(Component)]
pub(crate) struct NprViewBindGroup(pub BindGroup);

/// Groups binding each AO-stage texture as the input of a later pass.
#[derive(Component)]
pub(crate) struct AoBindGroups {
    pub gbuffer: BindGroup,
    pub raw_ao: BindGroup,
    pub blur_scratch: Option<BindGroup>,
    pub final_ao: BindGroup,
}

/// A bind group of the shared one-texture layout.
pub(crate) fn texture_bind_group(
    render_device: &RenderDevice,
    pipeline_cache: &PipelineCache,
    layouts: &NprViewLayouts,
    label: &'static str,
    texture: &CachedTexture,
) -> BindGroup {
    render_device.create_bind_group(
        label,
        &pipeline_cache.get_bind_group_layout(&layouts.texture),
        &BindGroupEntries::single(&texture.default_view),
    )
}

fn prepare_npr_bind_groups(
    mut commands: Commands,
    render_device: Res<RenderDevice>,
    pipeline_cache: Res<PipelineCache>,
    layouts: Res<NprViewLayouts>,
    view_uniforms: Res<ViewUniforms>,
    views: Query<(
        Entity,
        &NprUniform,
        &ViewPrepassTextures,
        Option<&AoTextures>,
    )>,
) {
    let Some(view_binding) = view_uniforms.uniforms.binding() else {
        return;
    };
    let view_layout = pipeline_cache.get_bind_group_layout(&layouts.view);
    for (entity, uniform, prepass, ao) in &views {
        let (Some(depth), Some(normals), Some(settings)) = (
            prepass.depth_view(),
            prepass.normal_view(),
            uniform.0.binding(),
        ) else {
            continue;
        };
        let view = render_device.create_bind_group(
            "npr_view_bind_group",
            &view_layout,
            &BindGroupEntries::sequential((view_binding.clone(), settings, depth, normals)),
        );
        let mut entity = commands.entity(entity);
        entity.insert(NprViewBindGroup(view));
        let Some(ao) = ao else {
            continue;
        };
        let single = |label, texture| {
            texture_bind_group(&render_device, &pipeline_cache, &layouts, label, texture)
        };
        entity.insert(AoBindGroups {
            gbuffer: single("npr_gbuffer_bind_group", &ao.gbuffer),
            raw_ao: single("npr_raw_ao_bind_group", &ao.raw_ao),
            blur_scratch: ao
                .blur_scratch
                .as_ref()
                .map(|t| single("npr_blur_scratch_bind_group", t)),
            final_ao: single("npr_final_ao_bind_group", ao.final_ao()),
        });
    }
}

/// A fullscreen-triangle pipeline: every NPR stage is a fragment shader, so it runs
/// where compute or storage textures are missing (WebGL2, small mobile GPUs).
pub(crate) fn fullscreen_pipeline(
    label: &'static str,
    layout: Vec<BindGroupLayoutDescriptor>,
    fullscreen: &FullscreenShader,
    shader: Handle<Shader>,
    shader_defs: Vec<bevy::shader::ShaderDefVal>,
    target: ColorTargetState,
) -> RenderPipelineDescriptor {
    RenderPipelineDescriptor {
        label: Some(label.into()),
        layout,
        vertex: fullscreen.to_vertex_state(),
        fragment: Some(FragmentState {
            shader,
            shader_defs,
            targets: vec![Some(target)],
            ..default()
        }),
        ..default()
    }
}

/// Draws one fullscreen triangle over the camera's viewport of the main colour target.
pub(crate) fn draw_over_view(
    ctx: &mut RenderContext,
    label: &'static str,
    attachment: RenderPassColorAttachment,
    viewport: Option<&Viewport>,
    pipeline: &RenderPipeline,
    bind_groups: &[(&BindGroup, &[u32])],
) {
    let mut pass = ctx.begin_tracked_render_pass(RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(attachment)],
        ..default()
    });
    if let Some(viewport) = viewport {
        pass.set_camera_viewport(viewport);
    }
    pass.set_render_pipeline(pipeline);
    for (index, (group, offsets)) in bind_groups.iter().enumerate() {
        pass.set_bind_group(index, group, offsets);
    }
    pass.draw(0..3, 0..1);
}

/// Draws one fullscreen triangle into `target` (cleared first: every pixel is written).
pub(crate) fn draw_fullscreen(
    encoder: &mut CommandEncoder,
    label: &'static str,
    target: &TextureView,
    pipeline: &RenderPipeline,
    bind_groups: &[(&BindGroup, &[u32])],
) {
    let mut pass = encoder.begin_render_pass(&RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(RenderPassColorAttachment {
            view: target,
            depth_slice: None,
            resolve_target: None,
            ops: Operations {
                load: LoadOp::Clear(LinearRgba::WHITE.into()),
                store: StoreOp::Store,
            },
        })],
        ..default()
    });
    pass.set_pipeline(pipeline);
    for (index, (group, offsets)) in bind_groups.iter().enumerate() {
        pass.set_bind_group(index as u32, *group, offsets);
    }
    pass.draw(0..3, 0..1);
}
