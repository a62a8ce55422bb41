//! The per-entity lines: a fullscreen pass over the camera's colour that draws, round
//! every marked shape in the mask, its style's line.

use bevy::{
    asset::embedded_asset,
    core_pipeline::schedule::Core3d,
    platform::collections::HashMap,
    prelude::*,
    render::{
        GpuResourceAppExt, Render, RenderApp, RenderSystems,
        diagnostic::RecordDiagnostics,
        render_phase::{PhaseItem, SortedRenderPhase, ViewSortedRenderPhases},
        render_resource::{
            binding_types::{texture_2d, uniform_buffer},
            *,
        },
        renderer::{RenderContext, RenderDevice, RenderQueue, ViewQuery},
        view::{ExtractedView, RetainedViewEntity, ViewTarget},
    },
    shader::ShaderDefVal,
};

use super::phase::EntityMask3d;
use super::{EntityMaskViews, EntityOutline, EntityOutlines, HIDDEN_SLOT};
use crate::fullscreen::fullscreen_pipeline;
use crate::prepass::PrepassKey;
use crate::schedule::NprSystems;

pub(super) struct EntityLinesPlugin;

impl Plugin for EntityLinesPlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "lines.wgsl");
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .init_resource::<SpecializedRenderPipelines<EntityLinesPipeline>>()
            .init_resource::<EntityLineStyles>()
            .init_resource::<EntityLineViews>()
            .init_gpu_resource::<EntityLinesPipeline>()
            .add_systems(
                Render,
                prepare_entity_lines.in_set(RenderSystems::PrepareBindGroups),
            )
            .add_systems(Core3d, entity_lines_node.in_set(NprSystems::EntityLines));
    }
}

/// Slots a style table holds: slot 0 (no marked mesh) and the styles.
const STYLE_SLOTS: usize = EntityOutline::MAX_STYLES + 1;
/// Rows of four widths the table holds.
const STYLE_WIDTH_ROWS: usize = STYLE_SLOTS.div_ceil(4);

/// The line styles by slot; mirrors `Styles` in `lines.wgsl`.
#[derive(ShaderType, Clone)]
struct EntityLineStylesUniform {
    /// Linear colour of each slot's line (straight alpha).
    colors: [Vec4; STYLE_SLOTS],
    /// Width of each slot's line, four to a vector.
    widths: [Vec4; STYLE_WIDTH_ROWS],
}

impl Default for EntityLineStylesUniform {
    fn default() -> Self {
        Self {
            colors: [Vec4::ZERO; STYLE_SLOTS],
            widths: [Vec4::ZERO; STYLE_WIDTH_ROWS],
        }
    }
}

/// Render world: the style table, written each frame a line is drawn.
#[derive(Resource, Default)]
struct EntityLineStyles(UniformBuffer<EntityLineStylesUniform>);

/// One view's line pass this frame: its pipeline, bind group and the part of the
/// target it draws over (the marked meshes' boxes, widened by the widest line).
struct EntityLineView {
    pipeline: CachedRenderPipelineId,
    group: BindGroup,
    scissor: URect,
}

/// Render world: each view's line pass this frame (rebuilt every frame).
#[derive(Resource, Default)]
struct EntityLineViews(HashMap<RetainedViewEntity, EntityLineView>);

/// The pixels of `viewport` (origin, size) that the marked meshes of `phase` with a line
/// can be drawn over, widened by `radius`; `None` if none. A mesh without bounds, or
/// with a corner behind the camera, takes the whole viewport.
fn line_scissor(
    view: &ExtractedView,
    phase: &SortedRenderPhase<EntityMask3d>,
    outlines: &EntityOutlines,
    radius: u32,
) -> Option<URect> {
    let viewport = URect::from_corners(view.viewport.xy(), view.viewport.xy() + view.viewport.zw());
    let clip_from_world = view
        .clip_from_world
        .unwrap_or_else(|| view.clip_from_view * view.world_from_view.to_matrix().inverse());
    let mut covered: Option<Rect> = None;
    for item in phase.items.values() {
        let Some(outline) = outlines.entities.get(&item.main_entity()) else {
            continue;
        };
        if outline.slot == HIDDEN_SLOT {
            continue;
        }
        let Some([low, high]) = outline.bounds else {
            return Some(viewport);
        };
        for corner in 0..8 {
            let point = Vec3::select(
                BVec3::new(corner & 1 != 0, corner & 2 != 0, corner & 4 != 0),
                high,
                low,
            );
            let clip = clip_from_world * point.extend(1.0);
            if clip.w <= 1e-6 {
                return Some(viewport);
            }
            let ndc = clip.truncate() / clip.w;
            let pixel = viewport.min.as_vec2()
                + Vec2::new(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5) * viewport.size().as_vec2();
            let here = Rect::from_corners(pixel, pixel);
            covered = Some(covered.map_or(here, |rect| rect.union(here)));
        }
    }
    let covered = covered?.inflate(radius as f32 + 1.0);
    let rect = URect::from_corners(
        covered.min.floor().max(Vec2::ZERO).as_uvec2(),
        covered.max.ceil().max(Vec2::ZERO).as_uvec2(),
    )
    .intersect(viewport);
    (!rect.is_empty()).then_some(rect)
}

