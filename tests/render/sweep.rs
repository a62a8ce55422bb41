//! A table of extreme configurations, one render each, over every field of `Ssao`,
//! `AoBlur`, `Outlines`, `ToonShading`, `ToonLight` and the camera. Each must render
//! with no wgpu error and no panic, write only finite values (read back as raw floats),
//! show the scene where it is in view, and warn exactly about the fields it got wrong.

use bevy::{
    asset::RenderAssetUsages,
    camera::{RenderTarget, ScalingMode, Viewport},
    mesh::{Indices, PrimitiveTopology},
    prelude::*,
    render::view::Msaa,
};
use bevy_npr_ssao::prelude::*;

use crate::common::*;

const SIZE: UVec2 = UVec2::new(48, 40);

/// The settings of one case; `None` leaves the component off the camera.
#[derive(Clone)]
struct Case {
    name: String,
    ssao: Option<Ssao>,
    temporal: Option<TemporalAo>,
    outlines: Option<Outlines>,
    toon: ToonShading,
    light: ToonLight,
    debug_view: NprDebugView,
    size: UVec2,
    near: f32,
    /// Orthographic with this viewport height instead of perspective.
    orthographic: Option<f32>,
    hdr: bool,
    viewport: bool,
    extra_lights: u32,
    /// The shadow-casting directional light.
    sun: bool,
    degenerate_mesh: bool,
    /// A second floor a million units away.
    far_floor: bool,
    /// Whether anything of the scene is in view.
    visible: bool,
    /// Warnings beyond the out-of-range fields (substrings of the message).
    also_warns: Vec<&'static str>,
}

impl Default for Case {
    fn default() -> Self {
        Self {
            name: String::new(),
            ssao: Some(Ssao::high()),
            temporal: None,
            outlines: Some(Outlines::default()),
            toon: ToonShading::default(),
            light: ToonLight::default(),
            debug_view: NprDebugView::Off,
            size: SIZE,
            near: 0.1,
            orthographic: None,
            hdr: false,
            viewport: false,
            extra_lights: 0,
            sun: true,
            degenerate_mesh: false,
            far_floor: false,
            visible: true,
            also_warns: Vec::new(),
        }
    }
}

fn named(name: impl Into<String>, case: Case) -> Case {
    Case {
        name: name.into(),
        ..case
    }
}

/// Ssao cases show the AO itself (computed in floats, so a NaN shows), which may
/// rightly be 1 everywhere (intensity 0, a radius below a pixel): they check its range
/// instead of whether it is blank.
fn with_ssao(name: &str, ssao: Ssao) -> Case {
    named(
        name,
        Case {
            ssao: Some(ssao),
            debug_view: NprDebugView::BlurredAo,
            visible: false,
            ..default()
        },
    )
}

fn with_outlines(name: &str, edit: impl FnOnce(&mut Outlines)) -> Case {
    let mut outlines = Outlines::default();
    edit(&mut outlines);
    named(
        name,
        Case {
            outlines: Some(outlines),
            ..default()
        },
    )
}

fn with_toon(name: &str, edit: impl FnOnce(&mut ToonShading)) -> Case {
    let mut toon = ToonShading::default();
    edit(&mut toon);
    named(name, Case { toon, ..default() })
}

