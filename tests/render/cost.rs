//! What a camera leaves off costs nothing: its passes never run (no time span is
//! recorded for them), and a camera without `Ssao` records no NPR pass at all.

use bevy::{camera::RenderTarget, prelude::*, render::diagnostic::RenderDiagnosticsPlugin};
use bevy_npr_ssao::prelude::*;

use crate::common::*;

/// Names of the `npr/*` time spans recorded while rendering a box-on-plane scene with
/// `camera` components.
fn npr_spans(camera_extra: impl FnOnce(&mut EntityWorldMut)) -> Vec<String> {
    let _gpu = gpu_lock();
    let mut renderer = renderer(UVec2::new(64, 64));
    renderer
        .app_mut()
        .add_plugins((NprPlugin, RenderDiagnosticsPlugin));
    let target = renderer.target();
    let world = renderer.app_mut().world_mut();
    spawn_box_on_plane(world, 1.0, true);
    let mut camera = world.spawn((
        Camera3d::default(),
        RenderTarget::Image(target.into()),
        Transform::from_xyz(2.2, 1.8, 2.2).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    camera_extra(&mut camera);
    renderer.render().unwrap_or_else(|e| panic!("{e}"));
    // The settled frames' passes, not those of the frames before every pipeline was
    // ready (a camera waiting for its material AO pipeline clears the texture instead).
    renderer.clear_timings();
    renderer.render_after(3).unwrap_or_else(|e| panic!("{e}"));
    let timings = renderer.gpu_timings();
    assert!(
        timings
            .iter()
            .any(|(span, _)| span == "main_opaque_pass_3d"),
        "the adapter records GPU time spans: {timings:?}"
    );
    timings
        .into_iter()
        .map(|(span, _)| span)
        .filter(|span| span.starts_with("npr/"))
        .collect()
}

#[test]
fn passes_run_only_when_asked_for() {
    assert_eq!(
        npr_spans(|_| {}),
        Vec::<String>::new(),
        "no Ssao: no NPR pass"
    );
    assert_eq!(
        npr_spans(|c| {
            c.insert(Ssao::high());
        }),
        ["npr/blur", "npr/composite", "npr/gbuffer", "npr/ssao"]
    );
    assert_eq!(
        npr_spans(|c| {
            c.insert(Ssao {
                blur: AoBlur::None,
                ..Ssao::high()
            });
        }),
        ["npr/composite", "npr/gbuffer", "npr/ssao"],
        "AoBlur::None runs no blur pass"
    );
    assert_eq!(
        npr_spans(|c| {
            c.insert(Outlines::default());
        }),
        ["npr/outline"],
        "Outlines alone run no AO pass"
    );
    assert_eq!(
        npr_spans(|c| {
            c.insert(Ssao {
                apply: AoApply::BandShift,
                ..Ssao::high()
            });
        }),
        [
            "npr/blur",
            "npr/composite",
            "npr/gbuffer",
            "npr/material_ao",
            "npr/ssao"
        ],
        "toon materials applying the AO: one more pass (Multiply, above, runs none)"
    );
    // A camera without AO after one with material AO clears the shared texture (every
    // frame: the other draws into it every frame).
    assert_eq!(
        npr_spans(|c| {
            spawn_camera_before(
                c,
                Ssao {
                    apply: AoApply::AmbientOnly,
                    ..Ssao::high()
                },
            );
        }),
        [
            "npr/blur",
            "npr/composite",
            "npr/gbuffer",
            "npr/material_ao",
            "npr/material_ao_clear",
            "npr/ssao"
        ],
        "the camera without AO clears the material AO texture"
    );
}
