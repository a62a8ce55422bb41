//! A table of extreme configurations, one render each, over every field of `Ssao`,
//! `AoBlur`, `Outlines`, `ToonShading`, `ToonLight` and the camera. Each must render
//! with no wgpu error and no panic, write only finite values (read back as raw floats),
//! show the scene where it is in view, and warn exactly about the fields it got wrong.
//! The cases share one app (pipelines compile once); each despawns what it spawned.

use bevy::{
    asset::RenderAssetUsages,
    camera::{RenderTarget, ScalingMode, Viewport},
    mesh::{Indices, PrimitiveTopology},
    prelude::*,
    render::view::Msaa,
};
use bevy_npr_ssao::{headless::HeadlessRenderer, prelude::*};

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
    /// The fields out of their documented range, as our warnings name them
    /// (`"Ssao::radius"`, `"ToonShading::bands"`). Written by hand from each field's
    /// documentation, never derived from `Sanitize::sanitized()`: a field that
    /// `sanitized()` forgets to check (or checks against the wrong range) must fail
    /// here, not be expected to stay silent.
    warns: Vec<&'static str>,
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
            warns: Vec::new(),
            also_warns: Vec::new(),
        }
    }
}

/// The fields a case's settings get wrong (see [`Case::warns`]).
type Warns = &'static [&'static str];

/// The default case, edited.
fn case(name: impl Into<String>, edit: impl FnOnce(&mut Case)) -> Case {
    let name = name.into();
    let mut case = Case { name, ..default() };
    edit(&mut case);
    case
}

/// Ssao cases show the AO itself (computed in floats, so a NaN shows), which may
/// rightly be 1 everywhere (intensity 0, a radius below a pixel): they check its range
/// instead of whether it is blank.
fn with_ssao(name: &str, warns: Warns, edit: impl FnOnce(&mut Ssao)) -> Case {
    let mut ssao = Ssao::default();
    edit(&mut ssao);
    case(name, |c| {
        (c.ssao, c.debug_view) = (Some(ssao), NprDebugView::BlurredAo);
        (c.visible, c.warns) = (false, warns.to_vec());
    })
}

fn with_outlines(name: &str, warns: Warns, edit: impl FnOnce(&mut Outlines)) -> Case {
    let mut outlines = Outlines::default();
    edit(&mut outlines);
    case(name, |c| {
        (c.outlines, c.warns) = (Some(outlines), warns.to_vec())
    })
}

fn with_toon(name: &str, warns: Warns, edit: impl FnOnce(&mut ToonShading)) -> Case {
    let mut toon = ToonShading::default();
    edit(&mut toon);
    case(name, |c| (c.toon, c.warns) = (toon, warns.to_vec()))
}

fn with_light(name: &str, warns: Warns, edit: impl FnOnce(&mut ToonLight)) -> Case {
    let mut light = ToonLight::default();
    edit(&mut light);
    case(name, |c| (c.light, c.warns) = (light, warns.to_vec()))
}

const NAN: f32 = f32::NAN;
const INF: f32 = f32::INFINITY;