fn cases() -> Vec<Case> {
    let nan = f32::NAN;
    let inf = f32::INFINITY;
    let mut cases = Vec::new();
    // Ssao's fields.
    for radius in [1e-2, 0.5, nan, inf] {
        let case = with_ssao(
            &format!("radius {radius}"),
            Ssao {
                radius,
                ..default()
            },
        );
        cases.push(case);
    }
    // Far beyond the scene: every sample lands off screen and the AO is uniformly 1.
    cases.push(Case {
        also_warns: vec!["times the distance to the farthest mesh"],
        ..with_ssao(
            "radius 1000",
            Ssao {
                radius: 1e3,
                ..default()
            },
        )
    });
    // Below half a pixel at the near plane (0 and -1 clamp to Ssao::MIN_RADIUS): the
    // AO view is uniformly 1, and says why.
    for radius in [1e-6, 0.0, -1.0] {
        cases.push(Case {
            also_warns: vec!["pixels even at the near plane"],
            visible: false,
            ..with_ssao(
                &format!("radius {radius}"),
                Ssao {
                    radius,
                    ..default()
                },
            )
        });
    }
    for intensity in [0.0, 0.5, 4.0, 1e6, nan, -1.0] {
        cases.push(with_ssao(
            &format!("intensity {intensity}"),
            Ssao {
                intensity,
                ..default()
            },
        ));
    }
    for bias in [0.0, 1.0, 2.0, nan, -0.1] {
        cases.push(with_ssao(
            &format!("bias {bias}"),
            Ssao { bias, ..default() },
        ));
    }
    for samples in [0, 1, 7, 256, 1000] {
        cases.push(with_ssao(
            &format!("samples {samples}"),
            Ssao {
                samples,
                ..default()
            },
        ));
    }
    for (name, ssao) in Ssao::PRESETS {
        cases.push(with_ssao(&format!("preset {name}"), ssao));
    }
    // TemporalAo's (with the blurred AO shown).
    for (name, max_frames, depth_tolerance) in [
        ("temporal default", 8, 0.02),
        ("temporal frames 0", 0, 0.02),
        ("temporal frames 1", 1, 0.02),
        ("temporal frames 1000", 1000, 0.02),
        ("temporal tolerance NaN", 8, f32::NAN),
        ("temporal tolerance -1", 8, -1.0),
        ("temporal tolerance 5", 8, 5.0),
    ] {
        cases.push(Case {
            temporal: Some(TemporalAo {
                max_frames,
                depth_tolerance,
            }),
            ..with_ssao(name, Ssao::default())
        });
    }
    // AoMethod's.
    for (directions, steps) in [(0, 4), (1, 1), (4, 8), (16, 32), (99, 0)] {
        cases.push(with_ssao(
            &format!("horizon {directions}x{steps}"),
            Ssao {
                method: AoMethod::horizon(directions, steps),
                ..default()
            },
        ));
    }
    // AoBlur's.
    for (name, blur) in [
        ("blur none", AoBlur::None),
        ("blur bilateral", AoBlur::bilateral()),
        (
            "blur radius 0",
            AoBlur::Bilateral {
                radius: 0,
                depth_sigma: 0.05,
                normal_sigma: 0.4,
            },
        ),
        (
            "blur radius 16",
            AoBlur::Bilateral {
                radius: 16,
                depth_sigma: 0.05,
                normal_sigma: 0.4,
            },
        ),
        (
            "blur sigmas nan",
            AoBlur::Bilateral {
                radius: 4,
                depth_sigma: nan,
                normal_sigma: nan,
            },
        ),
        (
            "blur sigmas 0",
            AoBlur::Bilateral {
                radius: 4,
                depth_sigma: 0.0,
                normal_sigma: 0.0,
            },
        ),
        (
            "blur sigmas huge",
            AoBlur::Bilateral {
                radius: 4,
                depth_sigma: 1e30,
                normal_sigma: inf,
            },
        ),
    ] {
        cases.push(with_ssao(name, Ssao { blur, ..default() }));
        cases.push(with_ssao(
            &format!("{name}, half resolution"),
            Ssao {
                blur,
                resolution: AoResolution::Half,
                ..default()
            },
        ));
    }
    // Outlines'.
    for width in [0.0, 64.0, 1e6, nan, -1.0] {
        cases.push(Case {
            // Lines 64 pixels wide cover all of a 48x40 image.
            visible: width.is_nan() || width < 64.0,
            ..with_outlines(&format!("widths {width}"), |o| {
                o.silhouette.width = width;
                o.ridge.width = width;
                o.valley.width = width;
            })
        });
    }
    for threshold in [0.0, 10.0, nan, inf, -1.0] {
        cases.push(with_outlines(
            &format!("depth threshold {threshold}"),
            |o| {
                o.silhouette.depth_threshold = threshold;
            },
        ));
    }
    for angle in [0.0, 180.0, 400.0, nan] {
        cases.push(with_outlines(&format!("crease angles {angle}"), |o| {
            o.ridge.angle_degrees = angle;
            o.valley.angle_degrees = angle;
        }));
    }
    for (name, color) in [
        ("line colour nan", Color::linear_rgba(nan, 0.0, 0.0, 1.0)),
        ("line colour hdr", Color::linear_rgba(5.0, 0.0, 0.0, 1.0)),
        (
            "line colour alpha 2",
            Color::linear_rgba(0.0, 0.0, 0.0, 2.0),
        ),
        ("line colour transparent", Color::NONE),
    ] {
        cases.push(with_outlines(name, |o| o.silhouette.color = color));
        cases.push(Case {
            hdr: true,
            ..with_outlines(&format!("{name}, hdr"), |o| o.ridge.color = color)
        });
    }
    cases.push(with_outlines("lines off", |o| {
        o.silhouette.enabled = false;
        o.ridge.enabled = false;
        o.valley.enabled = false;
    }));
    // ToonShading's.
    for bands in [0, 1, 16, 99] {
        cases.push(with_toon(&format!("bands {bands}"), |t| t.bands = bands));
    }
    for smoothness in [0.0, 8.0, nan, 100.0] {
        cases.push(with_toon(&format!("band smoothness {smoothness}"), |t| {
            t.band_smoothness = smoothness
        }));
    }
    for levels in [0, 64, 1000] {
        cases.push(with_toon(&format!("texture levels {levels}"), |t| {
            t.texture_levels = levels
        }));
    }
    cases.push(with_toon("toon colours nan", |t| {
        let bad = Color::linear_rgb(nan, 1.0, 0.0);
        t.shadow_color = bad;
        t.specular_color = bad;
        t.rim_color = bad;
    }));
    cases.push(with_toon("specular and rim extremes", |t| {
        t.specular_color = Color::WHITE;
        t.specular_size = nan;
        t.rim_color = Color::WHITE;
        t.rim_width = inf;
    }));
    cases.push(with_toon("specular size -1", |t| t.specular_size = -1.0));
    // ToonLight's.
    for (name, light) in [("light bands 0", Some(0)), ("light bands 99", Some(99))] {
        cases.push(named(
            name,
            Case {
                light: ToonLight {
                    bands: light,
                    ..default()
                },
                ..default()
            },
        ));
    }
    for strength in [nan, -1.0, 2.0] {
        cases.push(named(
            format!("shadow strength {strength}"),
            Case {
                light: ToonLight {
                    shadow_strength: strength,
                    ..default()
                },
                ..default()
            },
        ));
    }
    cases.push(named(
        "light smooth",
        Case {
            light: ToonLight {
                banded: false,
                ..default()
            },
            ..default()
        },
    ));
    // The camera's.
    for near in [1e-6, 1e-4, 10.0] {
        cases.push(named(
            format!("near {near}"),
            Case {
                near,
                // A near plane of 10 clips most of the scene.
                visible: near < 1.0,
                ..default()
            },
        ));
    }
    cases.push(named(
        "far floor at 1e6",
        Case {
            far_floor: true,
            ..default()
        },
    ));
    for height in [1e-4, 1.0, 1e4] {
        cases.push(named(
            format!("orthographic {height}"),
            Case {
                orthographic: Some(height),
                // 1e-4 units across sees one flat patch of one face; 1e4 units across
                // shrinks the 20-unit scene below a pixel.
                visible: height == 1.0,
                // At 1e4 units across, a radius of 0.5 is far below a pixel.
                also_warns: if height > 1e3 {
                    vec!["pixels even at the near plane"]
                } else {
                    vec![]
                },
                ..default()
            },
        ));
    }
    for size in [
        UVec2::new(1, 1),
        UVec2::new(1, 4096),
        UVec2::new(4096, 1),
        UVec2::new(3, 1000),
    ] {
        cases.push(named(
            format!("target {size}"),
            Case {
                size,
                visible: false,
                ..default()
            },
        ));
    }
    cases.push(named(
        "hdr",
        Case {
            hdr: true,
            ..default()
        },
    ));
    cases.push(named(
        "viewport",
        Case {
            viewport: true,
            ..default()
        },
    ));
    for lights in [1, 300] {
        cases.push(named(
            format!("{lights} extra point lights"),
            Case {
                extra_lights: lights,
                ..default()
            },
        ));
    }
    cases.push(named(
        "no light at all",
        Case {
            sun: false,
            ..default()
        },
    ));
    cases.push(named(
        "degenerate and NaN triangles",
        Case {
            degenerate_mesh: true,
            ..default()
        },
    ));
    for mode in NprDebugView::ALL {
        cases.push(named(
            format!("debug view {mode:?}"),
            Case {
                debug_view: mode,
                also_warns: if mode == NprDebugView::BevySsao {
                    vec!["NprDebugView::BevySsao shows a buffer"]
                } else {
                    vec![]
                },
                ..default()
            },
        ));
    }
    // The horizon method where the camera is extreme: its own depth reconstruction
    // and screen-space radius, at the near planes, orthographic scales and targets
    // above.
    let horizon = Ssao {
        method: AoMethod::horizon(4, 8),
        ..Ssao::high()
    };
    let camera_extremes: Vec<Case> = cases
        .iter()
        .filter(|c| {
            ["near ", "far floor", "orthographic ", "target "]
                .iter()
                .any(|prefix| c.name.starts_with(prefix))
        })
        .map(|c| Case {
            name: format!("horizon, {}", c.name),
            ssao: Some(horizon),
            debug_view: NprDebugView::BlurredAo,
            ..c.clone()
        })
        .collect();
    cases.extend(camera_extremes);
    cases.push(named(
        "nothing of ours",
        Case {
            ssao: None,
            outlines: None,
            ..default()
        },
    ));
    cases
}

