//! Measuring the points: what each point runs ([`Method`]), the list of them (both of
//! our estimators, [`AoMethod::Hemisphere`] and [`AoMethod::Horizon`]), and for every
//! scene a headless renderer that times each point's AO passes and compares its
//! AO buffer with the ray-traced reference.

use bevy::{pbr::ScreenSpaceAmbientOcclusionQualityLevel, prelude::*};
use bevy_npr_ssao::{
    headless::{Frame, HeadlessRenderer},
    prelude::*,
};
use indicatif::ProgressBar;

use crate::ao_error::{self, AoError, compare_with_edges};
use crate::ao_reference::{RayScene, ReferenceAo, camera_rays};
use crate::ao_scenes::AoScene;
use crate::ao_timing::{BEVY_AO_SPANS, OUR_AO_SPANS, time_ao_passes, use_bevy, use_ours};

/// The main sweep runs at Bevy's fixed radius, so every point is compared with the
/// same reference.
pub const BEVY_RADIUS: f32 = crate::ao_reference::BEVY_SSAO_RADIUS;
/// The edge RMSE's band: pixels (of the lattice the error is measured on) within this
/// many of a depth discontinuity.
pub const EDGE_BAND: i32 = 3;

/// Bevy's SSAO quality levels by the names the CSV and the plot give them: one table,
/// so that reading a CSV back yields the same `&'static str` the sweep wrote.
pub const BEVY_QUALITIES: [(&str, ScreenSpaceAmbientOcclusionQualityLevel); 4] = [
    ("Low", ScreenSpaceAmbientOcclusionQualityLevel::Low),
    ("Medium", ScreenSpaceAmbientOcclusionQualityLevel::Medium),
    ("High", ScreenSpaceAmbientOcclusionQualityLevel::High),
    ("Ultra", ScreenSpaceAmbientOcclusionQualityLevel::Ultra),
];

/// What one measured point ran.
#[derive(Clone, Debug)]
pub enum Method {
    /// Our SSAO; `preset` is the name in `Ssao::PRESETS` it was made from, if any;
    /// `temporal`: with `TemporalAo::default()` (measured after its history filled).
    Ours {
        ssao: Ssao,
        preset: Option<&'static str>,
        temporal: bool,
    },
    /// Bevy's SSAO at one quality level, with its name from [`BEVY_QUALITIES`].
    Bevy(&'static str, ScreenSpaceAmbientOcclusionQualityLevel),
}

impl Method {
    /// A point of our grid: `ssao` alone, no preset, no accumulation.
    pub fn grid(ssao: Ssao) -> Self {
        Method::Ours {
            ssao,
            preset: None,
            temporal: false,
        }
    }

    /// The AO radius the point ran at (and its reference was cast with).
    pub fn radius(&self) -> f32 {
        match self {
            Method::Ours { ssao, .. } => ssao.radius,
            Method::Bevy(..) => BEVY_RADIUS,
        }
    }

    /// The curve this point belongs to in the plot.
    pub fn family(&self) -> String {
        match self {
            Method::Ours { ssao, temporal, .. } => {
                let family = family_name(ssao.method, ssao.resolution, ssao.blur);
                if *temporal {
                    format!("{family}, temporal")
                } else {
                    family
                }
            }
            Method::Bevy(..) => "Bevy".into(),
        }
    }

    /// Whether the point ran with `TemporalAo`.
    pub fn temporal(&self) -> bool {
        matches!(self, Method::Ours { temporal: true, .. })
    }

    /// The name of the point in the CSV, the table and the progress bar.
    pub fn label(&self) -> String {
        match self {
            Method::Ours {
                ssao,
                preset,
                temporal,
            } => {
                let label = preset.map_or_else(
                    || match ssao.method {
                        AoMethod::Hemisphere { .. } => format!("ours {}", cost_name(ssao)),
                        AoMethod::Horizon { .. } => cost_name(ssao),
                    },
                    |p| format!("Ssao::{p}()"),
                );
                if *temporal {
                    format!("{label} + temporal")
                } else {
                    label
                }
            }
            Method::Bevy(name, _) => format!("Bevy {name}"),
        }
    }

