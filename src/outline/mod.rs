//! The paper's stage 6: black lines on silhouettes, ridges and valleys, from the
//! prepass depth and normals, drawn over the colour before tonemapping.
//!
//! Three fullscreen passes at the viewport's resolution:
//! 1. **edges**: each pixel is flagged as silhouette (a neighbour is farther than the
//!    plane through this pixel and its opposite neighbour predicts, by more than a
//!    relative depth jump: flat floors at grazing angles give no edge), ridge or valley
//!    (the normals of two neighbours differ by more than an angle; convex when
//!    `(n_b - n_a) . (p_b - p_a) > 0`).
//! 2. **horizontal distance**: per class, the distance to the nearest flagged pixel in
//!    the row (up to the widest line's half-width).
//! 3. **lines**: per class, the Euclidean distance to the nearest flagged pixel (the
//!    separable exact distance transform, brute force within the radius) turned into
//!    anti-aliased coverage of a line of the class's width, alpha-blended onto the
//!    main texture.

use bevy::{
    asset::{embedded_asset, load_embedded_asset},
    core_pipeline::{
        FullscreenShader,
        prepass::{DepthPrepass, NormalPrepass},
        schedule::{Core3d, Core3dSystems},
        tonemapping::tonemapping,
    },
    prelude::*,
    render::{
        Render, RenderApp, RenderStartup, RenderSystems,
        camera::ExtractedCamera,
        diagnostic::RecordDiagnostics,
        render_resource::*,
        renderer::{RenderContext, RenderDevice, ViewQuery},
        texture::{CachedTexture, TextureCache},
        view::{ViewTarget, ViewUniformOffset},
    },
};

use crate::view::{
    ExtractedNpr, NprViewBindGroup, NprViewLayouts, draw_fullscreen, draw_over_view,
    fullscreen_pipeline, render_target_texture, texture_bind_group,
};

/// Outlines on silhouettes, ridges (convex creases) and valleys (concave creases),
/// each styled on its own. A camera component; `Default` draws black lines.
///
/// Requires [`DepthPrepass`] and [`NormalPrepass`] (added automatically); MSAA is
/// switched off on the camera (with one warning), as for
/// [`Ssao`](crate::ssao::Ssao).
///
/// # Cost
/// Three fullscreen passes: edge detection (9 depth and 5 normal reads per pixel), then
/// a separable distance search of `2 * ceil(widest / 2) + 1` reads per pixel in each
/// direction. Textures at the viewport's size: one `Rgba8Unorm` and one `Rgba16Float`.
/// Cameras without this component pay nothing.
#[derive(Component, Reflect, Clone, Copy, Debug, Default, PartialEq)]
#[reflect(Component, Default, Debug, Clone, PartialEq)]
#[require(DepthPrepass, NormalPrepass)]
pub struct Outlines {
    /// Lines where a surface ends in front of something farther (or the sky).
    pub silhouette: SilhouetteStyle,
    /// Lines on convex creases: the surface bends away from the viewer.
    pub ridge: CreaseStyle,
    /// Lines on concave creases: the surface bends toward the viewer.
    pub valley: CreaseStyle,
}

/// How silhouette lines are found and drawn.
#[derive(Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Default, Debug, Clone, PartialEq)]
pub struct SilhouetteStyle {
    /// Draw these lines at all.
    pub enabled: bool,
    /// Line colour; its alpha is the line's opacity.
    pub color: Color,
    /// Line width in logical pixels (multiplied by the target's scale factor), `0..=64`.
    pub width: f32,
    /// Smallest depth jump that makes a silhouette, relative to the pixel's depth
    /// (0.05 = 5 %). Relative, so it means the same near and far and at any scale.
    pub depth_threshold: f32,
}