/// A mesh whose triangles are points, lines, and NaN.
fn degenerate_mesh() -> Mesh {
    let nan = f32::NAN;
    let positions = vec![
        [0.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [2.0, 1.0, 0.0],
        [nan, nan, nan],
        [0.0, 1.0, 1.0],
        [1.0, nan, 0.0],
    ];
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, positions)
    .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, vec![[0.0, 1.0, 0.0]; 9])
    .with_inserted_indices(Indices::U32((0..9).collect()))
}

/// Our warnings for the fields of `settings` (named `name`) that are out of range.
fn warnings_for<S: Sanitize>(name: &str, settings: Option<&S>) -> Vec<String> {
    settings.map_or(Vec::new(), |s| {
        s.sanitized()
            .1
            .iter()
            .map(|f| format!("{name}::{f} is out of range"))
            .collect()
    })
}

/// The fields a case gets wrong, as our warnings name them.
fn expected_warnings(case: &Case) -> Vec<String> {
    let mut expected = warnings_for("Ssao", case.ssao.as_ref());
    expected.extend(warnings_for("TemporalAo", case.temporal.as_ref()));
    expected.extend(warnings_for("Outlines", case.outlines.as_ref()));
    expected.extend(warnings_for("ToonShading", Some(&case.toon)));
    expected.extend(warnings_for("ToonLight", Some(&case.light)));
    expected.extend(case.also_warns.iter().map(|w| w.to_string()));
    expected
}