    /// The file name (without the scene) of the error images written for this point:
    /// our presets (with or without accumulation) and Bevy High; `None` for the rest.
    pub fn image_name(&self) -> Option<String> {
        match self {
            Method::Ours {
                preset: Some(preset),
                temporal,
                ..
            } => Some(if *temporal {
                format!("{preset}_temporal")
            } else {
                preset.to_string()
            }),
            Method::Bevy("High", _) => Some("bevy_high".into()),
            // `high()`'s estimator at every resolution and blur (`high_pass_by_pass`).
            Method::Ours {
                ssao,
                preset: None,
                temporal: false,
            } if ssao.method == Ssao::high().method && ssao.radius == BEVY_RADIUS => Some(format!(
                "horizon_4x4_{:?}_{}",
                ssao.resolution,
                blur_name(ssao.blur).replace(' ', "_")
            )),
            _ => None,
        }
    }
}

/// The plot's name for the curve of one estimator, resolution and blur: "Full, box"
/// for the hemisphere, "Horizon Full, box" for the horizon. Only `method`'s variant
/// matters, not its counts: a curve runs along the counts.
pub fn family_name(method: AoMethod, resolution: AoResolution, blur: AoBlur) -> String {
    let estimator = match method {
        AoMethod::Hemisphere { .. } => "",
        AoMethod::Horizon { .. } => "Horizon ",
    };
    format!("{estimator}{resolution:?}, {}", blur_name(blur))
}

/// The estimator's name in the CSV's `estimator` column.
pub fn estimator_name(method: AoMethod) -> &'static str {
    match method {
        AoMethod::Hemisphere { .. } => "hemisphere",
        AoMethod::Horizon { .. } => "horizon",
    }
}

/// The point's counts as the table and the labels print them: "32 spp" for the
/// hemisphere, "horizon 4x8" (directions x steps) for the horizon.
pub fn cost_name(ssao: &Ssao) -> String {
    match ssao.method {
        AoMethod::Hemisphere { samples } => format!("{samples} spp"),
        AoMethod::Horizon { directions, steps } if ssao.thickness == Ssao::high().thickness => {
            format!("horizon {directions}x{steps}")
        }
        AoMethod::Horizon { directions, steps } => {
            format!("horizon {directions}x{steps} thickness {}", ssao.thickness)
        }
    }
}

/// The blur's name in the CSV, the table and the plot.
pub fn blur_name(blur: AoBlur) -> &'static str {
    match blur {
        AoBlur::None => "no blur",
        AoBlur::Box => "box",
        AoBlur::Bilateral { .. } => "bilateral",
    }
}

/// One row of the results.
#[derive(Clone, Debug)]
pub struct Point {
    /// The `AoScene` name.
    pub scene: String,
    pub method: Method,
    /// Mean GPU milliseconds of the AO passes.
    pub gpu_ms: f64,
    pub error: AoError,
    /// On the Pareto front of our grid in this scene (see [`mark_pareto_front`]).
    pub on_front: bool,
}

impl Point {
    /// Our settings of the point; only for our points.
    pub fn ours(&self) -> Ssao {
        match self.method {
            Method::Ours { ssao, .. } => ssao,
            Method::Bevy(..) => unreachable!("only our points"),
        }
    }

    /// Whether the point is on one of our grids at Bevy's radius, of either estimator
    /// (not a preset, not the radius or thickness sweep, not Bevy's): the points the front and the
    /// "cheapest as accurate" columns choose from.
    pub fn is_grid_point(&self) -> bool {
        matches!(self.method, Method::Ours { preset: None, ssao, .. }
            if ssao.radius == BEVY_RADIUS && ssao.thickness == Ssao::high().thickness)
    }
}

/// The horizon grid's (directions, steps) of the full sweep, from 4 to 128 reads a
/// pixel.
const HORIZON_COUNTS: [(u32, u32); 10] = [
    (1, 2),
    (1, 4),
    (2, 2),
    (2, 4),
    (2, 8),
    (3, 4),
    (4, 4),
    (4, 8),
    (6, 6),
    (8, 8),
];

/// The horizon grid's (directions, steps) of the quick sweep.
const HORIZON_COUNTS_QUICK: [(u32, u32); 2] = [(2, 4), (4, 8)];

