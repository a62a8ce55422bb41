//! What every NPR stage reads of its camera: Bevy's view uniform and its depth and
//! normal prepass (group 0, bindings 0 to 2, of every NPR pass; a stage puts its own
//! settings at binding 3), and the math that turns prepass depth into distances.
//!
//! The math has CPU twins here, tested at the extremes on the CPU and, through the
//! debug view's float read-back, against the GPU: [`linear_depth`] and
//! [`view_position`] are what `prepass.wgsl` computes (the latter through
//! `position_in_view` in `surface.wgsl`). Public for those tests (an
//! integration test sees only public items) and for a game that turns a depth read
//! back from the GPU into a distance; the rest of the module is the crate's.

use bevy::{
    core_pipeline::prepass::ViewPrepassTextures,
    ecs::system::EntityCommands,
    prelude::*,
    render::{
        render_resource::{
            binding_types::{
                texture_2d, texture_2d_multisampled, texture_depth_2d,
                texture_depth_2d_multisampled, uniform_buffer,
            },
            encase::internal::WriteInto,
            *,
        },
        renderer::{RenderDevice, RenderQueue},
        view::{Msaa, ViewUniform, ViewUniforms},
    },
    shader::ShaderDefVal,
};

/// Linear depth the G-buffer stores for pixels that hit nothing (the sky). Finite, so
/// no stage ever computes `inf - inf`; every stage tests for it before doing
/// arithmetic with a depth. Reaches WGSL as the shader def `SKY_DEPTH_BITS`.
pub const SKY_DEPTH: f32 = 3.0e38;

/// Distance in front of the camera (`-z` in view space) of a device depth, for any
/// projection Bevy builds: reversed-Z infinite perspective (`near / depth`) or
/// orthographic (linear). Device depth 0 (the cleared far plane), negative depths and
/// NaN are the sky and give [`SKY_DEPTH`]; the result is never infinite or NaN for a
/// finite projection.
pub fn linear_depth(device_depth: f32, clip_from_view: Mat4) -> f32 {
    let p = clip_from_view;
    let denominator = device_depth * p.z_axis.w - p.z_axis.z;
    // The WGSL twin tests `!(d > 0)`, which is also true for NaN: the same test.
    if device_depth.is_nan()
        || device_depth <= 0.0
        || denominator.is_nan()
        || denominator.abs() < 1e-30
    {
        return SKY_DEPTH;
    }
    let z = (p.w_axis.z - device_depth * p.w_axis.w) / denominator;
    let depth = -z;
    if depth.is_nan() {
        SKY_DEPTH
    } else {
        depth.min(SKY_DEPTH)
    }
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

/// The view-space step from the point of pixel `pixel` (of a texture of `size` pixels
/// covering the viewport) at linear depth `depth` to the point of `pixel + axis` at
/// `other_depth`: the difference of two [`view_position`]s, rearranged so that the GPU
/// divides only uniforms (the outline pass's ridge-or-valley test takes it at every
/// crease pixel).
pub fn view_step(
    pixel: Vec2,
    axis: Vec2,
    size: Vec2,
    depth: f32,
    other_depth: f32,
    clip_from_view: Mat4,
) -> Vec3 {
    let p = clip_from_view;
    let ndc_per_pixel = Vec2::new(2.0, -2.0) / size;
    let ndc = (pixel + 0.5) * ndc_per_pixel + Vec2::new(-1.0, 1.0);
    let deeper = other_depth - depth;
    let other_w = p.w_axis.w - p.z_axis.w * other_depth;
    let scaled = (Vec2::new(p.z_axis.x, p.z_axis.y) - p.z_axis.w * ndc) * deeper
        + ndc_per_pixel * axis * other_w;
    (scaled * (1.0 / Vec2::new(p.x_axis.x, p.y_axis.y))).extend(-deeper)
}

/// The outline marks, `round(MARK_LEVELS * alpha)` of the normal prepass texture's
/// 2-bit alpha (`Rgb10a2Unorm`). `ToonMaterial` writes `MaterialOutline`'s
/// (`toon/settings.rs`); every shader reads them as the shader defs of the same names.
pub(crate) const MARK_LEVELS: u32 = 3;
/// A toon material's `MaterialOutline::Drawn`.
pub(crate) const MARK_DRAWN: u32 = 0;
/// `MaterialOutline::Accent`: lines in the camera's accent colour.
pub(crate) const MARK_ACCENT: u32 = 1;
/// `MaterialOutline::Hidden` (and an `EntityOutline::Hidden` mesh): no lines.
pub(crate) const MARK_HIDDEN: u32 = 2;
/// The outline mark of every material but `ToonMaterial`: Bevy's prepass writes alpha 1.
/// The AO composite tells toon pixels by any other mark; the outline stage reads it as
/// drawn.
pub(crate) const OTHER_MATERIALS_MARK: u32 = MARK_LEVELS;

/// How a view's prepass textures are bound, which every NPR pipeline is specialised
/// on: with MSAA on, Bevy's prepass is multisampled.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub(crate) struct PrepassKey {
    pub multisampled: bool,
}

