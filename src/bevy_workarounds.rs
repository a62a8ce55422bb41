//! Mends for Bevy 0.19.1 bugs that a game using this plugin would otherwise pay for.
//! Each says what Bevy does wrong and when it can go; what each cost is measured in
//! CHANGELOG.md (Fixed) and the README ("Where it runs").

use bevy::{
    pbr::BinUnpackingBindGroups,
    platform::collections::HashSet,
    prelude::*,
    render::{Render, RenderApp, RenderSystems, view::ExtractedView},
};

/// Adds the mends to the render app (`NprPlugin` adds this).
pub(crate) struct BevyWorkaroundsPlugin;

impl Plugin for BevyWorkaroundsPlugin {
    fn build(&self, app: &mut App) {
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app.add_systems(
            Render,
            forget_bin_unpacking_of_undrawn_views.in_set(RenderSystems::Cleanup),
        );
    }
}

/// Bevy 0.19.1's `prepare_preprocess_bind_groups` inserts every view's bin-unpacking
/// bind groups into `BinUnpackingBindGroups` each frame, and nothing ever removes
/// those of a view that is gone (Bevy prunes its `BinUnpackingBuffers` and work-item
/// buffers the same way, but not these). Each despawned camera, and each despawned
/// shadowed light's shadow views, leaves its bind groups behind, and with them the GPU
/// buffers they bind. This keeps the entries of the views drawn this frame (those with
/// an `ExtractedView`; an inactive camera has none): a view that draws again gets its
/// entries back in `PrepareBindGroups`, before anything reads them, so nothing drawn
/// changes. Remove when Bevy prunes the map itself.
fn forget_bin_unpacking_of_undrawn_views(
    views: Query<&ExtractedView>,
    bind_groups: Option<ResMut<BinUnpackingBindGroups>>,
) {
    // Absent without GPU preprocessing (WebGL2).
    let Some(mut bind_groups) = bind_groups else {
        return;
    };
    let drawn: HashSet<_> = views.iter().map(|view| view.retained_view_entity).collect();
    bind_groups.retain(|key, _| drawn.contains(&key.view));
}
