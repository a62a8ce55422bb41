//! Settings that are out of range are clamped where they are extracted and warned
//! about once, here, in the main world where the user wrote them. Nothing here knows
//! any stage: a stage's component implements [`Sanitize`] and registers
//! `warn_invalid` for itself (through `validate`).

use std::marker::PhantomData;

use bevy::{
    ecs::entity::EntityHashSet, platform::collections::HashSet, prelude::*, render::view::Msaa,
};

/// Settings whose fields can be brought into their valid ranges. Public (not in the
/// prelude) so a game or an editor can show what a setting will be clamped to before
/// the plugin warns about it; the plugin applies it to every component itself. The
/// rule for every
/// float: a non-finite value (NaN, infinity) falls back to the field's default, a
/// finite one out of range clamps to the nearest bound; a colour with a non-finite
/// component falls back to its default, its channels are clamped to at least 0 (and at
/// most 1 where the field says so) and its alpha to `0..=1`.
pub trait Sanitize: Sized {
    /// The value with every field in range, and the names of the fields that changed.
    fn sanitized(&self) -> (Self, Vec<&'static str>);
}

/// The fields a [`Sanitize::sanitized`] changed, collected while it checks them.
#[derive(Default)]
pub(crate) struct Fixes(pub Vec<&'static str>);

impl Fixes {
    /// `value` in `lo..=hi`, by the rule of [`Sanitize`].
    pub fn float(&mut self, name: &'static str, value: &mut f32, lo: f32, hi: f32, default: f32) {
        let fixed = if value.is_finite() {
            value.clamp(lo, hi)
        } else {
            default
        };
        if fixed.to_bits() != value.to_bits() {
            *value = fixed;
            self.0.push(name);
        }
    }

    /// A count in `lo..=hi`.
    pub fn count(&mut self, name: &'static str, value: &mut u32, lo: u32, hi: u32) {
        if !(lo..=hi).contains(value) {
            *value = (*value).clamp(lo, hi);
            self.0.push(name);
        }
    }

    /// A colour by the rule of [`Sanitize`]; colour channels may exceed 1 (HDR).
    pub fn color(&mut self, name: &'static str, value: &mut Color, default: Color) {
        self.color_up_to(name, value, default, f32::MAX);
    }

    /// A colour by the rule of [`Sanitize`] whose channels stay within `0..=1`.
    pub fn unit_color(&mut self, name: &'static str, value: &mut Color, default: Color) {
        self.color_up_to(name, value, default, 1.0);
    }

    fn color_up_to(&mut self, name: &'static str, value: &mut Color, default: Color, hi: f32) {
        let linear = value.to_linear();
        let channels = linear.to_f32_array();
        let fixed = if channels.iter().all(|c| c.is_finite()) {
            let [r, g, b, a] = channels;
            LinearRgba::new(
                r.clamp(0.0, hi),
                g.clamp(0.0, hi),
                b.clamp(0.0, hi),
                a.clamp(0.0, 1.0),
            )
        } else {
            default.to_linear()
        };
        if fixed != linear {
            *value = fixed.into();
            self.0.push(name);
        }
    }
}

/// Entities already warned about (per subject: a field's name, or any tag), forgotten
/// when they lose the component the warning is about (or are despawned): the set does
/// not grow with every camera a game ever spawned, and a component removed and
/// inserted again is checked as new.
pub(crate) struct WarnedOnce<C: Component> {
    warned: HashSet<(Entity, &'static str)>,
    component: PhantomData<fn() -> C>,
}

impl<C: Component> Default for WarnedOnce<C> {
    fn default() -> Self {
        Self {
            warned: default(),
            component: PhantomData,
        }
    }
}

impl<C: Component> WarnedOnce<C> {
    /// Whether `entity` has not been warned about `subject` yet; it is from now on.
    pub(crate) fn first(&mut self, entity: Entity, subject: &'static str) -> bool {
        self.warned.insert((entity, subject))
    }

    /// Forgets the entities that lost `C` since the last call.
    pub(crate) fn forget(&mut self, removed: &mut RemovedComponents<C>) {
        let gone: EntityHashSet = removed.read().collect();
        if !gone.is_empty() {
            self.warned.retain(|(entity, _)| !gone.contains(entity));
        }
    }

    /// How many warnings are remembered.
    #[cfg(test)]
    fn len(&self) -> usize {
        self.warned.len()
    }
}

/// One warning per entity and field when `C` is added or changed out of range.
fn warn_invalid<C: Sanitize + Component>(
    components: Query<(Entity, &C), Changed<C>>,
    mut removed: RemovedComponents<C>,
    mut warned: Local<WarnedOnce<C>>,
) {
    warned.forget(&mut removed);
    for (entity, component) in &components {
        for field in component.sanitized().1 {
            if warned.first(entity, field) {
                warn!(
                    "entity {entity}: {}::{field} is out of range or not a number; clamped \
                     (see its documentation for the range)",
                    short_type_name::<C>()
                );
            }
        }
    }
}

/// Registers the warning for a component `C` that is not a camera stage's (a light's).
pub(crate) fn warn_when_invalid<C: Sanitize + Component>(app: &mut App) {
    app.add_systems(PostUpdate, warn_invalid::<C>);
}

/// Cameras already warned about their projection, by any stage: one warning each
/// while they are cameras.
#[derive(Resource, Default)]
struct WarnedProjections(WarnedOnce<Camera>);

/// A perspective near plane at or below zero: Bevy's reversed-Z depth is then 0
/// everywhere, which every stage reads as sky, so they silently do nothing.
type NewProjections<C> = (With<C>, Or<(Changed<Projection>, Added<C>)>);

fn warn_degenerate_projection<C: Component>(
    cameras: Query<(Entity, &Projection), NewProjections<C>>,
    mut warned: ResMut<WarnedProjections>,
) {
    for (entity, projection) in &cameras {
        let Projection::Perspective(perspective) = projection else {
            continue;
        };
        let degenerate = perspective.near.is_nan() || perspective.near <= 0.0;
        if degenerate && warned.0.first(entity, "projection") {
            warn!(
                "camera {entity}: its perspective near plane is {}; with near <= 0 the \
                 depth buffer holds no distance and {} does nothing (use near > 0, e.g. \
                 0.1 for a metre-scale scene)",
                perspective.near,
                short_type_name::<C>()
            );
        }
    }
}

/// Registers what a stage's component `C` needs checked in the main world: its
/// settings warned about once, the camera's projection, and, where multisampled
/// textures cannot be read, MSAA.
pub(crate) fn validate<C: Sanitize + Component>(app: &mut App) {
    if !app.world().contains_resource::<WarnedProjections>() {
        app.init_resource::<WarnedProjections>()
            .add_systems(PostUpdate, forget_cameras);
    }
    app.add_systems(
        PostUpdate,
        (
            warn_invalid::<C>,
            warn_degenerate_projection::<C>.after(forget_cameras),
        ),
    );
    // WebGL2 (GLSL ES 3.0) cannot read multisampled textures, which the stages read
    // Bevy's prepass from when MSAA is on. A wasm build may also run on WebGPU, which
    // could; the backend is not known here, so wasm builds play safe.
    if cfg!(target_arch = "wasm32") {
        app.add_systems(PostUpdate, disable_msaa::<C>);
    }
}

/// Forgets the projection warnings of entities that are no longer cameras.
fn forget_cameras(mut removed: RemovedComponents<Camera>, mut warned: ResMut<WarnedProjections>) {
    warned.0.forget(&mut removed);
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
    use bevy::ecs::system::SystemState;

    use super::*;

    #[derive(Component)]
    struct Watched;

    /// An entity that loses the component, or is despawned, is forgotten: it is warned
    /// about again when it gets the component back, and nothing is kept of it.
    #[test]
    fn warned_once_forgets_entities_that_lose_the_component() {
        let mut world = World::new();
        let (kept, removed, despawned) = (
            world.spawn(Watched).id(),
            world.spawn(Watched).id(),
            world.spawn(Watched).id(),
        );
        let mut warned = WarnedOnce::<Watched>::default();
        for entity in [kept, removed, despawned] {
            assert!(warned.first(entity, "field"));
            assert!(!warned.first(entity, "field"));
        }
        assert!(warned.first(kept, "another field"));
        world.entity_mut(removed).remove::<Watched>();
        world.despawn(despawned);
        let mut state = SystemState::<RemovedComponents<Watched>>::new(&mut world);
        warned.forget(&mut state.get_mut(&mut world).unwrap());
        assert_eq!(
            warned.len(),
            2,
            "only the kept entity's two warnings remain"
        );
        assert!(!warned.first(kept, "field"));
        world.entity_mut(removed).insert(Watched);
        assert!(
            warned.first(removed, "field"),
            "inserted again: warned again"
        );
    }

    #[test]
    fn short_names() {
        assert_eq!(short_type_name::<Msaa>(), "Msaa");
    }
}
