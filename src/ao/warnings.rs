//! What the AO chain warns about in the main world beyond a field out of range (that
//! is `validation.rs`'s): Bevy's SSAO on the same camera, and a radius that makes the
//! AO 1 everywhere (under half a pixel, or far beyond the scene).

use bevy::{
    camera::visibility::VisibilitySystems, ecs::entity::EntityHashSet,
    pbr::ScreenSpaceAmbientOcclusion, prelude::*, transform::TransformSystems,
};

use super::settings::Ssao;
use crate::validation::{Sanitize, WarnedOnce};

pub(crate) struct AoWarningsPlugin;

impl Plugin for AoWarningsPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            PostUpdate,
            (
                one_ssao_per_camera,
                warn_radius_below_a_pixel,
                warn_radius_beyond_the_scene
                    .after(TransformSystems::Propagate)
                    .after(VisibilitySystems::CalculateBounds),
            ),
        );
    }
}

/// Bevy's `ScreenSpaceAmbientOcclusion` and our `Ssao` on one camera would darken
/// twice (Bevy's in the ambient term of `StandardMaterial`, ours over everything
/// opaque): ours is kept, Bevy's removed, with one warning.
fn one_ssao_per_camera(
    mut commands: Commands,
    cameras: Query<Entity, (With<Ssao>, With<ScreenSpaceAmbientOcclusion>)>,
) {
    for entity in &cameras {
        warn!(
            "camera {entity} has both Bevy's ScreenSpaceAmbientOcclusion and Ssao, which \
             would darken it twice; ScreenSpaceAmbientOcclusion has been removed (to \
             compare the two, put each on its own camera)"
        );
        commands
            .entity(entity)
            .remove::<ScreenSpaceAmbientOcclusion>();
    }
}

/// Pixels the radius `r` spans at linear depth `depth`, on a target `height` pixels high.
fn radius_in_pixels(r: f32, depth: f32, projection: &Projection, height: f32) -> f32 {
    match projection {
        Projection::Perspective(p) => r / depth * 0.5 * height / (0.5 * p.fov).tan(),
        Projection::Orthographic(o) => r / o.area.height() * height,
        Projection::Custom(_) => f32::INFINITY,
    }
}

/// A radius under half a pixel even at the near plane, where it looks largest: every
/// sample then lands in the shaded pixel itself and the AO is 1 everywhere.
fn warn_radius_below_a_pixel(
    cameras: Query<(Entity, &Ssao, &Projection, &Camera)>,
    mut removed: RemovedComponents<Ssao>,
    mut warned: Local<WarnedOnce<Ssao>>,
) {
    warned.forget(&mut removed);
    for (entity, ssao, projection, camera) in &cameras {
        let Some(size) = camera.physical_viewport_size() else {
            continue;
        };
        let near = match projection {
            Projection::Perspective(p) if p.near > 0.0 => p.near,
            Projection::Perspective(_) => continue, // warned about as a projection
            _ => 1.0,
        };
        let radius = ssao.sanitized().0.radius;
        let pixels = radius_in_pixels(radius, near, projection, size.y as f32);
        if pixels < 0.5 && warned.first(entity, "radius") {
            warn!(
                "camera {entity}: Ssao::radius {radius} spans {pixels:.2e} pixels even at \
                 the near plane, so the AO is 1 everywhere; the radius is in world units \
                 (0.5 suits a metre-scale scene)"
            );
        }
    }
}

/// How many times farther than everything in view the radius may reach before the AO
/// is 1 everywhere: the kernel's samples (0.1 to 1 radius long) then land beyond all
/// geometry, off screen or in the sky.
const RADIUS_BEYOND_SCENE: f32 = 4.0;

/// A radius many times larger than the distance to the farthest mesh: checked when a
/// camera's `Ssao` is added or changed, once meshes have their bounds.
fn warn_radius_beyond_the_scene(
    cameras: Query<(Entity, Ref<Ssao>, &GlobalTransform)>,
    meshes: Query<(&GlobalTransform, &bevy::camera::primitives::Aabb), With<Mesh3d>>,
    mut pending: Local<EntityHashSet>,
    mut removed: RemovedComponents<Ssao>,
    mut warned: Local<WarnedOnce<Ssao>>,
) {
    warned.forget(&mut removed);
    pending.extend(cameras.iter().filter(|c| c.1.is_changed()).map(|c| c.0));
    if pending.is_empty() || meshes.is_empty() {
        return;
    }
    for entity in pending.drain() {
        let Ok((_, ssao, camera)) = cameras.get(entity) else {
            continue;
        };
        let eye = camera.translation();
        let farthest = meshes
            .iter()
            .map(|(transform, aabb)| {
                let centre = transform.transform_point(Vec3::from(aabb.center));
                let reach = (transform.affine().matrix3 * Vec3::from(aabb.half_extents)).length();
                centre.distance(eye) + reach
            })
            .fold(0.0, f32::max);
        let radius = ssao.sanitized().0.radius;
        if radius > RADIUS_BEYOND_SCENE * farthest && warned.first(entity, "radius") {
            warn!(
                "camera {entity}: Ssao::radius {radius} is over {RADIUS_BEYOND_SCENE} times \
                 the distance to the farthest mesh in the scene ({farthest:.3}), so the AO \
                 is 1 everywhere; the radius is in world units (0.5 suits a metre-scale \
                 scene)"
            );
        }
    }
}