impl Default for SilhouetteStyle {
    fn default() -> Self {
        Self {
            enabled: true,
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
    /// Draw these lines at all.
    pub enabled: bool,
    /// Line colour; its alpha is the line's opacity.
    pub color: Color,
    /// Line width in logical pixels (multiplied by the target's scale factor), `0..=64`.
    pub width: f32,
    /// Smallest angle between the normals on the two sides of a crease, in degrees,
    /// `0..=180`.
    pub angle_degrees: f32,
}

impl Default for CreaseStyle {
    fn default() -> Self {
        Self {
            enabled: true,
            color: Color::BLACK,
            width: 1.5,
            angle_degrees: 35.0,
        }
    }
}

impl Outlines {
    /// Widest supported line, in physical pixels.
    pub const MAX_WIDTH: f32 = 64.0;
    /// Largest supported silhouette depth threshold (a 1000 % jump).
    pub const MAX_DEPTH_THRESHOLD: f32 = 10.0;

    /// These settings within their valid ranges, and the names of fields that changed.
    pub fn sanitized(&self) -> (Self, Vec<&'static str>) {
        let mut out = *self;
        let mut fixed = Vec::new();
        let mut clamp = |value: &mut f32, max: f32, name: &'static str| {
            let clamped = if value.is_finite() {
                value.clamp(0.0, max)
            } else {
                0.0
            };
            if clamped != *value {
                fixed.push(name);
                *value = clamped;
            }
        };
        clamp(
            &mut out.silhouette.width,
            Self::MAX_WIDTH,
            "silhouette.width",
        );
        clamp(
            &mut out.silhouette.depth_threshold,
            Self::MAX_DEPTH_THRESHOLD,
            "silhouette.depth_threshold",
        );
        clamp(&mut out.ridge.width, Self::MAX_WIDTH, "ridge.width");
        clamp(&mut out.ridge.angle_degrees, 180.0, "ridge.angle_degrees");
        clamp(&mut out.valley.width, Self::MAX_WIDTH, "valley.width");
        clamp(&mut out.valley.angle_degrees, 180.0, "valley.angle_degrees");
        (out, fixed)
    }
}

/// The outline part of the per-view uniform.
pub(crate) struct OutlineUniform {
    /// Linear RGBA of silhouette, ridge, valley.
    pub colors: [Vec4; 3],
    /// Physical widths (0 = off) and, in `w`, the distance search radius.
    pub widths: Vec4,
    /// Silhouette relative jump; ridge and valley cosines.
    pub thresholds: Vec4,
}

impl OutlineUniform {
    pub fn new(outlines: Option<&Outlines>, scale_factor: f32) -> Self {
        let Some(o) = outlines else {
            return Self {
                colors: [Vec4::ZERO; 3],
                widths: Vec4::ZERO,
                thresholds: Vec4::new(1.0, -1.0, -1.0, 0.0),
            };
        };
        let scale = if scale_factor.is_finite() && scale_factor > 0.0 {
            scale_factor
        } else {
            1.0
        };
        let width = |enabled: bool, width: f32| {
            if enabled {
                (width * scale).min(Outlines::MAX_WIDTH)
            } else {
                0.0
            }
        };
        let widths = Vec3::new(
            width(o.silhouette.enabled, o.silhouette.width),
            width(o.ridge.enabled, o.ridge.width),
            width(o.valley.enabled, o.valley.width),
        );
        let linear = |c: Color| Vec4::from_array(c.to_linear().to_f32_array());
        Self {
            colors: [
                linear(o.silhouette.color),
                linear(o.ridge.color),
                linear(o.valley.color),
            ],
            widths: widths.extend((widths.max_element() * 0.5).ceil()),
            thresholds: Vec4::new(
                o.silhouette.depth_threshold,
                o.ridge.angle_degrees.to_radians().cos(),
                o.valley.angle_degrees.to_radians().cos(),
                0.0,
            ),
        }
    }
}

/// Edge flags (silhouette, ridge, valley): 8 bits are plenty for 0 or 1.
const EDGES_FORMAT: TextureFormat = TextureFormat::Rgba8Unorm;
/// Per-class horizontal distances in pixels, up to 33: exact in 16-bit floats.
const DISTANCE_FORMAT: TextureFormat = TextureFormat::Rgba16Float;

pub(crate) struct OutlinePlugin;

impl Plugin for OutlinePlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "outline.wgsl");
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .init_resource::<SpecializedRenderPipelines<OutlinePipelines>>()
            .add_systems(
                RenderStartup,
                init_outline_pipelines.after(crate::view::init_layouts),
            )
            .add_systems(
                Render,
                (
                    prepare_outline_pipelines.in_set(RenderSystems::Prepare),
                    prepare_outline_textures.in_set(RenderSystems::PrepareResources),
                    prepare_outline_bind_groups.in_set(RenderSystems::PrepareBindGroups),
                ),
            )
            .add_systems(
                Core3d,
                outline_node
                    .after(Core3dSystems::MainPass)
                    .before(tonemapping),
            );
    }
}

