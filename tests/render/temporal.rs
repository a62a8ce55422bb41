//! Temporal accumulation (`TemporalAo`): a moving box leaves no trail, and a still
//! camera's 8 samples over 16 frames are as accurate as 64 samples in one.

use bevy::{camera::RenderTarget, prelude::*, render::view::Msaa};
use bevy_npr_ssao::prelude::*;

use crate::ao_reference::BEVY_SSAO_RADIUS;
use crate::common::*;
use crate::reference::ReferenceScene;

const SIZE: UVec2 = UVec2::new(160, 120);

/// The floor 3 cm in front of the box's +z face (towards the camera) where the box
/// starts, a crease; the box then slides 1.2 m along +x, 0.2 m a frame.
#[test]
fn a_moving_box_leaves_no_trail() {
    moving_box_leaves_no_trail(Msaa::Off);
}

/// With MSAA the motion vectors are multisampled (read at sample 0).
#[test]
fn a_moving_box_leaves_no_trail_with_msaa() {
    moving_box_leaves_no_trail(Msaa::Sample4);
}

fn moving_box_leaves_no_trail(msaa: Msaa) {
    let view = View::new(Vec3::new(0.2, 1.5, 1.7), Vec3::new(0.2, 0.0, 0.0));
    let radius = 0.3;
    let start = Vec3::new(-0.4, 0.25, 0.0);
    let crease = Vec3::new(start.x, 0.0, 0.25 + 0.03);
    let _gpu = gpu_lock();
    let mut renderer = renderer(SIZE);
    renderer.app_mut().add_plugins(NprPlugin);
    let target = renderer.target();
    let world = renderer.app_mut().world_mut();
    spawn_box_on_plane(world, 1.0, false);
    let mesh = world
        .resource_mut::<Assets<Mesh>>()
        .add(Cuboid::from_length(0.5));
    let material = world
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial::default());
    let moving = world
        .spawn((
            Mesh3d(mesh),
            MeshMaterial3d(material),
            Transform::from_translation(start),
        ))
        .id();
    world.spawn((
        Camera3d::default(),
        RenderTarget::Image(target.into()),
        view.transform(),
        view.projection(),
        msaa,
        Ssao {
            radius,
            intensity: 1.0,
            // The hemisphere estimator at full resolution: what this test is about.
            method: AoMethod::hemisphere(8),
            resolution: AoResolution::Full,
            ..Ssao::high()
        },
        TemporalAo::default(),
        NprDebugView::BlurredAo,
    ));
    let pixel = view.project(crease, SIZE);
    let settled = renderer.render_after(20).unwrap_or_else(|e| panic!("{e}"));
    settled
        .save_png(out_path(&format!("temporal_box_start_{}", msaa.samples())))
        .unwrap();
    let before = mean_variance(&window(&settled, pixel, 1)).0;
    for step in 1..=6 {
        let world = renderer.app_mut().world_mut();
        world.get_mut::<Transform>(moving).unwrap().translation =
            start + Vec3::X * 0.2 * step as f32;
        renderer.update().unwrap_or_else(|e| panic!("{e}"));
    }
    // The box is 1.2 m away, far beyond the radius: two frames later the crease must
    // be open floor.
    renderer.update().unwrap_or_else(|e| panic!("{e}"));
    let after = renderer.capture().unwrap_or_else(|e| panic!("{e}"));
    after
        .save_png(out_path(&format!("temporal_moved_box_{}", msaa.samples())))
        .unwrap();
    let two_frames_later = mean_variance(&window(&after, pixel, 1)).0;
    let converged = renderer.render_after(30).unwrap_or_else(|e| panic!("{e}"));
    let open = mean_variance(&window(&converged, pixel, 1)).0;
    // The creases beside the box's side faces along the path it left, now more than a
    // radius behind it (the box passed them one to three frames ago): only the
    // history clamp keeps their darkness from lingering (the floor stayed floor, so
    // depth and normal accept the history).
    let trail = (0..=18)
        .flat_map(|i| [-0.28, 0.28].map(|z| Vec3::new(-0.7 + 0.05 * i as f32, 0.0, z)))
        .map(|p| {
            let pixel = view.project(p, SIZE);
            (after.value(pixel.x, pixel.y) - converged.value(pixel.x, pixel.y)).abs()
        })
        .fold(0.0, f32::max);
    println!(
        "{msaa:?}: crease with the box beside it {before:.3}, two frames after it left \
         {two_frames_later:.3}, converged {open:.3}; worst pixel of the path {trail:.3}"
    );
    assert!(
        before < open - 0.1,
        "the crease was not dark: {before} vs {open}"
    );
    assert!(
        (two_frames_later - open).abs() <= 0.05,
        "a trail: {two_frames_later:.3} two frames after the box left, {open:.3} converged"
    );
    assert!(trail <= 0.05, "a trail along the path: {trail:.3}");
}

/// RMSE against the reference on the room: 8 samples accumulated over 16 frames of a
/// still camera, against 64 samples without accumulation.
#[test]
fn eight_samples_over_sixteen_frames_match_sixty_four() {
    let _gpu = gpu_lock();
    let mut room = ReferenceScene::new("room", SIZE);
    let mut error = |samples, temporal, name| {
        let ssao = Ssao {
            radius: BEVY_SSAO_RADIUS,
            intensity: 1.0,
            // The hemisphere estimator at full resolution: what this test is about.
            method: AoMethod::hemisphere(samples),
            resolution: AoResolution::Full,
            ..Ssao::high()
        };
        let ao = room.render_ao(ssao, temporal, name);
        room.error(&ao).rmse
    };
    let eight = error(8, false, "temporal_room_8");
    let sixty_four = error(64, false, "temporal_room_64");
    let accumulated = error(8, true, "temporal_room_8_accumulated");
    println!(
        "room RMSE: 8 samples {eight:.4}, 64 samples {sixty_four:.4}, 8 samples over 16 \
         frames {accumulated:.4}"
    );
    assert!(
        accumulated <= sixty_four * 1.1,
        "accumulated {accumulated:.4} vs 64 samples {sixty_four:.4}"
    );
    assert!(
        accumulated < eight,
        "accumulation did not help: {accumulated} vs {eight}"
    );
}
