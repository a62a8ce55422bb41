//! What the outline stage shows in the debug view (`NprDebugView::Edges`, drawn by
//! `debug.wgsl`): the edge flags before widening.

use bevy::{
    asset::{embedded_asset, load_embedded_asset},
    core_pipeline::prepass::ViewPrepassTextures,
    prelude::*,
    render::{Render, RenderApp, RenderSystems, view::Msaa},
};

use super::lines::{OutlineBindGroups, OutlineBindGroupsPrepared};
use super::settings::Outlines;
use crate::debug_view::{DebugSources, NprDebugView, TextureSources, serve_debug_views};

pub(crate) struct OutlineDebugPlugin;

impl Plugin for OutlineDebugPlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "debug.wgsl");
        serve_debug_views::<Outlines>(app, &[NprDebugView::Edges]);
        if let Some(render_app) = app.get_sub_app_mut(RenderApp) {
            render_app.add_systems(
                Render,
                edges_debug_source
                    .in_set(DebugSources)
                    .in_set(RenderSystems::PrepareBindGroups)
                    .after(OutlineBindGroupsPrepared),
            );
        }
    }
}

/// The edge flags of a view showing `Edges`: group 0 the plain view, then the flags.
fn edges_debug_source(
    mut commands: Commands,
    sources: TextureSources,
    views: Query<(
        Entity,
        &NprDebugView,
        &OutlineBindGroups,
        &ViewPrepassTextures,
        Option<&Msaa>,
    )>,
    asset_server: Res<AssetServer>,
) {
    for (entity, view, bind_groups, prepass, msaa) in &views {
        if *view != NprDebugView::Edges {
            continue;
        }
        let shader = load_embedded_asset!(asset_server.as_ref(), "debug.wgsl");
        let edges = bind_groups.edges.clone();
        if let Some(source) = sources.source(*view, shader, edges, prepass, msaa) {
            commands.entity(entity).insert(source);
        }
    }
}
