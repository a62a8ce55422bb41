//! The paper's stage 1: normals and depth as textures. Bevy's `DepthPrepass` and
//! `NormalPrepass` render them; this node gathers them at the AO resolution into one
//! `Rgba32Float` texture (world normal, linear view depth) that the later stages read
//! with one fetch per tap.
//!
//! The math has CPU twins here, tested at the extremes: [`linear_depth`] and
//! [`view_position`] are what `common.wgsl` computes on the GPU.

use bevy::{
    asset::{embedded_asset, load_embedded_asset},
    core_pipeline::{
        FullscreenShader,
        schedule::{Core3d, Core3dSystems},
    },
    prelude::*,
    render::{
        RenderApp, RenderStartup,
        diagnostic::RecordDiagnostics,
        render_resource::*,
        renderer::{RenderContext, ViewQuery},
        view::ViewUniformOffset,
    },
};

use crate::view::{
    AoTextures, GBUFFER_FORMAT, NprViewBindGroup, NprViewLayouts, draw_fullscreen,
    fullscreen_pipeline,
};

/// Linear depth the G-buffer stores for pixels that hit nothing (the sky).
pub const SKY_DEPTH: f32 = 3.0e38;

/// Distance in front of the camera (`-z` in view space) of a device depth, for any
/// projection Bevy builds: reversed-Z infinite perspective (`near / depth`) or
/// orthographic (linear). Device depth 0 is the sky and gives [`SKY_DEPTH`]; the result
/// is never infinite or NaN for finite input.
pub fn linear_depth(device_depth: f32, clip_from_view: Mat4) -> f32 {
    let p = clip_from_view;
    let denominator = device_depth * p.z_axis.w - p.z_axis.z;
    if device_depth.is_nan() || device_depth <= 0.0 || denominator.abs() < 1e-30 {
        return SKY_DEPTH;
    }
    let z = (p.w_axis.z - device_depth * p.w_axis.w) / denominator;
    (-z).min(SKY_DEPTH)
}

/// View-space position of the point at normalised device coordinates `ndc` whose
/// linear depth is `linear_depth` (inverts `clip_from_view` without a matrix inverse).
pub fn view_position(ndc: Vec2, linear_depth: f32, clip_from_view: Mat4) -> Vec3 {
    let p = clip_from_view;
    let z = -linear_depth;
    let w = p.z_axis.w * z + p.w_axis.w;
    let x = (ndc.x * w - p.z_axis.x * z - p.w_axis.x) / p.x_axis.x;
    let y = (ndc.y * w - p.z_axis.y * z - p.w_axis.y) / p.y_axis.y;
    Vec3::new(x, y, z)
}

pub(crate) struct GBufferPlugin;

impl Plugin for GBufferPlugin {
    fn build(&self, app: &mut App) {
        bevy::shader::load_shader_library!(app, "common.wgsl");
        embedded_asset!(app, "gbuffer.wgsl");
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .add_systems(
                RenderStartup,
                init_gbuffer_pipeline.after(crate::view::init_layouts),
            )
            .add_systems(
                Core3d,
                gbuffer_node
                    .after(Core3dSystems::Prepass)
                    .before(Core3dSystems::MainPass),
            );
    }
}

#[derive(Resource)]
pub(crate) struct GBufferPipeline(CachedRenderPipelineId);

fn init_gbuffer_pipeline(
    mut commands: Commands,
    layouts: Res<NprViewLayouts>,
    fullscreen: Res<FullscreenShader>,
    asset_server: Res<AssetServer>,
    pipeline_cache: Res<PipelineCache>,
) {
    let descriptor = fullscreen_pipeline(
        "npr_gbuffer_pipeline",
        vec![layouts.view.clone()],
        &fullscreen,
        load_embedded_asset!(asset_server.as_ref(), "gbuffer.wgsl"),
        vec![],
        ColorTargetState::from(GBUFFER_FORMAT),
    );
    commands.insert_resource(GBufferPipeline(
        pipeline_cache.queue_render_pipeline(descriptor),
    ));
}

