//! What the NPR stages hold on the GPU, per camera: every texture a stage allocated for
//! a view, with its format and size, as the render world holds it. A game reads it from
//! [`NprMemory`] (main world, a frame late); `examples/memory.rs` prints the table in
//! the README.
//!
//! The stages report their own textures (`StageTextures` on the render-world component
//! that holds them), so what is reported is what was allocated, not a second account
//! of it. Bevy's prepass textures (depth, normals, motion vectors), which a camera with
//! `Ssao` or `Outlines` pulls in, are Bevy's and not counted.

use std::sync::{Arc, Mutex};

use bevy::{
    ecs::entity::EntityHashMap,
    prelude::*,
    render::{Render, RenderApp, RenderSystems, render_resource::Texture, sync_world::MainEntity},
};

/// One texture an NPR stage holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NprTexture {
    /// The texture's label (`npr_raw_ao`, `npr_outline_edges`, ...).
    pub label: &'static str,
    /// Its format.
    pub format: bevy::render::render_resource::TextureFormat,
    /// Its size in texels (of the first mip level).
    pub size: UVec2,
    /// Its mip levels.
    pub mip_levels: u32,
}

impl NprTexture {
    /// The texture as allocated.
    pub(crate) fn of(label: &'static str, texture: &Texture) -> Self {
        let size = texture.size();
        Self {
            label,
            format: texture.format(),
            size: UVec2::new(size.width, size.height),
            mip_levels: texture.mip_level_count(),
        }
    }

    /// Bytes of GPU memory its texels take (every mip level; the driver may pad).
    pub fn bytes(&self) -> u64 {
        let texel = u64::from(self.format.block_copy_size(None).unwrap_or(0));
        (0..self.mip_levels)
            .map(|level| {
                let size = (self.size >> level).max(UVec2::ONE);
                u64::from(size.x) * u64::from(size.y) * texel
            })
            .sum()
    }
}

/// The NPR textures of the last rendered frame: per camera, and those cameras share.
#[derive(Clone, Debug, Default)]
pub struct MemoryReport {
    /// Each camera's textures, by its (main-world) entity.
    pub cameras: EntityHashMap<Vec<NprTexture>>,
    /// Textures shared by every camera (the material AO texture).
    pub shared: Vec<NprTexture>,
}

impl MemoryReport {
    /// The bytes of `camera`'s textures (0 for a camera that has none).
    pub fn camera_bytes(&self, camera: Entity) -> u64 {
        self.cameras
            .get(&camera)
            .map_or(0, |textures| textures.iter().map(NprTexture::bytes).sum())
    }

    /// The bytes of the shared textures.
    pub fn shared_bytes(&self) -> u64 {
        self.shared.iter().map(NprTexture::bytes).sum()
    }
}

/// Main world: what the NPR stages held on the GPU in the last rendered frame. The
/// render world writes it after each frame's passes are prepared.
///
/// ```no_run
/// # use bevy::prelude::*;
/// # use bevy_npr_ssao::memory::NprMemory;
/// fn log_memory(memory: Res<NprMemory>, cameras: Query<Entity, With<Camera3d>>) {
///     let report = memory.report();
///     for camera in &cameras {
///         info!("camera {camera}: {} bytes of NPR textures", report.camera_bytes(camera));
///     }
/// }
/// ```
#[derive(Resource, Clone, Default)]
pub struct NprMemory(Arc<Mutex<MemoryReport>>);

impl NprMemory {
    /// A copy of the last frame's report.
    pub fn report(&self) -> MemoryReport {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }
}

/// A render-world component or resource that holds textures of a stage.
pub(crate) trait StageTextures {
    /// The textures it holds.
    fn textures(&self) -> Vec<NprTexture>;
}

/// A render-world resource that holds textures of a stage per camera.
pub(crate) trait CameraTextures {
    /// Each camera's (main-world entity's) textures.
    fn camera_textures(&self) -> Vec<(Entity, Vec<NprTexture>)>;
}

