//! Settings that are out of range are clamped where they are extracted and warned
//! about once, here, in the main world where the user wrote them. Nothing here knows
//! any stage: a stage's component implements [`Sanitize`] and registers
//! [`warn_invalid`] for itself.

use std::collections::HashMap;

use bevy::{ecs::entity::EntityHashSet, prelude::*, render::view::Msaa};

/// Checks the app `NprPlugin` is being added to; `false` when this copy must do
/// nothing. Panics, naming the fix, where nothing sane can be done.
pub(crate) fn first_npr_plugin(app: &App) -> bool {
    if app.is_plugin_added::<crate::NprPlugin>() {
        warn!("NprPlugin was added twice; the second one is ignored");
        return false;
    }
    assert!(
        app.is_plugin_added::<bevy::asset::AssetPlugin>(),
        "NprPlugin needs Bevy's AssetPlugin and RenderPlugin: add NprPlugin after \
         DefaultPlugins, e.g. `app.add_plugins((DefaultPlugins, NprPlugin))`"
    );
    if app.get_sub_app(bevy::render::RenderApp).is_none() {
        warn!(
            "NprPlugin was added to an app without Bevy's RenderPlugin: nothing will be \
             rendered (add NprPlugin after DefaultPlugins)"
        );
    }
    true
}

/// A component whose fields can be brought into their valid ranges.
pub trait Sanitize: Component + Sized {
    /// The value with every field in range, and the names of the fields that changed.
    fn sanitized(&self) -> (Self, Vec<&'static str>);
}

/// One warning per camera and field when `C` is added or changed out of range.
fn warn_invalid<C: Sanitize>(
    components: Query<(Entity, &C), Changed<C>>,
    mut warned: Local<HashMap<&'static str, EntityHashSet>>,
) {
    for (entity, component) in &components {
        for field in component.sanitized().1 {
            if warned.entry(field).or_default().insert(entity) {
                warn!(
                    "camera {entity}: {}::{field} is out of range; clamped",
                    short_type_name::<C>()
                );
            }
        }
    }
}

/// Registers what a stage's component `C` needs checked in the main world: its
/// settings warned about once, and, where multisampled textures cannot be read, MSAA.
pub(crate) fn validate<C: Sanitize>(app: &mut App) {
    app.add_systems(PostUpdate, warn_invalid::<C>);
    // WebGL2 (GLSL ES 3.0) cannot read multisampled textures, which the stages read
    // Bevy's prepass from when MSAA is on. A wasm build may also run on WebGPU, which
    // could; the backend is not known here, so wasm builds play safe.
    if cfg!(target_arch = "wasm32") {
        app.add_systems(PostUpdate, disable_msaa::<C>);
    }
}

/// Where the prepass cannot be read multisampled, MSAA is switched off on cameras
/// with a stage's component `C`, with one warning.
fn disable_msaa<C: Component>(mut cameras: Query<(Entity, &mut Msaa), With<C>>) {
    for (entity, mut msaa) in &mut cameras {
        if *msaa != Msaa::Off {
            warn!(
                "camera {entity}: {} cannot read a multisampled prepass on WebGL2; MSAA \
                 ({:?}) has been disabled on this camera (spawn it with Msaa::Off to \
                 silence this)",
                short_type_name::<C>(),
                *msaa
            );
            *msaa = Msaa::Off;
        }
    }
}

/// `Ssao` for `bevy_npr_ssao::ao::Ssao`: the name users wrote.
pub(crate) fn short_type_name<T>() -> &'static str {
    let full = std::any::type_name::<T>();
    full.rsplit("::").next().unwrap_or(full)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_names() {
        assert_eq!(short_type_name::<Msaa>(), "Msaa");
    }
}
