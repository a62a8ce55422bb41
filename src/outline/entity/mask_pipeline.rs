//! The mask's pipeline: Bevy's mesh pipeline specialised with `mask.wgsl` as its
//! fragment stage, writing each marked mesh's style slot into the mask.

use bevy::{
    asset::load_embedded_asset,
    mesh::MeshVertexBufferLayoutRef,
    pbr::{MeshPipeline, MeshPipelineKey},
    prelude::*,
    render::render_resource::{
        binding_types::{texture_depth_2d, texture_depth_2d_multisampled, uniform_buffer},
        *,
    },
};

/// The mask: one slot a pixel, as `slot / 255` (exact in 8 bits; WebGL2 renders into it
/// without extensions and an integer target could not be cleared there).
pub(super) const MASK_FORMAT: TextureFormat = TextureFormat::R8Unorm;
/// The mask's own depth buffer: the nearest marked surface wins.
pub(super) const MASK_DEPTH_FORMAT: TextureFormat = TextureFormat::Depth32Float;

/// Group 3 of the mask pipelines: the mesh's slot (a dynamic offset per slot) and the
/// view's depth, single- or multisampled.
pub(super) fn slot_layout(multisampled: bool) -> BindGroupLayoutDescriptor {
    let depth = if multisampled {
        texture_depth_2d_multisampled()
    } else {
        texture_depth_2d()
    };
    BindGroupLayoutDescriptor::new(
        "npr_entity_mask_slot_layout",
        &BindGroupLayoutEntries::sequential(
            ShaderStages::FRAGMENT,
            (uniform_buffer::<MaskSlotUniform>(true), depth),
        ),
    )
}

#[derive(Resource)]
pub(super) struct EntityMaskPipeline {
    mesh_pipeline: MeshPipeline,
    shader: Handle<Shader>,
}

pub(super) fn init_entity_mask_pipeline(
    mut commands: Commands,
    mesh_pipeline: Res<MeshPipeline>,
    asset_server: Res<AssetServer>,
) {
    commands.insert_resource(EntityMaskPipeline {
        mesh_pipeline: mesh_pipeline.clone(),
        shader: load_embedded_asset!(asset_server.as_ref(), "mask.wgsl"),
    });
}

/// What a mask pipeline is specialised on.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub(super) struct EntityMaskKey {
    /// The view's and mesh's key, as Bevy's main pass would draw the mesh: the mesh
    /// bind group `SetMeshBindGroup` binds must match it.
    pub mesh: MeshPipelineKey,
    pub x_ray: bool,
}

impl SpecializedMeshPipeline for EntityMaskPipeline {
    type Key = EntityMaskKey;

    fn specialize(
        &self,
        key: EntityMaskKey,
        layout: &MeshVertexBufferLayoutRef,
    ) -> Result<RenderPipelineDescriptor, SpecializedMeshPipelineError> {
        let mut descriptor = self.mesh_pipeline.specialize(key.mesh, layout)?;
        descriptor.label = Some("npr_entity_mask".into());
        let multisampled = key.mesh.msaa_samples() > 1;
        descriptor.layout.push(slot_layout(multisampled));
        // Our own single-sampled attachments, whatever the view's MSAA.
        descriptor.multisample = MultisampleState::default();
        let fragment = descriptor
            .fragment
            .as_mut()
            .expect("the mesh pipeline has a fragment stage");
        fragment.shader = self.shader.clone();
        fragment.entry_point = Some("fragment".into());
        if multisampled {
            fragment.shader_defs.push("SCENE_DEPTH_MULTISAMPLED".into());
        }
        if key.x_ray {
            fragment.shader_defs.push("X_RAY".into());
        }
        // Both sides: a double-sided mesh (leaf cards) seen from behind is the mesh too,
        // and a closed mesh's back faces lose to its front ones in the mask's depth.
        descriptor.primitive.cull_mode = None;
        fragment.targets = vec![Some(ColorTargetState {
            format: MASK_FORMAT,
            blend: None,
            write_mask: ColorWrites::ALL,
        })];
        descriptor.depth_stencil = Some(DepthStencilState {
            format: MASK_DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            // Reversed Z: nearer is greater.
            depth_compare: Some(CompareFunction::GreaterEqual),
            stencil: default(),
            bias: default(),
        });
        Ok(descriptor)
    }
}

/// A mesh's slot, as the mask stores it (in `x`; a whole vector, as WebGL2's uniform
/// blocks are laid out in 16-byte rows).
#[derive(ShaderType, Clone, Copy)]
pub(super) struct MaskSlotUniform {
    pub value: Vec4,
}