impl PrepassKey {
    pub fn of(msaa: Option<&Msaa>) -> Self {
        Self {
            multisampled: msaa.is_some_and(|m| m.samples() > 1),
        }
    }

    /// Constants shared by Rust and every NPR shader, and how the prepass is bound.
    pub fn shader_defs(self) -> Vec<ShaderDefVal> {
        let mut defs = vec![
            sky_depth_def(),
            ShaderDefVal::UInt("OTHER_MATERIALS_MARK".into(), OTHER_MATERIALS_MARK),
            ShaderDefVal::UInt("MARK_LEVELS".into(), MARK_LEVELS),
            ShaderDefVal::UInt("MARK_ACCENT".into(), MARK_ACCENT),
            ShaderDefVal::UInt("MARK_HIDDEN".into(), MARK_HIDDEN),
        ];
        if self.multisampled {
            defs.push("MULTISAMPLED".into());
        }
        defs
    }
}

/// `SKY_DEPTH_BITS`: [`SKY_DEPTH`] for WGSL.
pub(crate) fn sky_depth_def() -> ShaderDefVal {
    ShaderDefVal::UInt("SKY_DEPTH_BITS".into(), SKY_DEPTH.to_bits())
}

pub(crate) struct PrepassPlugin;

impl Plugin for PrepassPlugin {
    fn build(&self, app: &mut App) {
        bevy::shader::load_shader_library!(app, "surface.wgsl");
        bevy::shader::load_shader_library!(app, "prepass.wgsl");
    }
}

/// The group-0 layout of a stage: Bevy's view uniform, the prepass depth and normals,
/// and, at binding 3, the stage's own settings uniform (`None` for passes that need
/// only the view).
pub(crate) fn view_layout(
    label: &'static str,
    settings: Option<BindGroupLayoutEntryBuilder>,
    key: PrepassKey,
) -> BindGroupLayoutDescriptor {
    let stages = ShaderStages::FRAGMENT;
    let normals = TextureSampleType::Float { filterable: false };
    let view = if key.multisampled {
        (
            uniform_buffer::<ViewUniform>(true),
            texture_depth_2d_multisampled(),
            texture_2d_multisampled(normals),
        )
    } else {
        (
            uniform_buffer::<ViewUniform>(true),
            texture_depth_2d(),
            texture_2d(normals),
        )
    };
    let entries = match settings {
        Some(settings) => {
            BindGroupLayoutEntries::sequential(stages, (view.0, view.1, view.2, settings)).to_vec()
        }
        None => BindGroupLayoutEntries::sequential(stages, view).to_vec(),
    };
    BindGroupLayoutDescriptor::new(label, &entries)
}

/// The `layout` bind group of one view, or `None` while the view uniform or the
/// prepass textures are not ready.
pub(crate) fn view_bind_group(
    label: &'static str,
    render_device: &RenderDevice,
    pipeline_cache: &PipelineCache,
    layout: &BindGroupLayoutDescriptor,
    view_uniforms: &ViewUniforms,
    prepass: &ViewPrepassTextures,
    settings: Option<BindingResource>,
) -> Option<BindGroup> {
    let view = view_uniforms.uniforms.binding()?;
    let depth = prepass.depth_view()?;
    let normals = prepass.normal_view()?;
    let layout = pipeline_cache.get_bind_group_layout(layout);
    Some(match settings {
        Some(settings) => render_device.create_bind_group(
            label,
            &layout,
            &BindGroupEntries::sequential((view, depth, normals, settings)),
        ),
        None => render_device.create_bind_group(
            label,
            &layout,
            &BindGroupEntries::sequential((view, depth, normals)),
        ),
    })
}