/// Our presets at Bevy's radius and Bevy's four levels: the points of the sweep at a
/// large image size.
pub fn presets() -> Vec<Method> {
    let mut methods = our_presets();
    methods.extend(high_pass_by_pass());
    methods.extend(BEVY_QUALITIES.map(|(name, quality)| Method::Bevy(name, quality)));
    methods
}

/// `Ssao::high()`'s estimator with one pass changed at a time (no blur; full
/// resolution; both), so the error images tell which pass makes an artifact: the
/// estimator, the half resolution and its upsampling, or the blur.
fn high_pass_by_pass() -> Vec<Method> {
    let high = Ssao {
        radius: BEVY_RADIUS,
        intensity: 1.0,
        ..Ssao::high()
    };
    [
        (AoResolution::Half, AoBlur::None),
        (AoResolution::Full, high.blur),
        (AoResolution::Full, AoBlur::None),
    ]
    .map(|(resolution, blur)| {
        Method::grid(Ssao {
            resolution,
            blur,
            ..high
        })
    })
    .into()
}

/// Our presets at Bevy's radius, intensity 1 (the estimator itself is measured).
fn our_presets() -> Vec<Method> {
    Ssao::PRESETS
        .into_iter()
        .map(|(name, preset)| Method::Ours {
            ssao: Ssao {
                radius: BEVY_RADIUS,
                intensity: 1.0,
                ..preset
            },
            preset: Some(name),
            temporal: false,
        })
        .collect()
}

/// The points of the sweep: a grid of each estimator at Bevy's radius, a radius sweep,
/// our presets.
pub fn sweep(quick: bool) -> Vec<Method> {
    let samples: &[u32] = if quick {
        &[4, 32]
    } else {
        &[1, 2, 4, 8, 16, 32, 64, 128]
    };
    let horizon_counts: &[(u32, u32)] = if quick {
        &HORIZON_COUNTS_QUICK
    } else {
        &HORIZON_COUNTS
    };
    let blurs: &[AoBlur] = if quick {
        &[AoBlur::None, AoBlur::bilateral()]
    } else {
        &[AoBlur::None, AoBlur::Box, AoBlur::bilateral()]
    };
    // The estimator itself is measured: no artistic exponent.
    let base = Ssao {
        radius: BEVY_RADIUS,
        intensity: 1.0,
        method: AoMethod::hemisphere(32),
        ..Ssao::high()
    };
    // Each estimator's grid over resolutions and blurs: the hemisphere's first, then
    // the horizon's.
    let hemisphere = samples.iter().map(|&samples| Ssao {
        method: AoMethod::hemisphere(samples),
        ..base
    });
    let horizon = horizon_counts.iter().map(|&(directions, steps)| Ssao {
        method: AoMethod::horizon(directions, steps),
        ..base
    });
    let mut methods = Vec::new();
    for grid in [hemisphere.collect::<Vec<_>>(), horizon.collect()] {
        for resolution in [AoResolution::Full, AoResolution::Half] {
            for &blur in blurs {
                for &estimator in &grid {
                    methods.push(Method::grid(Ssao {
                        resolution,
                        blur,
                        ..estimator
                    }));
                }
            }
        }
    }
    if !quick {
        for radius in [0.25, 0.5, 1.0] {
            let ssao = Ssao { radius, ..base };
            methods.push(Method::grid(ssao));
        }
        // The horizon's thickness about `high()`'s estimator (its 2 is in the grid).
        for thickness in [0.25, 0.5, 1.0, 4.0] {
            let ssao = Ssao {
                thickness,
                method: Ssao::high().method,
                ..base
            };
            methods.push(Method::grid(ssao));
        }
    }
    methods.extend(our_presets());
    // Temporal accumulation: few samples a frame, turned and averaged over 8 frames,
    // on the box blur (the presets' blur).
    let temporal_counts: &[AoMethod] = if quick {
        &[AoMethod::hemisphere(8), AoMethod::horizon(2, 4)]
    } else {
        &[
            AoMethod::hemisphere(4),
            AoMethod::hemisphere(8),
            AoMethod::hemisphere(16),
            AoMethod::horizon(1, 4),
            AoMethod::horizon(2, 4),
            AoMethod::horizon(4, 8),
        ]
    };
    for resolution in [AoResolution::Full, AoResolution::Half] {
        for &method in temporal_counts {
            let ssao = Ssao {
                method,
                resolution,
                blur: AoBlur::Box,
                ..base
            };
            methods.push(Method::Ours {
                ssao,
                preset: None,
                temporal: true,
            });
        }
    }
    methods.extend(BEVY_QUALITIES.map(|(name, quality)| Method::Bevy(name, quality)));
    methods
}