#[derive(Resource)]
pub(crate) struct OutlinePipelines {
    layouts: NprViewLayouts,
    shader: Handle<Shader>,
    fullscreen: FullscreenShader,
    edges: CachedRenderPipelineId,
    horizontal: CachedRenderPipelineId,
}

fn init_outline_pipelines(
    mut commands: Commands,
    layouts: Res<NprViewLayouts>,
    fullscreen: Res<FullscreenShader>,
    asset_server: Res<AssetServer>,
    pipeline_cache: Res<PipelineCache>,
) {
    let shader = load_embedded_asset!(asset_server.as_ref(), "outline.wgsl");
    let pass = |label, entry: &'static str, groups: usize, format| {
        let mut descriptor = fullscreen_pipeline(
            label,
            std::iter::once(layouts.view.clone())
                .chain(std::iter::repeat_n(layouts.texture.clone(), groups))
                .collect(),
            &fullscreen,
            shader.clone(),
            vec![],
            ColorTargetState::from(format),
        );
        descriptor.fragment.as_mut().unwrap().entry_point = Some(entry.into());
        pipeline_cache.queue_render_pipeline(descriptor)
    };
    commands.insert_resource(OutlinePipelines {
        edges: pass(
            "npr_outline_edges_pipeline",
            "detect_edges",
            0,
            EDGES_FORMAT,
        ),
        horizontal: pass(
            "npr_outline_distance_pipeline",
            "horizontal_distance",
            1,
            DISTANCE_FORMAT,
        ),
        layouts: layouts.clone(),
        shader,
        fullscreen: fullscreen.clone(),
    });
}

/// The line pass draws onto the main texture, whose format varies (HDR or not).
impl SpecializedRenderPipeline for OutlinePipelines {
    type Key = TextureFormat;

    fn specialize(&self, format: TextureFormat) -> RenderPipelineDescriptor {
        let mut descriptor = fullscreen_pipeline(
            "npr_outline_lines_pipeline",
            vec![self.layouts.view.clone(), self.layouts.texture.clone()],
            &self.fullscreen,
            self.shader.clone(),
            vec![],
            ColorTargetState {
                format,
                blend: Some(BlendState::PREMULTIPLIED_ALPHA_BLENDING),
                write_mask: ColorWrites::ALL,
            },
        );
        descriptor.fragment.as_mut().unwrap().entry_point = Some("draw_lines".into());
        descriptor
    }
}

#[derive(Component)]
pub(crate) struct OutlineLinesPipelineId(CachedRenderPipelineId);

fn prepare_outline_pipelines(
    mut commands: Commands,
    pipeline_cache: Res<PipelineCache>,
    mut pipelines: ResMut<SpecializedRenderPipelines<OutlinePipelines>>,
    pipeline: Res<OutlinePipelines>,
    views: Query<(Entity, &ExtractedNpr, &ViewTarget)>,
) {
    for (entity, npr, target) in &views {
        if npr.outlines.is_some() {
            let id = pipelines.specialize(&pipeline_cache, &pipeline, target.main_texture_format());
            commands.entity(entity).insert(OutlineLinesPipelineId(id));
        }
    }
}

/// The outline textures of one view with `Outlines`.
#[derive(Component)]
pub(crate) struct OutlineTextures {
    edges: CachedTexture,
    distance: CachedTexture,
}

fn prepare_outline_textures(
    mut commands: Commands,
    mut texture_cache: ResMut<TextureCache>,
    render_device: Res<RenderDevice>,
    views: Query<(Entity, &ExtractedCamera, &ExtractedNpr)>,
) {
    for (entity, camera, npr) in &views {
        let (Some(size), Some(_)) = (camera.physical_viewport_size, npr.outlines) else {
            continue;
        };
        let mut texture = |label, format| {
            render_target_texture(&mut texture_cache, &render_device, label, size, format)
        };
        commands.entity(entity).insert(OutlineTextures {
            edges: texture("npr_outline_edges", EDGES_FORMAT),
            distance: texture("npr_outline_distance", DISTANCE_FORMAT),
        });
    }
}

