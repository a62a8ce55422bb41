//! Temporal accumulation of the raw AO ([`TemporalAo`]): one fullscreen pass between
//! the SSAO pass and the blur, blending this frame's raw AO into last frame's,
//! reprojected with Bevy's motion vectors. The history lives in two textures per view
//! that swap every frame.

use bevy::{
    asset::embedded_asset,
    core_pipeline::{prepass::ViewPrepassTextures, schedule::Core3d},
    ecs::query::QueryItem,
    image::ToExtents,
    prelude::*,
    render::{
        GpuResourceAppExt, Render, RenderApp, RenderSystems,
        camera::ExtractedCamera,
        diagnostic::RecordDiagnostics,
        extract_component::{ExtractComponent, ExtractComponentPlugin},
        render_resource::{
            binding_types::{texture_2d, texture_2d_multisampled, uniform_buffer as uniform_entry},
            *,
        },
        renderer::{RenderContext, RenderDevice, RenderQueue, ViewQuery},
        sync_component::SyncComponent,
        view::{ExtractedView, Msaa, ViewUniformOffset},
    },
};

use super::resources::{
    AoBindGroups, AoFloatPrecision, AoPhase, AoTextures, ao_format, ao_shader_defs, ao_view_layout,
    gbuffer_layout,
};
use super::settings::Ssao;
use super::temporal_settings::TemporalAo;
use crate::fullscreen::{cleared_to_white, fullscreen_pipeline};
use crate::memory::{NprTexture, StageTextures, report_view_textures};
use crate::prepass::PrepassKey;
use crate::schedule::NprSystems;
use crate::validation::{Sanitize, validate};

/// The history: the AO (16-bit unorm: 8 bits would stop converging 5/255 short of the
/// mean), the frames averaged, linear depth and an octahedral normal, packed into 64
/// bits (`temporal.wgsl` says how). Integers, so WebGL2 renders into it without
/// extensions; 8 bytes a texel (it was an `Rgba32Uint` of four 32-bit values, 16).
const HISTORY_FORMAT: TextureFormat = TextureFormat::Rg32Uint;

pub(crate) struct TemporalPlugin;

impl Plugin for TemporalPlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "temporal.wgsl");
        app.register_type::<TemporalAo>()
            .add_plugins(ExtractComponentPlugin::<TemporalAo>::default());
        validate::<TemporalAo>(app);
        report_view_textures::<AoHistory>(app);
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .init_resource::<SpecializedRenderPipelines<TemporalPipeline>>()
            .init_gpu_resource::<TemporalPipeline>()
            .add_systems(
                Render,
                (
                    prepare_history.in_set(RenderSystems::PrepareResources),
                    prepare_temporal_pipelines.in_set(RenderSystems::Prepare),
                    prepare_temporal_bind_groups.in_set(RenderSystems::PrepareBindGroups),
                ),
            )
            .add_systems(Core3d, temporal_node.in_set(NprSystems::Temporal));
    }
}

// `pub` because `SyncComponent::Target` names them; this module is private to the crate.
impl SyncComponent for TemporalAo {
    /// The history and the phase counter go with it.
    type Target = (
        TemporalAo,
        AoPhase,
        AoHistory,
        TemporalPipelineId,
        TemporalBindGroup,
    );
}

impl ExtractComponent for TemporalAo {
    type QueryData = &'static TemporalAo;
    type QueryFilter = (With<Camera>, With<Ssao>);
    type Out = TemporalAo;

    /// The validated settings (warned about in the main world).
    fn extract_component(temporal: QueryItem<'_, '_, Self::QueryData>) -> Option<TemporalAo> {
        Some(temporal.sanitized().0)
    }
}

/// Per-view constants of the temporal pass; mirrors `TemporalSettings` in
/// `temporal.wgsl`.
#[derive(ShaderType, Clone, Default)]
struct TemporalSettingsUniform {
    previous_view_from_world: Mat4,
    max_frames: f32,
    history_valid: f32,
    depth_tolerance: f32,
}

/// One history texture (the view keeps the texture alive).
struct HistoryTexture {
    texture: Texture,
    view: TextureView,
}

/// A view's history and what the next frame needs of this one.
#[derive(Component)]
pub struct AoHistory {
    textures: [HistoryTexture; 2],
    size: UVec2,
    /// This frame's view matrix, last frame's next frame.
    view_from_world: Mat4,
    uniform: UniformBuffer<TemporalSettingsUniform>,
}