/// Ssao's fields: the radius is at least `Ssao::MIN_RADIUS` (1e-6), the intensity at
/// least `Ssao::MIN_INTENSITY` (0.01), the bias in `0..=1`, the hemisphere's samples
/// in `1..=256`; NaN and infinity are wrong.
fn ssao_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    let radius: Warns = &["Ssao::radius"];
    for (r, warns) in [(1e-2, &[][..]), (0.5, &[]), (NAN, radius), (INF, radius)] {
        cases.push(with_ssao(&format!("radius {r}"), warns, |s| s.radius = r));
    }
    // Far beyond the scene: every sample lands off screen and the AO is uniformly 1.
    cases.push(Case {
        also_warns: vec!["times the distance to the farthest mesh"],
        ..with_ssao("radius 1000", &[], |s| s.radius = 1e3)
    });
    // Below half a pixel at the near plane (0 and -1 clamp to Ssao::MIN_RADIUS): the
    // AO view is uniformly 1, and says why.
    for (r, warns) in [(1e-6, &[][..]), (0.0, radius), (-1.0, radius)] {
        cases.push(Case {
            also_warns: vec!["pixels even at the near plane"],
            visible: false,
            ..with_ssao(&format!("radius {r}"), warns, |s| s.radius = r)
        });
    }
    let intensity: Warns = &["Ssao::intensity"];
    for (i, warns) in [
        (0.01, &[][..]),
        (0.0, intensity),
        (0.5, &[]),
        (4.0, &[]),
        (1e6, &[]),
        (NAN, intensity),
        (-1.0, intensity),
    ] {
        cases.push(with_ssao(&format!("intensity {i}"), warns, |s| {
            s.intensity = i
        }));
    }
    let bias: Warns = &["Ssao::bias"];
    for (b, warns) in [
        (0.0, &[][..]),
        (1.0, &[]),
        (2.0, bias),
        (NAN, bias),
        (-0.1, bias),
    ] {
        cases.push(with_ssao(&format!("bias {b}"), warns, |s| s.bias = b));
    }
    let thickness: Warns = &["Ssao::thickness"];
    for (t, warns) in [
        (Ssao::MIN_THICKNESS, &[][..]),
        (Ssao::MAX_THICKNESS, &[]),
        (0.0, thickness),
        (1e9, thickness),
        (NAN, thickness),
    ] {
        cases.push(with_ssao(&format!("thickness {t}"), warns, |s| {
            s.thickness = t
        }));
    }
    let samples: Warns = &["Ssao::method.samples"];
    for (n, warns) in [
        (0, samples),
        (1, &[]),
        (7, &[]),
        (256, &[]),
        (1000, samples),
    ] {
        cases.push(with_ssao(&format!("samples {n}"), warns, |s| {
            s.method = AoMethod::hemisphere(n)
        }));
    }
    for (name, ssao) in Ssao::PRESETS {
        cases.push(with_ssao(&format!("preset {name}"), &[], |s| *s = ssao));
    }
    cases
}

/// TemporalAo's (with the blurred AO shown): frames in `1..=64`, the depth tolerance in
/// `1e-4..=1`.
fn temporal_cases() -> Vec<Case> {
    let frames: Warns = &["TemporalAo::max_frames"];
    let tolerance: Warns = &["TemporalAo::depth_tolerance"];
    [
        ("temporal default", 8, 0.02, &[][..]),
        ("temporal frames 0", 0, 0.02, frames),
        ("temporal frames 1", 1, 0.02, &[]),
        ("temporal frames 1000", 1000, 0.02, frames),
        ("temporal tolerance NaN", 8, NAN, tolerance),
        ("temporal tolerance -1", 8, -1.0, tolerance),
        ("temporal tolerance 5", 8, 5.0, tolerance),
    ]
    .into_iter()
    .map(|(name, max_frames, depth_tolerance, warns)| Case {
        temporal: Some(TemporalAo {
            max_frames,
            depth_tolerance,
        }),
        ..with_ssao(name, warns, |_| {})
    })
    .collect()
}

/// AoMethod's: the horizon method's directions in `1..=16`, its steps in `1..=32`.
fn method_cases() -> Vec<Case> {
    [
        (0, 4, &["Ssao::method.directions"][..]),
        (1, 1, &[]),
        (4, 8, &[]),
        (16, 32, &[]),
        (99, 0, &["Ssao::method.directions", "Ssao::method.steps"]),
    ]
    .into_iter()
    .map(|(directions, steps, warns)| {
        with_ssao(&format!("horizon {directions}x{steps}"), warns, |s| {
            s.method = AoMethod::horizon(directions, steps)
        })
    })
    .collect()
}

/// AoBlur's, each at full and half resolution: the bilateral radius in `1..=16`, the
/// sigmas above 0 (a finite one at or below it clamps to `AoBlur::MIN_SIGMA`), the
/// normal sigma at most 2 (the largest difference of unit normals).
fn blur_cases() -> Vec<Case> {
    let bilateral = |radius, depth_sigma, normal_sigma| AoBlur::Bilateral {
        radius,
        depth_sigma,
        normal_sigma,
    };
    let radius: Warns = &["Ssao::blur.radius"];
    let sigmas: Warns = &["Ssao::blur.depth_sigma", "Ssao::blur.normal_sigma"];
    let normal: Warns = &["Ssao::blur.normal_sigma"];
    let mut cases = Vec::new();
    for (name, blur, warns) in [
        ("blur none", AoBlur::None, &[][..]),
        ("blur bilateral", AoBlur::bilateral(), &[]),
        ("blur radius 0", bilateral(0, 0.05, 0.4), radius),
        ("blur radius 16", bilateral(16, 0.05, 0.4), &[]),
        ("blur sigmas nan", bilateral(4, NAN, NAN), sigmas),
        ("blur sigmas 0", bilateral(4, 0.0, 0.0), sigmas),
        // The depth sigma has no upper bound; an infinite normal sigma is no number.
        ("blur sigmas huge", bilateral(4, 1e30, INF), normal),
    ] {
        cases.push(with_ssao(name, warns, |s| s.blur = blur));
        cases.push(with_ssao(&format!("{name}, half resolution"), warns, |s| {
            (s.blur, s.resolution) = (blur, AoResolution::Half)
        }));
    }
    cases
}