/// A stage's settings uniform on one view: binding 3 of the stage's group 0.
/// `pub` only because the stages' `SyncComponent::Target` names it; not API.
#[doc(hidden)]
#[derive(Component)]
pub struct StageUniform<T: ShaderType + WriteInto + Send + Sync + 'static>(UniformBuffer<T>);

impl<T: ShaderType + WriteInto + Send + Sync + 'static> StageUniform<T> {
    /// Writes this frame's `value` into the view's buffer, creating it on first use.
    pub(crate) fn write(
        existing: Option<Mut<Self>>,
        entity: &mut EntityCommands,
        label: &'static str,
        value: T,
        render_device: &RenderDevice,
        render_queue: &RenderQueue,
    ) {
        match existing {
            Some(mut uniform) => {
                uniform.0.set(value);
                uniform.0.write_buffer(render_device, render_queue);
            }
            None => {
                let mut buffer = UniformBuffer::from(value);
                buffer.set_label(Some(label));
                buffer.write_buffer(render_device, render_queue);
                entity.insert(Self(buffer));
            }
        }
    }

    /// The stage's group 0 of one view ([`view_layout`] with this uniform), or `None`
    /// while the buffer, the view uniform or the prepass textures are not ready.
    pub(crate) fn view_bind_group(
        &self,
        label: &'static str,
        render_device: &RenderDevice,
        pipeline_cache: &PipelineCache,
        layout: &BindGroupLayoutDescriptor,
        view_uniforms: &ViewUniforms,
        prepass: &ViewPrepassTextures,
    ) -> Option<BindGroup> {
        view_bind_group(
            label,
            render_device,
            pipeline_cache,
            layout,
            view_uniforms,
            prepass,
            Some(self.0.binding()?),
        )
    }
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
        assert_eq!(linear_depth(f32::NEG_INFINITY, p), SKY_DEPTH);
        // The smallest positive depth is a surface extremely far away, still finite.
        let far = linear_depth(f32::from_bits(1), p);
        assert!(far.is_finite() && far > 1e30);
        // A degenerate projection (all zero) never divides by zero.
        assert_eq!(linear_depth(0.5, Mat4::ZERO), SKY_DEPTH);
        assert_eq!(
            linear_depth(0.5, Mat4::from_cols_array(&[f32::NAN; 16])),
            SKY_DEPTH
        );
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
    fn view_step_is_the_difference_of_two_view_positions() {
        let size = Vec2::new(1024.0, 600.0);
        // Off-centre as under TAA's jitter and as a viewport of a split screen.
        let mut shifted = perspective(0.1);
        shifted.z_axis.x += 0.003;
        shifted.z_axis.y -= 0.2;
        let ortho = Mat4::orthographic_rh(-5.0, 4.0, -3.0, 3.5, 0.0, 1000.0);
        let ndc = |pixel: Vec2| {
            let uv = (pixel + 0.5) / size;
            Vec2::new(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0)
        };
        for p in [perspective(1e-4), perspective(10.0), shifted, ortho] {
            for (pixel, depth, other_depth) in [
                (Vec2::new(0.0, 0.0), 1.0, 1.0),
                (Vec2::new(511.0, 300.0), 20.0, 20.5),
                (Vec2::new(1023.0, 599.0), 500.0, 480.0),
                (Vec2::new(17.0, 433.0), 0.25, 3.0),
            ] {
                for axis in [Vec2::X, Vec2::Y, Vec2::new(1.0, -1.0)] {
                    let step = view_step(pixel, axis, size, depth, other_depth, p);
                    let expected = view_position(ndc(pixel + axis), other_depth, p)
                        - view_position(ndc(pixel), depth, p);
                    let scale = view_position(ndc(pixel), depth, p).length().max(1.0);
                    assert!(
                        (step - expected).length() <= 1e-5 * scale,
                        "{p} {pixel} {axis}: {step} vs {expected}"
                    );
                }
            }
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