/// Groups binding the edge flags and the horizontal distances as pass inputs.
#[derive(Component)]
pub(crate) struct OutlineBindGroups {
    pub edges: BindGroup,
    pub distance: BindGroup,
}

fn prepare_outline_bind_groups(
    mut commands: Commands,
    render_device: Res<RenderDevice>,
    pipeline_cache: Res<PipelineCache>,
    layouts: Res<NprViewLayouts>,
    views: Query<(Entity, &OutlineTextures)>,
) {
    for (entity, textures) in &views {
        let single = |label, texture| {
            texture_bind_group(&render_device, &pipeline_cache, &layouts, label, texture)
        };
        commands.entity(entity).insert(OutlineBindGroups {
            edges: single("npr_outline_edges_bind_group", &textures.edges),
            distance: single("npr_outline_distance_bind_group", &textures.distance),
        });
    }
}

fn outline_node(
    view: ViewQuery<(
        &ExtractedCamera,
        &ViewTarget,
        &OutlineTextures,
        &OutlineBindGroups,
        &OutlineLinesPipelineId,
        &NprViewBindGroup,
        &ViewUniformOffset,
    )>,
    pipelines: Res<OutlinePipelines>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (camera, target, textures, bind_groups, lines_id, view_group, view_offset) =
        view.into_inner();
    let (Some(edges), Some(horizontal), Some(lines)) = (
        pipeline_cache.get_render_pipeline(pipelines.edges),
        pipeline_cache.get_render_pipeline(pipelines.horizontal),
        pipeline_cache.get_render_pipeline(lines_id.0),
    ) else {
        return;
    };
    let view_group = (&view_group.0, &[view_offset.offset][..]);
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let span = diagnostics.time_span(ctx.command_encoder(), "npr/outline");
    draw_fullscreen(
        ctx.command_encoder(),
        "npr_outline_edges",
        &textures.edges.default_view,
        edges,
        &[view_group],
    );
    draw_fullscreen(
        ctx.command_encoder(),
        "npr_outline_distance",
        &textures.distance.default_view,
        horizontal,
        &[view_group, (&bind_groups.edges, &[])],
    );
    draw_over_view(
        &mut ctx,
        "npr_outline_lines",
        target.get_color_attachment(),
        camera.viewport.as_ref(),
        lines,
        &[view_group, (&bind_groups.distance, &[])],
    );
    span.end(ctx.command_encoder());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sanitize_clamps_every_field() {
        let wild = Outlines {
            silhouette: SilhouetteStyle {
                width: f32::NAN,
                depth_threshold: -1.0,
                ..default()
            },
            ridge: CreaseStyle {
                width: 1000.0,
                angle_degrees: 400.0,
                ..default()
            },
            valley: CreaseStyle {
                width: -3.0,
                angle_degrees: f32::INFINITY,
                ..default()
            },
        };
        let (fixed, fields) = wild.sanitized();
        assert_eq!(fields.len(), 6);
        assert_eq!(fixed.silhouette.width, 0.0);
        assert_eq!(fixed.ridge.width, Outlines::MAX_WIDTH);
        assert_eq!(fixed.ridge.angle_degrees, 180.0);
        assert_eq!(fixed.valley.angle_degrees, 0.0);
        assert_eq!(Outlines::default().sanitized().1, Vec::<&str>::new());
    }

    #[test]
    fn uniform_scales_widths_and_turns_angles_into_cosines() {
        let outlines = Outlines {
            valley: CreaseStyle {
                enabled: false,
                ..default()
            },
            ..default()
        };
        let u = OutlineUniform::new(Some(&outlines), 2.0);
        assert_eq!(u.widths.x, 4.0);
        assert_eq!(u.widths.y, 3.0);
        assert_eq!(u.widths.z, 0.0, "disabled valleys have no width");
        assert_eq!(u.widths.w, 2.0, "search radius = ceil(widest / 2)");
        assert!((u.thresholds.y - 35f32.to_radians().cos()).abs() < 1e-6);
        let none = OutlineUniform::new(None, 1.0);
        assert_eq!(none.widths, Vec4::ZERO);
    }
}