/// The three line classes of an `Outlines` that has them all (the default's).
fn classes(o: &mut Outlines) -> (&mut SilhouetteStyle, &mut CreaseStyle, &mut CreaseStyle) {
    let (Some(s), Some(r), Some(v)) = (&mut o.silhouette, &mut o.ridge, &mut o.valley) else {
        panic!("a case's Outlines lacks a class");
    };
    (s, r, v)
}

/// Outlines': widths in `0.1..=64` pixels (`Outlines::MIN_WIDTH`; a class without
/// lines is `None`), the depth threshold in `0..=10`, angles in `0..=180`; line colours
/// may be HDR, a NaN channel is wrong and alpha is at most 1.
fn outline_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    let widths: Warns = &[
        "Outlines::silhouette.width",
        "Outlines::ridge.width",
        "Outlines::valley.width",
    ];
    for (width, warns) in [
        (0.1, &[][..]),
        (64.0, &[]),
        (0.0, widths),
        (1e6, widths),
        (NAN, widths),
        (-1.0, widths),
    ] {
        cases.push(Case {
            // Lines 64 pixels wide cover all of a 48x40 image.
            visible: width.is_nan() || width < 64.0,
            ..with_outlines(&format!("widths {width}"), warns, |o| {
                let (s, r, v) = classes(o);
                (s.width, r.width, v.width) = (width, width, width);
            })
        });
    }
    let threshold: Warns = &["Outlines::silhouette.depth_threshold"];
    for (t, warns) in [
        (0.0, &[][..]),
        (10.0, &[]),
        (NAN, threshold),
        (INF, threshold),
        (-1.0, threshold),
    ] {
        cases.push(with_outlines(&format!("depth threshold {t}"), warns, |o| {
            classes(o).0.depth_threshold = t;
        }));
    }
    let angles: Warns = &[
        "Outlines::ridge.angle_degrees",
        "Outlines::valley.angle_degrees",
    ];
    for (a, warns) in [(0.0, &[][..]), (180.0, &[]), (400.0, angles), (NAN, angles)] {
        cases.push(with_outlines(&format!("crease angles {a}"), warns, |o| {
            let (_, r, v) = classes(o);
            (r.angle_degrees, v.angle_degrees) = (a, a)
        }));
    }
    // The silhouette's colour, then the ridge's on an HDR camera; whether it is wrong.
    let rgba = Color::linear_rgba;
    for (name, color, wrong) in [
        ("line colour nan", rgba(NAN, 0.0, 0.0, 1.0), true),
        ("line colour hdr", rgba(5.0, 0.0, 0.0, 1.0), false),
        ("line colour alpha 2", rgba(0.0, 0.0, 0.0, 2.0), true),
        ("line colour transparent", Color::NONE, false),
    ] {
        let warns = |field: Warns| if wrong { field } else { &[] };
        let silhouette = warns(&["Outlines::silhouette.color"]);
        cases.push(with_outlines(name, silhouette, |o| {
            classes(o).0.color = color
        }));
        let ridge = warns(&["Outlines::ridge.color"]);
        cases.push(Case {
            hdr: true,
            ..with_outlines(&format!("{name}, hdr"), ridge, |o| {
                classes(o).1.color = color
            })
        });
    }
    cases.push(with_outlines("lines off", &[], |o| {
        (o.silhouette, o.ridge, o.valley) = (None, None, None);
    }));
    cases
}