impl StageTextures for AoHistory {
    fn textures(&self) -> Vec<NprTexture> {
        let [a, b] = &self.textures;
        vec![
            NprTexture::of("npr_ao_history_a", &a.texture),
            NprTexture::of("npr_ao_history_b", &b.texture),
        ]
    }
}

impl AoHistory {
    fn new(render_device: &RenderDevice, size: UVec2, view_from_world: Mat4) -> Self {
        let texture = |label| {
            let texture = render_device.create_texture(&TextureDescriptor {
                label: Some(label),
                size: size.to_extents(),
                mip_level_count: 1,
                sample_count: 1,
                dimension: TextureDimension::D2,
                format: HISTORY_FORMAT,
                usage: TextureUsages::RENDER_ATTACHMENT | TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            });
            let view = texture.create_view(&TextureViewDescriptor::default());
            HistoryTexture { texture, view }
        };
        let mut uniform = UniformBuffer::default();
        uniform.set_label(Some("npr_temporal_settings"));
        Self {
            textures: [texture("npr_ao_history_a"), texture("npr_ao_history_b")],
            size,
            view_from_world,
            uniform,
        }
    }

    /// Last frame's history, read this frame. The view's one frame counter
    /// ([`AoPhase`], which also turns the kernel) picks it: a remade history is not read
    /// on its first frame, whichever texture that is.
    fn read(&self, phase: &AoPhase) -> &HistoryTexture {
        &self.textures[(phase.frame % 2) as usize]
    }

    /// This frame's history, read next frame.
    fn write(&self, phase: &AoPhase) -> &HistoryTexture {
        &self.textures[(phase.frame % 2 + 1) as usize % 2]
    }
}

/// What `prepare_history` reads and writes of a view.
type HistoryViewItem = (
    Entity,
    &'static ExtractedCamera,
    &'static ExtractedView,
    &'static Ssao,
    &'static TemporalAo,
    Option<&'static mut AoHistory>,
);

/// Swaps the history textures, or makes them anew for a new view or a new AO size
/// (the history is then not read), and writes the pass's uniform.
fn prepare_history(
    mut commands: Commands,
    render_device: Res<RenderDevice>,
    render_queue: Res<RenderQueue>,
    mut views: Query<HistoryViewItem>,
) {
    for (entity, camera, view, ssao, temporal, history) in &mut views {
        let Some(viewport) = camera.physical_viewport_size else {
            continue;
        };
        let size = ssao.resolution.texture_size(viewport);
        let view_from_world = view.world_from_view.to_matrix().inverse();
        let settings = |previous_view_from_world, valid: bool| TemporalSettingsUniform {
            previous_view_from_world,
            max_frames: temporal.max_frames as f32,
            history_valid: if valid { 1.0 } else { 0.0 },
            depth_tolerance: temporal.depth_tolerance,
        };
        match history {
            Some(mut history) if history.size == size => {
                let previous = history.view_from_world;
                history.uniform.set(settings(previous, true));
                history.uniform.write_buffer(&render_device, &render_queue);
                history.view_from_world = view_from_world;
            }
            _ => {
                let mut history = AoHistory::new(&render_device, size, view_from_world);
                history.uniform.set(settings(view_from_world, false));
                history.uniform.write_buffer(&render_device, &render_queue);
                commands.entity(entity).insert(history);
            }
        }
    }
}

fullscreen_pipeline!(
    /// The temporal pass's pipeline: specialised on how the prepass (and so the motion
    /// vectors) is bound and on the AO format.
    TemporalPipeline,
    "temporal.wgsl"
);

/// Group 2 of the temporal pass: raw AO, last frame's history, motion vectors, the
/// pass's settings.
fn temporal_layout(key: PrepassKey) -> BindGroupLayoutDescriptor {
    let float = TextureSampleType::Float { filterable: false };
    let motion = if key.multisampled {
        texture_2d_multisampled(float)
    } else {
        texture_2d(float)
    };
    BindGroupLayoutDescriptor::new(
        "npr_temporal_layout",
        &BindGroupLayoutEntries::sequential(
            ShaderStages::FRAGMENT,
            (
                texture_2d(float),
                texture_2d(TextureSampleType::Uint),
                motion,
                uniform_entry::<TemporalSettingsUniform>(false),
            ),
        ),
    )
}

