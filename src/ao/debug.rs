//! What the AO chain shows in the debug view (`NprDebugView::{Depth, Normals, RawAo,
//! BlurredAo}`, drawn by `debug.wgsl`), and the float precision a float target asks of
//! it so that the values read back are the passes' own, NaN included.

use bevy::{
    asset::{embedded_asset, load_embedded_asset},
    prelude::*,
    render::{Render, RenderApp, RenderSystems, view::ViewTarget},
    shader::ShaderDefVal,
};

use super::resources::{
    AoBindGroups, AoFloatPrecision, ao_shader_defs, ao_view_layout, gbuffer_layout,
};
use super::settings::{AoResolution, Ssao};
use crate::debug_view::{
    DebugSource, DebugSources, NprDebugView, is_float_target, serve_debug_views,
};
use crate::fullscreen::texture_layout;
use crate::prepass::PrepassKey;

/// The views the AO chain draws.
const AO_VIEWS: [NprDebugView; 4] = [
    NprDebugView::Depth,
    NprDebugView::Normals,
    NprDebugView::RawAo,
    NprDebugView::BlurredAo,
];

fn shows_ao(view: NprDebugView) -> bool {
    AO_VIEWS.contains(&view)
}

pub(crate) struct AoDebugPlugin;

impl Plugin for AoDebugPlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "debug.wgsl");
        serve_debug_views::<Ssao>(app, &AO_VIEWS);
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app.add_systems(
            Render,
            (
                ask_for_float_ao.in_set(RenderSystems::Queue),
                ao_debug_source
                    .in_set(DebugSources)
                    .in_set(RenderSystems::PrepareBindGroups)
                    .after(super::resources::AoBindGroupsPrepared),
            ),
        );
    }
}

/// An AO view on a float target asks the AO chain for float AO textures, so that the
/// values read back are the passes' own, NaN included.
fn ask_for_float_ao(
    mut commands: Commands,
    views: Query<(
        Entity,
        Option<&NprDebugView>,
        &ViewTarget,
        Has<AoFloatPrecision>,
    )>,
) {
    for (entity, view, target, asked) in &views {
        let wants = view.is_some_and(|view| shows_ao(*view))
            && target
                .out_texture_view_format()
                .is_some_and(is_float_target);
        match (wants, asked) {
            (true, false) => {
                commands.entity(entity).insert(AoFloatPrecision);
            }
            (false, true) => {
                commands.entity(entity).remove::<AoFloatPrecision>();
            }
            _ => {}
        }
    }
}

/// The G-buffer and AO textures of a view showing one of [`AO_VIEWS`]: group 0 the AO
/// view (with the AO uniform), the G-buffer, and the raw or the final AO.
fn ao_debug_source(
    mut commands: Commands,
    views: Query<(
        Entity,
        &NprDebugView,
        &Ssao,
        &AoBindGroups,
        Option<&bevy::render::view::Msaa>,
    )>,
    asset_server: Res<AssetServer>,
) {
    for (entity, view, ssao, bind_groups, msaa) in &views {
        let mut defs: Vec<ShaderDefVal> = match view {
            NprDebugView::Depth => vec!["DEPTH".into()],
            NprDebugView::Normals => vec!["NORMALS".into()],
            NprDebugView::BlurredAo => vec!["APPLIED_AO".into()],
            NprDebugView::RawAo => vec![],
            _ => continue,
        };
        // Upsampled as the composite does.
        if ssao.resolution == AoResolution::Half {
            defs.push("HALF_RESOLUTION".into());
        }
        defs.extend(ao_shader_defs());
        let ao = if *view == NprDebugView::RawAo {
            &bind_groups.raw_ao
        } else {
            &bind_groups.final_ao
        };
        commands.entity(entity).insert(DebugSource {
            view: *view,
            shader: load_embedded_asset!(asset_server.as_ref(), "debug.wgsl"),
            defs,
            layouts: vec![
                ao_view_layout(PrepassKey::of(msaa)),
                gbuffer_layout(),
                texture_layout(),
            ],
            groups: vec![
                bind_groups.view.clone(),
                bind_groups.gbuffer.clone(),
                ao.clone(),
            ],
        });
    }
}
