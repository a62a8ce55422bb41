//! What a camera leaves off costs nothing: its passes never run (no time span is
//! recorded for them), and a camera without `Ssao` records no NPR pass at all. A
//! camera that sees only toon meshes has them apply its AO and runs no composite.

use bevy::{camera::RenderTarget, prelude::*, render::diagnostic::RenderDiagnosticsPlugin};
use bevy_npr_ssao::prelude::*;

use crate::common::*;
use crate::toon::{spawn_toon_box_on_floor, toon};

/// What the cameras below see.
#[derive(Clone, Copy, PartialEq)]
enum Surfaces {
    /// The `StandardMaterial` box on its plane.
    Standard,
    /// The toon box on its toon floor.
    Toon,
    /// The `StandardMaterial` box on its plane, and a toon box beside it.
    Both,
}

/// Names of the `npr/*` time spans recorded while rendering a box-on-plane scene of
/// `surfaces` with `camera` components.
fn npr_spans(surfaces: Surfaces, camera_extra: impl FnOnce(&mut EntityWorldMut)) -> Vec<String> {
    let _gpu = gpu_lock();
    let mut renderer = renderer(UVec2::new(64, 64));
    renderer
        .app_mut()
        .add_plugins((NprPlugin, RenderDiagnosticsPlugin));
    let target = renderer.target();
    let world = renderer.app_mut().world_mut();
    if surfaces == Surfaces::Toon {
        spawn_toon_box_on_floor(world, ToonShading::default());
    } else {
        spawn_box_on_plane(world, 1.0, true);
    }
    if surfaces == Surfaces::Both {
        let cube = world
            .resource_mut::<Assets<Mesh>>()
            .add(Cuboid::from_length(0.5));
        let material = toon(world, Color::WHITE, ToonShading::default());
        world.spawn((Mesh3d(cube), material, Transform::from_xyz(-1.0, 0.25, 0.8)));
    }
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
    use Surfaces::*;
    assert_eq!(
        npr_spans(Standard, |_| {}),
        Vec::<String>::new(),
        "no Ssao: no NPR pass"
    );
    assert_eq!(
        npr_spans(Standard, |c| {
            c.insert(Ssao::high());
        }),
        ["npr/blur", "npr/composite", "npr/gbuffer", "npr/ssao"]
    );
    assert_eq!(
        npr_spans(Standard, |c| {
            c.insert(Ssao {
                blur: AoBlur::None,
                ..Ssao::high()
            });
        }),
        ["npr/composite", "npr/gbuffer", "npr/ssao"],
        "AoBlur::None runs no blur pass"
    );
    assert_eq!(
        npr_spans(Standard, |c| {
            c.insert(Outlines::default());
        }),
        ["npr/outline"],
        "Outlines alone run no AO pass"
    );
    assert_eq!(
        npr_spans(Toon, |c| {
            c.insert(Ssao::high());
        }),
        ["npr/blur", "npr/gbuffer", "npr/material_ao", "npr/ssao"],
        "only toon meshes in view: they multiply the AO in, no composite"
    );
    assert_eq!(
        npr_spans(Both, |c| {
            c.insert(Ssao::high());
        }),
        ["npr/blur", "npr/composite", "npr/gbuffer", "npr/ssao"],
        "toon and other meshes under Multiply: the composite alone"
    );
    let band_shift = || Ssao {
        apply: AoApply::BandShift,
        ..Ssao::high()
    };
    assert_eq!(
        npr_spans(Both, |c| {
            c.insert(band_shift());
        }),
        [
            "npr/blur",
            "npr/composite",
            "npr/gbuffer",
            "npr/material_ao",
            "npr/ssao"
        ],
        "toon materials applying the AO beside other meshes: both passes"
    );
    assert_eq!(
        npr_spans(Toon, |c| {
            c.insert(band_shift());
        }),
        ["npr/blur", "npr/gbuffer", "npr/material_ao", "npr/ssao"],
        "toon materials applying the AO with nothing else in view: no composite"
    );
    assert_eq!(
        npr_spans(Standard, |c| {
            c.insert(band_shift());
        }),
        ["npr/blur", "npr/composite", "npr/gbuffer", "npr/ssao"],
        "BandShift with no toon mesh in view: no material AO"
    );
    // A camera without AO after one with material AO clears the shared texture (every
    // frame: the other draws into it every frame).
    assert_eq!(
        npr_spans(Both, |c| {
            // Where the camera after it looks from: it sees the toon box too.
            let transform = *c.get::<Transform>().unwrap();
            spawn_camera_before(
                c,
                (
                    Ssao {
                        apply: AoApply::AmbientOnly,
                        ..Ssao::high()
                    },
                    transform,
                ),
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