pub(crate) fn gbuffer_node(
    view: ViewQuery<(&AoTextures, &NprViewBindGroup, &ViewUniformOffset)>,
    pipeline: Res<GBufferPipeline>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (textures, view_group, view_offset) = view.into_inner();
    let Some(pipeline) = pipeline_cache.get_render_pipeline(pipeline.0) else {
        return;
    };
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let span = diagnostics.time_span(ctx.command_encoder(), "npr/gbuffer");
    draw_fullscreen(
        ctx.command_encoder(),
        "npr_gbuffer",
        &textures.gbuffer.default_view,
        pipeline,
        &[(&view_group.0, &[view_offset.offset][..])],
    );
    span.end(ctx.command_encoder());
}

#[cfg(test)]
mod tests {
    use super::*;

    fn perspective(near: f32) -> Mat4 {
        Mat4::perspective_infinite_reverse_rh(45f32.to_radians(), 1.5, near)
    }

    #[test]
    fn perspective_depth_inverts_projection_at_extreme_near_planes() {
        for near in [1e-4, 1e-2, 1.0, 10.0] {
            for distance in [near, near * 1.5, 1.0, 100.0, 1e4, 1e6] {
                if distance < near {
                    continue;
                }
                let clip = perspective(near) * Vec4::new(0.3, -0.2, -distance, 1.0);
                let device = clip.z / clip.w;
                let d = linear_depth(device, perspective(near));
                assert!(d.is_finite());
                assert!(
                    (d - distance).abs() <= distance * 1e-4,
                    "near {near}: {distance} came back as {d}"
                );
            }
        }
    }

    #[test]
    fn sky_and_garbage_depths_never_divide_by_zero() {
        let p = perspective(0.1);
        assert_eq!(linear_depth(0.0, p), SKY_DEPTH);
        assert_eq!(linear_depth(-1.0, p), SKY_DEPTH);
        assert_eq!(linear_depth(f32::NAN, p), SKY_DEPTH);
        // The smallest positive depth is a surface extremely far away, still finite.
        let far = linear_depth(f32::from_bits(1), p);
        assert!(far.is_finite() && far > 1e30);
    }

    #[test]
    fn orthographic_depth_is_linear() {
        let p = Mat4::orthographic_rh(-5.0, 5.0, -3.0, 3.0, 0.0, 1000.0);
        // Bevy's orthographic projection is reversed: near -> 1, far -> 0.
        let p = Mat4::from_cols(
            p.x_axis,
            p.y_axis,
            Vec4::new(0.0, 0.0, 1.0 / 1000.0, 0.0),
            Vec4::new(p.w_axis.x, p.w_axis.y, 1.0, 1.0),
        );
        for distance in [0.0f32, 0.5, 250.0, 999.0] {
            let clip = p * Vec4::new(1.0, 2.0, -distance, 1.0);
            let d = linear_depth(clip.z / clip.w, p);
            assert!((d - distance).abs() < 1e-3, "{distance} -> {d}");
        }
    }

    #[test]
    fn view_position_inverts_projection() {
        let bevy_ortho = {
            let mut ortho = bevy::camera::OrthographicProjection::default_3d();
            use bevy::camera::CameraProjection;
            ortho.update(640.0, 480.0);
            ortho.get_clip_from_view()
        };
        for p in [perspective(1e-4), perspective(10.0), bevy_ortho] {
            for point in [Vec3::new(0.5, -0.25, -20.0), Vec3::new(-3.0, 1.0, -10.5)] {
                let clip = p * point.extend(1.0);
                let ndc = clip.truncate() / clip.w;
                let d = linear_depth(ndc.z, p);
                let back = view_position(ndc.truncate(), d, p);
                assert!(
                    (back - point).length() < 1e-3 * point.length(),
                    "{point} -> {back}"
                );
            }
        }
    }
}