/// A headless renderer showing one scene through one camera.
struct Bench {
    renderer: HeadlessRenderer,
    camera: Entity,
    frames: u32,
}

impl Bench {
    fn new(scene: &AoScene, size: UVec2, frames: u32) -> Self {
        let mut renderer = HeadlessRenderer::with_plugins(size, |plugins| {
            plugins.disable::<bevy::winit::WinitPlugin>()
        });
        renderer
            .app_mut()
            .add_plugins((NprPlugin, bevy::render::diagnostic::RenderDiagnosticsPlugin));
        let target = renderer.target();
        let camera = scene.spawn_with_camera(renderer.app_mut().world_mut(), target);
        Self {
            renderer,
            camera,
            frames,
        }
    }

    fn world(&mut self) -> &mut World {
        self.renderer.app_mut().world_mut()
    }

    /// Switches the camera to `method` showing `view`, renders a settled frame.
    fn show(&mut self, method: &Method, view: NprDebugView) -> Frame {
        let camera = self.camera;
        let mut entity = self.world().entity_mut(camera);
        match method {
            Method::Ours { ssao, temporal, .. } => {
                use_ours(&mut entity, *ssao, *temporal);
                entity.insert(view);
            }
            Method::Bevy(_, quality) => {
                use_bevy(&mut entity, *quality);
                entity.insert(NprDebugView::BevySsao);
            }
        }
        self.renderer
            .render()
            .unwrap_or_else(|e| panic!("render: {e}"))
    }

    /// Mean GPU milliseconds of the AO passes of `method` over the timed frames.
    fn time(&mut self, method: &Method) -> f64 {
        let spans: &[&str] = match method {
            Method::Ours { .. } => &OUR_AO_SPANS,
            Method::Bevy(..) => &BEVY_AO_SPANS,
        };
        time_ao_passes(&mut self.renderer, self.frames, spans)
    }
}