/// ToonShading's: bands in `1..=16`, band smoothness in `0..=8`, texture levels in
/// `1..=64` (`ToonShading::MAX_TEXTURE_LEVELS`) or none, specular size and rim width in
/// `0.01..=1` (`ToonShading::MIN_HIGHLIGHT`; none is `None`);
/// colours may be HDR, a NaN channel is wrong.
fn toon_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    let bands: Warns = &["ToonShading::bands"];
    for (b, warns) in [(0, bands), (1, &[][..]), (16, &[]), (99, bands)] {
        cases.push(with_toon(&format!("bands {b}"), warns, |t| t.bands = b));
    }
    let smooth: Warns = &["ToonShading::band_smoothness"];
    for (s, warns) in [(0.0, &[][..]), (8.0, &[]), (NAN, smooth), (100.0, smooth)] {
        let name = format!("band smoothness {s}");
        cases.push(with_toon(&name, warns, |t| t.band_smoothness = s));
    }
    let levels: Warns = &["ToonShading::texture_levels"];
    for (n, warns) in [
        (None, &[][..]),
        (Some(1), &[]),
        (Some(64), &[]),
        (Some(0), levels),
        (Some(1000), levels),
    ] {
        let name = format!("texture levels {n:?}");
        cases.push(with_toon(&name, warns, |t| t.texture_levels = n));
    }
    let colours = &[
        "ToonShading::shadow_color",
        "ToonShading::specular.color",
        "ToonShading::rim.color",
    ];
    let highlight = |color, size| Some(ToonHighlight { color, size });
    let rim = |color, width| Some(ToonRim { color, width });
    cases.push(with_toon("toon colours nan", colours, |t| {
        let bad = Color::linear_rgb(NAN, 1.0, 0.0);
        t.shadow_color = bad;
        (t.specular, t.rim) = (highlight(bad, 0.1), rim(bad, 0.2));
    }));
    let extremes = &["ToonShading::specular.size", "ToonShading::rim.width"];
    cases.push(with_toon("specular and rim extremes", extremes, |t| {
        (t.specular, t.rim) = (highlight(Color::WHITE, NAN), rim(Color::WHITE, INF));
    }));
    let size = &["ToonShading::specular.size"];
    cases.push(with_toon("specular size -1", size, |t| {
        t.specular = highlight(Color::WHITE, -1.0)
    }));
    cases.push(with_toon("specular and rim at their least", &[], |t| {
        let least = ToonShading::MIN_HIGHLIGHT;
        (t.specular, t.rim) = (highlight(Color::WHITE, least), rim(Color::WHITE, least));
    }));
    cases
}

/// ToonLight's: a band override in `1..=16`, the shadow strength in `0..=1`.
fn light_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    let bands = &["ToonLight::bands"];
    for (name, b) in [("light bands 0", Some(0)), ("light bands 99", Some(99))] {
        cases.push(with_light(name, bands, |l| l.bands = b));
    }
    let strength = &["ToonLight::shadow_strength"];
    for s in [NAN, -1.0, 2.0] {
        let name = format!("shadow strength {s}");
        cases.push(with_light(&name, strength, |l| l.shadow_strength = s));
    }
    cases.push(with_light("light smooth", &[], |l| l.banded = false));
    cases
}

/// The camera's, with every setting of ours in range.
fn camera_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    for near in [1e-6, 1e-4, 10.0] {
        cases.push(case(format!("near {near}"), |c| {
            c.near = near;
            // A near plane of 10 clips most of the scene.
            c.visible = near < 1.0;
        }));
    }
    cases.push(case("far floor at 1e6", |c| c.far_floor = true));
    for height in [1e-4, 1.0, 1e4] {
        cases.push(case(format!("orthographic {height}"), |c| {
            c.orthographic = Some(height);
            // 1e-4 units across sees one flat patch of one face; 1e4 units across
            // shrinks the 20-unit scene below a pixel.
            c.visible = height == 1.0;
            // At 1e4 units across, a radius of 0.5 is far below a pixel.
            if height > 1e3 {
                c.also_warns = vec!["pixels even at the near plane"];
            }
        }));
    }
    for size in [
        UVec2::new(1, 1),
        UVec2::new(1, 4096),
        UVec2::new(4096, 1),
        UVec2::new(3, 1000),
    ] {
        cases.push(case(format!("target {size}"), |c| {
            (c.size, c.visible) = (size, false)
        }));
    }
    cases.push(case("hdr", |c| c.hdr = true));
    cases.push(case("viewport", |c| c.viewport = true));
    for lights in [1, 300] {
        let name = format!("{lights} extra point lights");
        cases.push(case(name, |c| c.extra_lights = lights));
    }
    cases.push(case("no light at all", |c| c.sun = false));
    cases.push(case("degenerate and NaN triangles", |c| {
        c.degenerate_mesh = true
    }));
    for mode in NprDebugView::ALL {
        cases.push(case(format!("debug view {mode:?}"), |c| {
            c.debug_view = mode;
            if mode == NprDebugView::BevySsao {
                c.also_warns = vec!["NprDebugView::BevySsao shows a buffer"];
            }
        }));
    }
    cases
}