fn lines_layout() -> BindGroupLayoutDescriptor {
    BindGroupLayoutDescriptor::new(
        "npr_entity_lines_layout",
        &BindGroupLayoutEntries::sequential(
            ShaderStages::FRAGMENT,
            (
                texture_2d(TextureSampleType::Float { filterable: false }),
                uniform_buffer::<EntityLineStylesUniform>(false),
            ),
        ),
    )
}

fullscreen_pipeline!(EntityLinesPipeline, "lines.wgsl");

impl SpecializedRenderPipeline for EntityLinesPipeline {
    /// The main texture's format, and the search radius: a constant trip count (a loop
    /// bounded by a uniform makes lavapipe recompile the shader every frame; see
    /// `outline/pipeline.rs`).
    type Key = (TextureFormat, u32);

    fn specialize(&self, (format, radius): Self::Key) -> RenderPipelineDescriptor {
        self.0.descriptor(
            "npr_entity_lines_pipeline",
            None,
            vec![lines_layout()],
            PrepassKey::default(),
            vec![
                ShaderDefVal::Int("SEARCH_RADIUS".into(), radius as i32),
                ShaderDefVal::UInt("HIDDEN_SLOT".into(), HIDDEN_SLOT.into()),
                ShaderDefVal::UInt("STYLE_SLOTS".into(), STYLE_SLOTS as u32),
                ShaderDefVal::UInt("STYLE_WIDTH_ROWS".into(), STYLE_WIDTH_ROWS as u32),
            ],
            ColorTargetState {
                format,
                blend: Some(BlendState::PREMULTIPLIED_ALPHA_BLENDING),
                write_mask: ColorWrites::ALL,
            },
        )
    }
}

#[allow(clippy::too_many_arguments)]
fn prepare_entity_lines(
    outlines: Res<EntityOutlines>,
    masks: Res<EntityMaskViews>,
    mut styles: ResMut<EntityLineStyles>,
    mut views: ResMut<EntityLineViews>,
    targets: Query<(&ExtractedView, &ViewTarget)>,
    phases: Res<ViewSortedRenderPhases<EntityMask3d>>,
    mut pipelines: ResMut<SpecializedRenderPipelines<EntityLinesPipeline>>,
    pipeline: Res<EntityLinesPipeline>,
    pipeline_cache: Res<PipelineCache>,
    render_device: Res<RenderDevice>,
    render_queue: Res<RenderQueue>,
) {
    views.0.clear();
    if !outlines.has_lines() || !masks.0.values().any(|mask| mask.has_lines) {
        return;
    }
    let mut table = EntityLineStylesUniform::default();
    for (index, (color, width)) in outlines.styles.iter().enumerate() {
        let slot = index + 1;
        table.colors[slot] = Vec4::from_array(color.to_f32_array());
        table.widths[slot / 4][slot % 4] = *width;
    }
    styles.0.set(table);
    styles.0.write_buffer(&render_device, &render_queue);
    let Some(styles) = styles.0.binding() else {
        return;
    };
    let radius = outlines.radius();
    for (view, target) in &targets {
        let Some(mask) = masks.0.get(&view.retained_view_entity) else {
            continue;
        };
        let Some(phase) = phases.get(&view.retained_view_entity) else {
            continue;
        };
        let Some(scissor) = mask
            .has_lines
            .then(|| line_scissor(view, phase, &outlines, radius))
            .flatten()
        else {
            continue;
        };
        let id = pipelines.specialize(
            &pipeline_cache,
            &pipeline,
            (target.main_texture_format(), radius),
        );
        let group = render_device.create_bind_group(
            "npr_entity_lines_bind_group",
            &pipeline_cache.get_bind_group_layout(&lines_layout()),
            &BindGroupEntries::sequential((&mask.mask.default_view, styles.clone())),
        );
        views.0.insert(
            view.retained_view_entity,
            EntityLineView {
                pipeline: id,
                group,
                scissor,
            },
        );
    }
}

fn entity_lines_node(
    view: ViewQuery<(&ExtractedView, &ViewTarget)>,
    views: Res<EntityLineViews>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (extracted, target) = view.into_inner();
    let Some(lines) = views.0.get(&extracted.retained_view_entity) else {
        return;
    };
    let Some(pipeline) = pipeline_cache.get_render_pipeline(lines.pipeline) else {
        return;
    };
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let span = diagnostics.time_span(ctx.command_encoder(), "npr/entity_lines");
    // Onto the resolved image, as the camera's own lines, over the marked meshes' part
    // of it only.
    let mut pass = ctx.begin_tracked_render_pass(RenderPassDescriptor {
        label: Some("npr_entity_lines"),
        color_attachments: &[Some(target.get_unsampled_color_attachment())],
        ..default()
    });
    let URect { min, max } = lines.scissor;
    pass.set_viewport(
        min.x as f32,
        min.y as f32,
        (max.x - min.x) as f32,
        (max.y - min.y) as f32,
        0.0,
        1.0,
    );
    pass.set_scissor_rect(min.x, min.y, max.x - min.x, max.y - min.y);
    pass.set_render_pipeline(pipeline);
    pass.set_bind_group(0, &lines.group, &[]);
    pass.draw(0..3, 0..1);
    drop(pass);
    span.end(ctx.command_encoder());
}