/// Measures every method on `scene` at `size`, timing `frames` frames each; writes
/// the reference, `Ssao::high()` and Bevy High side by side to
/// `out/tradeoff_<scene>.png`.
///
/// With `stride > 1` the error is measured on a lattice: every `stride`-th pixel of
/// every `stride`-th row (the reference is cast there only, and the GPU's image is
/// read there), so a large image costs the ray tracer no more than a small one.
pub fn run_scene(
    scene: &AoScene,
    run: &Run,
    methods: &[Method],
    progress: &ProgressBar,
) -> Vec<Point> {
    let Run {
        size,
        stride,
        frames,
        out,
        reference_cache,
    } = *run;
    let mut bench = Bench::new(scene, size, frames);
    let lattice = Lattice::new(size, stride);
    // The GPU's view depth, to mask pixels where it and the reference see different
    // surfaces.
    let depth_ssao = ao_error::depth_view_ssao();
    let depth_frame = bench.show(&Method::grid(depth_ssao), NprDebugView::Depth);
    let gpu_depths = lattice.pick(&ao_error::depths_from_debug_view(&depth_frame.rgba));
    let same_surface = ao_error::same_surface(&gpu_depths);

    let camera = bench.camera;
    let world = bench.world();
    let ray_scene = RayScene::from_world(world);
    let rays = lattice.pick(&camera_rays(world, camera, size));
    let size = lattice.size;

    let mut references: Vec<(f32, ReferenceAo, Vec<bool>, Vec<bool>)> = Vec::new();
    let errors = out.join("errors");
    std::fs::create_dir_all(&errors).expect("create the error images' folder");
    let mut points = Vec::new();
    // Reference, Ssao::high() and Bevy High side by side, to look at.
    let mut strip: Vec<(&'static str, Vec<f32>)> = Vec::new();
    for method in methods {
        let radius = method.radius();
        if !references.iter().any(|(r, ..)| *r == radius) {
            progress.set_message(format!(
                "{}: reference AO at radius {radius:.3}",
                scene.name
            ));
            let cached = reference_cache.map(|dir| {
                dir.join(format!(
                    "{}_{}x{}_stride{stride}_radius{radius:.4}_{}tris.bin",
                    scene.name,
                    size.x,
                    size.y,
                    ray_scene.len()
                ))
            });
            let reference = cached
                .as_deref()
                .and_then(|path| read_reference(path, size))
                .unwrap_or_else(|| {
                    let reference = ReferenceAo::compute(&ray_scene, size, &rays, radius);
                    if let Some(path) = &cached {
                        write_reference(&reference, path);
                    }
                    reference
                });
            let mask = reference.mask(&same_surface);
            let line = format!(
                "{}: reference at radius {radius:.3}: {} triangles, {:.1} M rays, max standard error {:.4}, {} of {} pixels compared",
                scene.name,
                ray_scene.len(),
                reference.rays as f64 / 1e6,
                reference.max_std_error(),
                mask.iter().filter(|&&m| m).count(),
                mask.len()
            );
            progress.suspend(|| eprintln!("{line}"));
            let band = reference.edge_band(EDGE_BAND);
            references.push((radius, reference, mask, band));
        }
        let (_, reference, mask, band) = references.iter().find(|(r, ..)| *r == radius).unwrap();
        progress.set_message(format!("{}: {}", scene.name, method.label()));
        let values = lattice.pick(&bench.show(method, NprDebugView::BlurredAo).values());
        let gpu_ms = bench.time(method);
        let error = compare_with_edges(&reference.ao, &values, mask, band, size.x as usize);
        if let Some(name) = method.image_name() {
            write_error_images(
                &reference.ao,
                &values,
                mask,
                size,
                &errors.join(format!("{}_{name}.png", scene.name)),
            );
        }
        if radius == BEVY_RADIUS && strip.is_empty() {
            strip.push((
                "reference",
                reference
                    .ao
                    .iter()
                    .map(|a| if a.is_nan() { 1.0 } else { *a })
                    .collect(),
            ));
        }
        match method {
            Method::Ours {
                preset: Some("high"),
                ..
            } => strip.push(("Ssao::high()", values.clone())),
            Method::Bevy("High", _) => strip.push(("Bevy High", values.clone())),
            _ => {}
        }
        points.push(Point {
            scene: scene.name.to_string(),
            method: method.clone(),
            gpu_ms,
            error,
            on_front: false,
        });
        progress.inc(1);
    }
    mark_pareto_front(&mut points);
    write_strip(
        &strip,
        size,
        &out.join(format!("tradeoff_{}.png", scene.name)),
    );
    points
}

/// A reference written by [`write_reference`], if `path` holds one of `size`.
fn read_reference(path: &std::path::Path, size: UVec2) -> Option<ReferenceAo> {
    let bytes = std::fs::read(path).ok()?;
    let pixels = (size.x * size.y) as usize;
    if bytes.len() != 8 + 3 * 4 * pixels {
        return None;
    }
    let rays = u64::from_le_bytes(bytes[..8].try_into().ok()?);
    let floats: Vec<f32> = bytes[8..]
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect();
    Some(ReferenceAo {
        size,
        ao: floats[..pixels].to_vec(),
        std_error: floats[pixels..2 * pixels].to_vec(),
        depth: floats[2 * pixels..].to_vec(),
        rays,
    })
}

/// Writes a reference for [`read_reference`]: the ray count, then the AO, the standard
/// errors and the depths as little-endian floats. The file name carries what it
/// depends on (scene, size, stride, radius, triangle count); delete the folder after
/// changing a scene's camera or the reference's ray tracer.
fn write_reference(reference: &ReferenceAo, path: &std::path::Path) {
    let mut bytes = reference.rays.to_le_bytes().to_vec();
    for value in reference
        .ao
        .iter()
        .chain(&reference.std_error)
        .chain(&reference.depth)
    {
        bytes.extend(value.to_le_bytes());
    }
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).expect("create the reference cache");
    }
    std::fs::write(path, bytes).expect("write the reference cache");
}

