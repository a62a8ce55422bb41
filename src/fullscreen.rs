//! Stage-agnostic helpers: every NPR stage is one or more fullscreen-triangle fragment
//! passes, so it runs where compute shaders and storage textures are missing (WebGL2,
//! small mobile GPUs). Nothing here knows any stage.

use bevy::{
    camera::Viewport,
    core_pipeline::FullscreenShader,
    image::ToExtents,
    prelude::*,
    render::{
        render_resource::{binding_types::texture_2d, *},
        renderer::{RenderContext, RenderDevice},
        texture::{CachedTexture, TextureCache},
    },
    shader::ShaderDefVal,
};

use crate::prepass::PrepassKey;

/// What every fullscreen pipeline of a stage shares: its fragment shader and Bevy's
/// fullscreen-triangle vertex shader. A stage's pipeline resource holds one and asks
/// it for descriptors, specialised with layouts and shader defs.
#[derive(Clone)]
pub(crate) struct FullscreenPass {
    pub shader: Handle<Shader>,
    pub fullscreen: FullscreenShader,
}

impl FullscreenPass {
    pub fn new(shader: Handle<Shader>, fullscreen: &FullscreenShader) -> Self {
        Self {
            shader,
            fullscreen: fullscreen.clone(),
        }
    }

    /// A pipeline of this pass writing `target`. `entry_point` `None` is `fragment`.
    /// The prepass key's defs (shared constants, how the prepass is bound) are added.
    pub fn descriptor(
        &self,
        label: &'static str,
        entry_point: Option<&'static str>,
        layout: Vec<BindGroupLayoutDescriptor>,
        key: PrepassKey,
        mut shader_defs: Vec<ShaderDefVal>,
        target: ColorTargetState,
    ) -> RenderPipelineDescriptor {
        shader_defs.extend(key.shader_defs());
        RenderPipelineDescriptor {
            label: Some(label.into()),
            layout,
            vertex: self.fullscreen.to_vertex_state(),
            fragment: Some(FragmentState {
                shader: self.shader.clone(),
                shader_defs,
                entry_point: entry_point.map(Into::into),
                targets: vec![Some(target)],
            }),
            ..default()
        }
    }
}

/// Declares a stage's pipeline resource made of one [`FullscreenPass`]: the newtype
/// and its `FromWorld`, which loads the embedded shader `$shader` (a path beside the
/// file that invokes this). Register it with `init_gpu_resource::<$name>()` on the
/// render app (made at render startup, again after a device loss).
macro_rules! fullscreen_pipeline {
    ($(#[$meta:meta])* $vis:vis $name:ident, $shader:literal) => {
        $(#[$meta])*
        #[derive(bevy::prelude::Resource)]
        $vis struct $name($crate::fullscreen::FullscreenPass);

        impl bevy::prelude::FromWorld for $name {
            fn from_world(world: &mut bevy::prelude::World) -> Self {
                let server = world.resource::<bevy::prelude::AssetServer>();
                let shader = bevy::asset::load_embedded_asset!(server, $shader);
                let fullscreen = world.resource::<bevy::core_pipeline::FullscreenShader>();
                Self($crate::fullscreen::FullscreenPass::new(shader, fullscreen))
            }
        }
    };
}
pub(crate) use fullscreen_pipeline;

/// The layout of a group holding one unfilterable texture: the output of an earlier
/// pass read by a later one with `textureLoad`.
pub(crate) fn texture_layout() -> BindGroupLayoutDescriptor {
    BindGroupLayoutDescriptor::new(
        "npr_texture_layout",
        &BindGroupLayoutEntries::single(
            ShaderStages::FRAGMENT,
            texture_2d(TextureSampleType::Float { filterable: false }),
        ),
    )
}

/// A bind group of [`texture_layout`].
pub(crate) fn texture_bind_group(
    render_device: &RenderDevice,
    pipeline_cache: &PipelineCache,
    label: &'static str,
    texture: &TextureView,
) -> BindGroup {
    render_device.create_bind_group(
        label,
        &pipeline_cache.get_bind_group_layout(&texture_layout()),
        &BindGroupEntries::single(texture),
    )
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

/// Bind groups of one draw, by group index, with their dynamic offsets.
pub(crate) type BindGroups<'a> = [(&'a BindGroup, &'a [u32])];

/// Draws one fullscreen triangle over the camera's viewport of a target that other
/// passes also draw (the main texture, the output texture), loaded or cleared as the
/// attachment says.
pub(crate) fn draw_over_view(
    ctx: &mut RenderContext,
    label: &'static str,
    attachment: RenderPassColorAttachment,
    viewport: Option<&Viewport>,
    pipeline: &RenderPipeline,
    bind_groups: &BindGroups,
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

/// An attachment of `view` cleared to white ("no occlusion" for every AO texture)
/// and stored.
pub(crate) fn cleared_to_white(view: &TextureView) -> RenderPassColorAttachment<'_> {
    RenderPassColorAttachment {
        view,
        depth_slice: None,
        resolve_target: None,
        ops: Operations {
            load: LoadOp::Clear(LinearRgba::WHITE.into()),
            store: StoreOp::Store,
        },
    }
}

/// Draws one fullscreen triangle into a texture of our own (cleared first; every
/// pixel is written).
pub(crate) fn draw_fullscreen(
    encoder: &mut CommandEncoder,
    label: &'static str,
    target: &TextureView,
    pipeline: &RenderPipeline,
    bind_groups: &BindGroups,
) {
    let mut pass = encoder.begin_render_pass(&RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(cleared_to_white(target))],
        ..default()
    });
    pass.set_pipeline(pipeline);
    for (index, (group, offsets)) in bind_groups.iter().enumerate() {
        pass.set_bind_group(index as u32, *group, offsets);
    }
    pass.draw(0..3, 0..1);
}
