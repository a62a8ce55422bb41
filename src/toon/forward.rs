//! Toon materials are drawn forward, whatever `DefaultOpaqueRendererMethod` says.
//!
//! Bevy's deferred lighting shades every deferred pixel with `StandardMaterial`'s PBR
//! in one fullscreen pass that knows nothing of a material's extension: a deferred
//! toon material would lose its bands, its shadow floor and its AO modes, silently.
//! The extension cannot choose its own render method (`ExtendedMaterial` asks its
//! base), so each toon material's `base.opaque_render_method` is set to `Forward` when
//! the app renders deferred. Forward and deferred materials mix in Bevy: the deferred
//! ones keep the G-buffer and what reads it (screen-space reflections), toon surfaces
//! are drawn in the forward opaque pass after the deferred lighting, and get no
//! screen-space reflections.

use bevy::{
    asset::AssetEventSystems, material::OpaqueRendererMethod, pbr::DefaultOpaqueRendererMethod,
    prelude::*, reflect::tuple_struct::TupleStruct,
};

use super::ToonMaterial;

pub(crate) struct ToonForwardPlugin;

/// Where toon materials are set forward (in `PostUpdate`, before the asset events).
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub(crate) struct ToonForwardSystems;

impl Plugin for ToonForwardPlugin {
    fn build(&self, app: &mut App) {
        // Before the asset events go out, so a material added this frame is extracted
        // forward on its first frame.
        app.add_systems(PostUpdate, draw_toon_forward.before(AssetEventSystems));
    }
}

/// Whether a toon material asking for `method` would be drawn deferred.
fn would_be_deferred(method: OpaqueRendererMethod, default: OpaqueRendererMethod) -> bool {
    match method {
        OpaqueRendererMethod::Forward => false,
        OpaqueRendererMethod::Deferred => true,
        OpaqueRendererMethod::Auto => default == OpaqueRendererMethod::Deferred,
    }
}

/// Sets `Forward` on every toon material that would be drawn deferred, with one
/// warning. Reads the materials only (no change event) while none would.
fn draw_toon_forward(
    default: Option<Res<DefaultOpaqueRendererMethod>>,
    mut materials: ResMut<Assets<ToonMaterial>>,
    mut warned: Local<bool>,
) {
    // The resource keeps its method private; reflection reads it.
    let default = default
        .and_then(|d| {
            d.field(0)?
                .try_downcast_ref::<OpaqueRendererMethod>()
                .copied()
        })
        .unwrap_or(OpaqueRendererMethod::Forward);
    let deferred: Vec<_> = materials
        .iter()
        .filter(|(_, m)| would_be_deferred(m.base.opaque_render_method, default))
        .map(|(id, _)| id)
        .collect();
    if deferred.is_empty() {
        return;
    }
    if !std::mem::replace(&mut *warned, true) {
        warn!(
            "ToonMaterial is drawn forward: Bevy's deferred lighting would shade it as \
             StandardMaterial (no bands). Deferred-only effects such as screen-space \
             reflections skip toon surfaces; other materials stay deferred. {} \
             material(s) had base.opaque_render_method {:?} under {:?} by default",
            deferred.len(),
            materials
                .get(deferred[0])
                .map(|m| m.base.opaque_render_method),
            default
        );
    }
    for id in deferred {
        if let Some(mut material) = materials.get_mut(id) {
            material.base.opaque_render_method = OpaqueRendererMethod::Forward;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_materials_that_would_be_deferred_change() {
        use OpaqueRendererMethod::*;
        assert!(!would_be_deferred(Auto, Forward));
        assert!(would_be_deferred(Auto, Deferred));
        assert!(would_be_deferred(Deferred, Forward));
        assert!(!would_be_deferred(Forward, Deferred));
    }
}