/// The horizon method where the camera is extreme: its own depth reconstruction and
/// screen-space radius, at the near planes, orthographic scales and targets of
/// `camera`.
fn horizon_camera_cases(camera: &[Case]) -> Vec<Case> {
    let horizon = Ssao {
        method: AoMethod::horizon(4, 8),
        ..Ssao::high()
    };
    camera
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
        .collect()
}

fn cases() -> Vec<Case> {
    let camera = camera_cases();
    let horizon = horizon_camera_cases(&camera);
    let mut cases: Vec<Case> = [
        ssao_cases(),
        temporal_cases(),
        method_cases(),
        blur_cases(),
        outline_cases(),
        toon_cases(),
        light_cases(),
        camera,
        horizon,
    ]
    .concat();
    cases.push(case("nothing of ours", |c| {
        (c.ssao, c.outlines) = (None, None)
    }));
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

/// The warnings a case must give: one per field in [`Case::warns`], in the format of
/// `warn_invalid` (and `warn_invalid_toon_materials`), and its `also_warns`.
fn expected_warnings(case: &Case) -> Vec<String> {
    let fields = case.warns.iter().map(|f| format!("{f} is out of range"));
    let others = case.also_warns.iter().map(|w| w.to_string());
    fields.chain(others).collect()
}

/// Marks what a case spawned, for it to be despawned before the next case.
#[derive(Component)]
struct CaseEntity;

/// Renders one case in the sweep's app (one app for every case, so each pipeline
/// compiles once; the cases' own entities are despawned before the next one, which
/// also checks that a case leaves nothing that changes the next one's warnings or
/// pixels).
fn render_case(renderer: &mut HeadlessRenderer, case: &Case) -> (Vec<Vec4>, Vec<String>) {
    let _gpu = gpu_lock();
    let _ = take_warnings();
    renderer.resize(case.size);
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
    world.spawn((
        CaseEntity,
        Mesh3d(floor.clone()),
        MeshMaterial3d(material.clone()),
    ));
    world.spawn((
        CaseEntity,
        Mesh3d(cube),
        MeshMaterial3d(material.clone()),
        Transform::from_xyz(0.0, 0.5, 0.0),
    ));
    if case.far_floor {
        world.spawn((
            CaseEntity,
            Mesh3d(floor),
            MeshMaterial3d(material.clone()),
            Transform::from_xyz(0.0, -10.0, -1e6).with_scale(Vec3::splat(1e4)),
        ));
    }
    if case.degenerate_mesh {
        let mesh = world.resource_mut::<Assets<Mesh>>().add(degenerate_mesh());
        world.spawn((CaseEntity, Mesh3d(mesh), MeshMaterial3d(material.clone())));
    }
    if case.sun {
        world.spawn((
            CaseEntity,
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
            CaseEntity,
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
        CaseEntity,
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
    let world = renderer.app_mut().world_mut();
    let spawned: Vec<Entity> = world
        .query_filtered::<Entity, With<CaseEntity>>()
        .iter(world)
        .collect();
    for entity in spawned {
        world.despawn(entity);
    }
    (frame.floats.expect("a float target"), ours)
}

#[test]
fn every_extreme_configuration_renders_finite_and_warns_exactly() {
    let cases = cases();
    assert!(cases.len() >= 80, "{} configurations", cases.len());
    let mut renderer = renderer(SIZE).with_float_target();
    renderer.app_mut().add_plugins(NprPlugin);
    let mut table = Vec::new();
    for case in &cases {
        let (floats, warnings) = render_case(&mut renderer, case);
        // The shared target took this case's size.
        let pixels = (case.size.x * case.size.y) as usize;
        assert_eq!(floats.len(), pixels, "{}: frame size", case.name);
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