fn render_case(case: &Case) -> (Vec<Vec4>, Vec<String>) {
    let _gpu = gpu_lock();
    let _ = take_warnings();
    let mut renderer = renderer(case.size).with_float_target();
    renderer.app_mut().add_plugins(NprPlugin);
    let target = renderer.target();
    let world = renderer.app_mut().world_mut();
    let floor = world
        .resource_mut::<Assets<Mesh>>()
        .add(Plane3d::default().mesh().size(20.0, 20.0));
    let cube = world
        .resource_mut::<Assets<Mesh>>()
        .add(Cuboid::from_length(1.0));
    let material = world
        .resource_mut::<Assets<ToonMaterial>>()
        .add(ToonMaterial {
            base: StandardMaterial::from_color(Color::srgb(0.8, 0.6, 0.4)),
            extension: case.toon.clone(),
        });
    world.spawn((Mesh3d(floor.clone()), MeshMaterial3d(material.clone())));
    world.spawn((
        Mesh3d(cube),
        MeshMaterial3d(material.clone()),
        Transform::from_xyz(0.0, 0.5, 0.0),
    ));
    if case.far_floor {
        world.spawn((
            Mesh3d(floor),
            MeshMaterial3d(material.clone()),
            Transform::from_xyz(0.0, -10.0, -1e6).with_scale(Vec3::splat(1e4)),
        ));
    }
    if case.degenerate_mesh {
        let mesh = world.resource_mut::<Assets<Mesh>>().add(degenerate_mesh());
        world.spawn((Mesh3d(mesh), MeshMaterial3d(material.clone())));
    }
    if case.sun {
        world.spawn((
            DirectionalLight {
                shadow_maps_enabled: true,
                ..default()
            },
            case.light,
            Transform::from_xyz(1.0, 3.0, 2.0).looking_at(Vec3::ZERO, Vec3::Y),
        ));
    }
    for i in 0..case.extra_lights {
        let angle = i as f32 * 0.7;
        world.spawn((
            PointLight {
                intensity: 1e4,
                range: 3.0,
                ..default()
            },
            case.light,
            Transform::from_xyz(3.0 * angle.cos(), 0.5 + (i % 5) as f32, 3.0 * angle.sin()),
        ));
    }
    let view = View::new(Vec3::new(2.2, 1.8, 2.2), Vec3::new(0.0, 0.3, 0.0));
    let projection = match case.orthographic {
        Some(height) => Projection::Orthographic(OrthographicProjection {
            scaling_mode: ScalingMode::FixedVertical {
                viewport_height: height,
            },
            near: -10.0,
            far: 100.0,
            ..OrthographicProjection::default_3d()
        }),
        None => Projection::Perspective(PerspectiveProjection {
            near: case.near,
            ..default()
        }),
    };
    let mut camera = world.spawn((
        Camera3d::default(),
        RenderTarget::Image(target.into()),
        view.transform(),
        projection,
        case.debug_view,
        Msaa::Off,
    ));
    if let Some(ssao) = case.ssao {
        camera.insert(ssao);
    }
    if let Some(temporal) = case.temporal {
        camera.insert(temporal);
    }
    if let Some(outlines) = case.outlines {
        camera.insert(outlines);
    }
    if case.hdr {
        camera.insert(bevy::camera::Hdr);
    }
    if case.viewport {
        camera.insert(Camera {
            viewport: Some(Viewport {
                physical_position: UVec2::new(7, 5),
                physical_size: case.size - UVec2::new(12, 9),
                ..default()
            }),
            ..default()
        });
    }
    let frame = renderer
        .render()
        .unwrap_or_else(|e| panic!("{}: headless render failed: {e}", case.name));
    let ours = take_warnings()
        .into_iter()
        .filter(|w| w.contains("bevy_npr_ssao") || w.starts_with("ERROR"))
        .collect();
    (frame.floats.expect("a float target"), ours)
}