/// Render world: this frame's report, being collected.
#[derive(Resource, Default)]
struct FrameReport(MemoryReport);

/// Where the stages' textures are collected: once every stage has allocated this
/// frame's (`RenderSystems::PrepareBindGroups`).
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
struct CollectTextures;

pub(crate) struct MemoryPlugin;

impl Plugin for MemoryPlugin {
    fn build(&self, app: &mut App) {
        let memory = NprMemory::default();
        app.insert_resource(memory.clone());
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .insert_resource(memory)
            .init_resource::<FrameReport>()
            .configure_sets(
                Render,
                CollectTextures.in_set(RenderSystems::PrepareBindGroups),
            )
            .add_systems(
                Render,
                publish
                    .after(CollectTextures)
                    .in_set(RenderSystems::PrepareBindGroups),
            );
    }
}

/// Reports the textures a view's component `C` holds.
pub(crate) fn report_view_textures<C: Component + StageTextures>(app: &mut App) {
    if let Some(render_app) = app.get_sub_app_mut(RenderApp) {
        render_app.add_systems(Render, collect_view::<C>.in_set(CollectTextures));
    }
}

/// Reports the textures a render-world resource `R` holds for every camera.
pub(crate) fn report_shared_textures<R: Resource + StageTextures>(app: &mut App) {
    if let Some(render_app) = app.get_sub_app_mut(RenderApp) {
        render_app.add_systems(Render, collect_shared::<R>.in_set(CollectTextures));
    }
}

/// Reports the textures a render-world resource `R` holds per camera.
pub(crate) fn report_camera_textures<R: Resource + CameraTextures>(app: &mut App) {
    if let Some(render_app) = app.get_sub_app_mut(RenderApp) {
        render_app.add_systems(Render, collect_cameras::<R>.in_set(CollectTextures));
    }
}

fn collect_cameras<R: Resource + CameraTextures>(
    resource: Option<Res<R>>,
    mut report: ResMut<FrameReport>,
) {
    for (camera, textures) in resource.iter().flat_map(|r| r.camera_textures()) {
        report.0.cameras.entry(camera).or_default().extend(textures);
    }
}

fn collect_view<C: Component + StageTextures>(
    views: Query<(&MainEntity, &C)>,
    mut report: ResMut<FrameReport>,
) {
    for (camera, component) in &views {
        let textures = component.textures();
        if !textures.is_empty() {
            report
                .0
                .cameras
                .entry(camera.id())
                .or_default()
                .extend(textures);
        }
    }
}

fn collect_shared<R: Resource + StageTextures>(
    resource: Option<Res<R>>,
    mut report: ResMut<FrameReport>,
) {
    if let Some(resource) = resource {
        report.0.shared.extend(resource.textures());
    }
}

/// Hands this frame's report to the main world and starts the next.
fn publish(mut report: ResMut<FrameReport>, memory: Res<NprMemory>) {
    let mut textures = std::mem::take(&mut report.0);
    for list in textures.cameras.values_mut() {
        list.sort_by_key(|texture| texture.label);
    }
    *memory.0.lock().unwrap_or_else(|e| e.into_inner()) = textures;
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy::render::render_resource::TextureFormat;

    #[test]
    fn bytes_count_every_mip_level() {
        let texture = |format, mip_levels| NprTexture {
            label: "t",
            format,
            size: UVec2::new(8, 4),
            mip_levels,
        };
        assert_eq!(texture(TextureFormat::Rg32Uint, 1).bytes(), 8 * 4 * 8);
        assert_eq!(texture(TextureFormat::R8Unorm, 1).bytes(), 32);
        assert_eq!(texture(TextureFormat::Depth32Float, 1).bytes(), 32 * 4);
        // 8x4, 4x2, 2x1, 1x1 (never 0).
        assert_eq!(
            texture(TextureFormat::R16Float, 4).bytes(),
            2 * (32 + 8 + 2 + 1)
        );
    }
}
