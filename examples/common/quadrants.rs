//! Four cameras sharing one target, a quarter each (`statue --figure`, `compare`).

use bevy::prelude::*;

/// A camera drawing one quarter of its target: 0 top left, 1 top right, 2 bottom left,
/// 3 bottom right.
#[derive(Component, Clone, Copy)]
pub struct Quadrant(pub u32);

/// Keeps each [`Quadrant`] camera's viewport on its quarter of the target, whatever
/// the target's (physical) size.
pub fn fit_quadrants(mut cameras: Query<(&mut Camera, &Quadrant)>) {
    for (mut camera, quadrant) in &mut cameras {
        let Some(size) = camera.physical_target_size() else {
            continue;
        };
        let half = (size / 2).max(UVec2::ONE);
        let origin = UVec2::new(quadrant.0 % 2, quadrant.0 / 2) * half;
        let placed = camera
            .viewport
            .as_ref()
            .is_some_and(|v| v.physical_position == origin && v.physical_size == half);
        if !placed {
            camera.viewport = Some(bevy::camera::Viewport {
                physical_position: origin,
                physical_size: half,
                ..default()
            });
        }
    }
}