#[test]
fn every_extreme_configuration_renders_finite_and_warns_exactly() {
    let cases = cases();
    assert!(cases.len() >= 80, "{} configurations", cases.len());
    let mut table = Vec::new();
    for case in &cases {
        let (floats, warnings) = render_case(case);
        if let Some((i, p)) = floats.iter().enumerate().find(|(_, p)| !p.is_finite()) {
            panic!("{}: pixel {i} is {p}", case.name);
        }
        let shows_ao = matches!(
            case.debug_view,
            NprDebugView::RawAo | NprDebugView::BlurredAo
        );
        if let Some(p) = floats
            .iter()
            .find(|p| shows_ao && !(0.0..=1.0).contains(&p.x))
        {
            panic!("{}: AO {} outside [0, 1]", case.name, p.x);
        }
        if case.visible {
            // The clear colour is uniform; the scene is not.
            let first = floats[0];
            let drawn = floats
                .iter()
                .filter(|p| (**p - first).abs().max_element() > 1e-3)
                .count();
            assert!(drawn > 20, "{}: blank ({drawn} pixels differ)", case.name);
        }
        let expected = expected_warnings(case);
        for needle in &expected {
            let count = warnings
                .iter()
                .filter(|w| w.contains(needle.as_str()))
                .count();
            assert_eq!(
                count, 1,
                "{}: warnings for {needle:?}: {warnings:#?}",
                case.name
            );
        }
        assert_eq!(
            warnings.len(),
            expected.len(),
            "{}: expected warnings {expected:?}, got {warnings:#?}",
            case.name
        );
        table.push(format!("{:<40} {}", case.name, expected.join(", ")));
    }
    println!(
        "{} configurations, warnings:\n{}",
        cases.len(),
        table.join("\n")
    );
}
