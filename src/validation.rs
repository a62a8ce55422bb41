//! Settings that are out of range are clamped where they are extracted and warned
//! about once, here, in the main world where the user wrote them. Nothing here knows
//! any stage: a stage's component implements [`Sanitize`] and registers
//! [`warn_invalid`] for itself.

use std::collections::HashMap;

use bevy::{ecs::entity::EntityHashSet, prelude::*, render::view::Msaa};

/// A component whose fields can be brought into their valid ranges.
pub trait Sanitize: Component + Sized {
    /// The value with every field in range, and the names of the fields that changed.
    fn sanitized(&self) -> (Self, Vec<&'static str>);
}

/// One warning per camera and field when `C` is added or changed out of range.
pub(crate) fn warn_invalid<C: Sanitize>(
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

/// The NPR stages read the single-sampled prepass, so, as Bevy does for deferred
/// rendering, MSAA is switched off (with one warning) on cameras with a stage's
/// component `C`.
pub(crate) fn disable_msaa<C: Component>(mut cameras: Query<(Entity, &mut Msaa), With<C>>) {
    for (entity, mut msaa) in &mut cameras {
        if *msaa != Msaa::Off {
            warn!(
                "camera {entity}: {} is incompatible with MSAA ({:?}); MSAA has been \
                 disabled on this camera (spawn it with Msaa::Off to silence this)",
                short_type_name::<C>(),
                *msaa
            );
            *msaa = Msaa::Off;
        }
    }
}

/// Whether extraction must skip a camera: one whose MSAA was turned back on after
/// [`disable_msaa`] ran would give our pipelines a multisampled target.
pub(crate) fn msaa_on(msaa: Option<&Msaa>) -> bool {
    msaa.is_some_and(|m| *m != Msaa::Off)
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