impl SpecializedRenderPipeline for TemporalPipeline {
    type Key = (PrepassKey, TextureFormat);

    fn specialize(&self, (key, format): Self::Key) -> RenderPipelineDescriptor {
        let mut descriptor = self.0.descriptor(
            "npr_temporal_pipeline",
            None,
            vec![ao_view_layout(key), gbuffer_layout(), temporal_layout(key)],
            key,
            ao_shader_defs(),
            ColorTargetState::from(HISTORY_FORMAT),
        );
        // Location 1: the accumulated AO.
        if let Some(fragment) = descriptor.fragment.as_mut() {
            fragment.targets.push(Some(ColorTargetState::from(format)));
        }
        descriptor
    }
}

/// Render-world id of one view's temporal pipeline.
#[derive(Component)]
pub struct TemporalPipelineId(CachedRenderPipelineId);

/// What a view's temporal pipeline is specialised on.
type TemporalViewItem = (Entity, Option<&'static Msaa>, Has<AoFloatPrecision>);

fn prepare_temporal_pipelines(
    mut commands: Commands,
    pipeline_cache: Res<PipelineCache>,
    mut pipelines: ResMut<SpecializedRenderPipelines<TemporalPipeline>>,
    pipeline: Res<TemporalPipeline>,
    views: Query<TemporalViewItem, (With<TemporalAo>, With<Ssao>)>,
) {
    for (entity, msaa, float_precision) in &views {
        let key = (PrepassKey::of(msaa), ao_format(float_precision));
        let id = pipelines.specialize(&pipeline_cache, &pipeline, key);
        commands.entity(entity).insert(TemporalPipelineId(id));
    }
}

/// What a view's temporal bind group is made of.
type TemporalBindGroupItem = (
    Entity,
    &'static AoTextures,
    &'static AoHistory,
    &'static AoPhase,
    &'static ViewPrepassTextures,
    Option<&'static Msaa>,
);

/// Group 2 of one view's temporal pass this frame.
#[derive(Component)]
pub struct TemporalBindGroup(BindGroup);

fn prepare_temporal_bind_groups(
    mut commands: Commands,
    render_device: Res<RenderDevice>,
    pipeline_cache: Res<PipelineCache>,
    views: Query<TemporalBindGroupItem>,
) {
    for (entity, textures, history, phase, prepass, msaa) in &views {
        let (Some(motion), Some(settings)) =
            (prepass.motion_vectors_view(), history.uniform.binding())
        else {
            continue;
        };
        let layout = pipeline_cache.get_bind_group_layout(&temporal_layout(PrepassKey::of(msaa)));
        commands
            .entity(entity)
            .insert(TemporalBindGroup(render_device.create_bind_group(
                "npr_temporal_bind_group",
                &layout,
                &BindGroupEntries::sequential((
                    &textures.raw_ao.default_view,
                    &history.read(phase).view,
                    motion,
                    settings,
                )),
            )));
    }
}

fn temporal_node(
    view: ViewQuery<(
        &TemporalPipelineId,
        &TemporalBindGroup,
        &AoTextures,
        &AoHistory,
        &AoPhase,
        &AoBindGroups,
        &ViewUniformOffset,
    )>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (pipeline_id, group, textures, history, phase, ao_groups, view_offset) = view.into_inner();
    let (Some(pipeline), Some(accumulated)) = (
        pipeline_cache.get_render_pipeline(pipeline_id.0),
        &textures.temporal_ao,
    ) else {
        return;
    };
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let span = diagnostics.time_span(ctx.command_encoder(), "npr/temporal");
    {
        let mut pass = ctx
            .command_encoder()
            .begin_render_pass(&RenderPassDescriptor {
                label: Some("npr_temporal"),
                color_attachments: &[
                    Some(cleared_to_white(&history.write(phase).view)),
                    Some(cleared_to_white(&accumulated.default_view)),
                ],
                ..default()
            });
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, &ao_groups.view, &[view_offset.offset]);
        pass.set_bind_group(1, &ao_groups.gbuffer, &[]);
        pass.set_bind_group(2, &group.0, &[]);
        pass.draw(0..3, 0..1);
    }
    span.end(ctx.command_encoder());
}