/// How every scene of a run is measured and where its results go.
#[derive(Clone, Copy)]
pub struct Run<'a> {
    /// Image size.
    pub size: UVec2,
    /// Every how many pixels and rows the error is measured (see [`run_scene`]).
    pub stride: u32,
    /// Frames timed per point.
    pub frames: u32,
    /// Where the error images and strips go.
    pub out: &'a std::path::Path,
    /// Where the references are kept for later runs, if anywhere.
    pub reference_cache: Option<&'a std::path::Path>,
}

/// Every `stride`-th pixel of every `stride`-th row of an image of `full` pixels.
struct Lattice {
    full: UVec2,
    stride: u32,
    /// The lattice's own size.
    size: UVec2,
}

impl Lattice {
    fn new(full: UVec2, stride: u32) -> Self {
        let stride = stride.max(1);
        Self {
            full,
            stride,
            size: (full + UVec2::splat(stride - 1)) / stride,
        }
    }

    /// The lattice's pixels of a row-major image of `full` pixels.
    fn pick<T: Clone>(&self, image: &[T]) -> Vec<T> {
        assert_eq!(image.len(), (self.full.x * self.full.y) as usize);
        (0..self.size.y)
            .flat_map(|y| (0..self.size.x).map(move |x| (x, y)))
            .map(|(x, y)| image[(y * self.stride * self.full.x + x * self.stride) as usize].clone())
            .collect()
    }
}

/// The reference, the estimate and their signed difference side by side: grey levels
/// = AO; the difference red where the estimate is lighter than the reference, blue
/// where darker, full at 0.25, black where not compared (sky, another surface, a
/// depth discontinuity).
fn write_error_images(
    reference: &[f32],
    estimate: &[f32],
    mask: &[bool],
    size: UVec2,
    path: &std::path::Path,
) {
    let mut strip = image::RgbImage::new(size.x * 3, size.y);
    let grey = |v: f32| {
        let g = (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        image::Rgb([g, g, g])
    };
    for (j, (&r, &e)) in reference.iter().zip(estimate).enumerate() {
        let (x, y) = (j as u32 % size.x, j as u32 / size.x);
        strip.put_pixel(x, y, grey(if r.is_nan() { 1.0 } else { r }));
        strip.put_pixel(size.x + x, y, grey(e));
        let difference = if mask[j] {
            let d = ((e - r) / 0.25).clamp(-1.0, 1.0);
            let level = |v: f32| (v * 255.0).round() as u8;
            if d >= 0.0 {
                image::Rgb([level(d), 0, 0])
            } else {
                image::Rgb([0, 0, level(-d)])
            }
        } else {
            image::Rgb([0, 0, 0])
        };
        strip.put_pixel(2 * size.x + x, y, difference);
    }
    strip.save(path).expect("write the error images");
}

/// AO images side by side, grey levels = AO.
fn write_strip(images: &[(&str, Vec<f32>)], size: UVec2, path: &std::path::Path) {
    let mut strip = image::GrayImage::new(size.x * images.len() as u32, size.y);
    for (i, (_, values)) in images.iter().enumerate() {
        for (j, value) in values.iter().enumerate() {
            let (x, y) = (j as u32 % size.x, j as u32 / size.x);
            strip.put_pixel(
                i as u32 * size.x + x,
                y,
                image::Luma([(value.clamp(0.0, 1.0) * 255.0).round() as u8]),
            );
        }
    }
    strip.save(path).expect("write the AO images");
}

/// Our grid points at Bevy's radius (both estimators) that no other such point beats
/// on both time and error.
fn mark_pareto_front(points: &mut [Point]) {
    let candidates: Vec<(f64, f32)> = points
        .iter()
        .filter(|p| p.is_grid_point())
        .map(|p| (p.gpu_ms, p.error.rmse))
        .collect();
    for point in points.iter_mut().filter(|p| p.is_grid_point()) {
        point.on_front = !candidates.iter().any(|&(ms, rmse)| {
            ms <= point.gpu_ms
                && rmse <= point.error.rmse
                && (ms < point.gpu_ms || rmse < point.error.rmse)
        });
    }
}
