//! Mends for Bevy 0.19.1 bugs that a game using this plugin would otherwise pay for.
//! Each says what Bevy does wrong and when it can go.

use bevy::{
    pbr::BinUnpackingBindGroups,
    prelude::*,
    render::{Render, RenderApp, RenderSystems, view::ExtractedView},
};

pub(crate) struct BevyWorkaroundsPlugin;

impl Plugin for BevyWorkaroundsPlugin {
    fn build(&self, app: &mut App) {
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app.add_systems(
            Render,
            forget_bin_unpacking_of_gone_views.in_set(RenderSystems::Cleanup),
        );
    }
}

/// Bevy 0.19.1's `prepare_preprocess_bind_groups` inserts every view's bin-unpacking
/// bind groups into `BinUnpackingBindGroups` each frame, and nothing ever removes
/// those of a view that is gone (Bevy prunes its `BinUnpackingBuffers` and work-item
/// buffers, but not these). Each despawned camera, and each despawned shadowed light's
/// shadow views, leaves its bind groups behind, and with them the GPU buffers they
/// bind: the lifecycle test's loop grew by 4 bind groups a camera, and 8 more a
/// shadowed point light (78-81 KB of resident memory a cycle, plain Bevy cameras as
/// well as ours). A view that draws again gets
/// its entries back the next frame, before anything reads them, so keeping only this
/// frame's views changes nothing that is drawn. Remove when Bevy prunes the map itself.
fn forget_bin_unpacking_of_gone_views(
    views: Query<&ExtractedView>,
    bind_groups: Option<ResMut<BinUnpackingBindGroups>>,
) {
    // Absent without GPU preprocessing (WebGL2).
    let Some(mut bind_groups) = bind_groups else {
        return;
    };
    let live: Vec<_> = views.iter().map(|view| view.retained_view_entity).collect();
    bind_groups.retain(|key, _| live.contains(&key.view));
}
