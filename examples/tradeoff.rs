//! The speed-for-accuracy trade, measured: on generated scenes, sweeps `Ssao`'s sample
//! count, resolution, blur and radius, and Bevy's own SSAO at its four presets; for
//! every point, the GPU time of the AO passes (from the render time spans) and the
//! error of the AO buffer against a ray-traced reference. Writes a CSV of every point,
//! a markdown table and a PNG plot of error against GPU time.
//!
//! ```sh
//! cargo run --features inspector --example tradeoff        # the full sweep, to docs/
//! cargo run --features inspector --example tradeoff -- --quick --out /tmp/tradeoff
//! ```
//!
//! The GPU times do not depend on the build profile (they are the adapter's); the
//! reference's ray casts run in `obvhs`, which the dev profile builds optimised, so
//! the tests' build serves (the full sweep takes about 13 minutes on 2 cores with
//! Mesa's llvmpipe).

#[path = "common/ao_error.rs"]
mod ao_error;
#[path = "common/ao_reference.rs"]
mod ao_reference;
#[path = "common/ao_scenes.rs"]
mod ao_scenes;
#[path = "common/size.rs"]
mod size;
#[path = "common/statue_scene.rs"]
mod statue_scene;

use std::{fmt::Write as _, path::PathBuf};

use ao_error::{AoError, compare};
use ao_reference::{RayScene, ReferenceAo, camera_rays};
use ao_scenes::AoScene;
use bevy::{
    pbr::{ScreenSpaceAmbientOcclusion, ScreenSpaceAmbientOcclusionQualityLevel},
    prelude::*,
};
use bevy_npr_ssao::{
    headless::{Frame, HeadlessRenderer},
    prelude::*,
};
use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};

/// The main sweep runs at Bevy's fixed radius, so every point is compared with the
/// same reference.
const BEVY_RADIUS: f32 = ao_reference::BEVY_SSAO_RADIUS;

#[derive(Parser, Debug)]
struct Args {
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "320x240", value_parser = size::parse_size)]
    size: UVec2,
    /// Frames timed per point, after warm-up.
    #[arg(long, default_value_t = 24)]
    frames: u32,
    /// A small sweep (a few points per scene), to try the pipeline quickly.
    #[arg(long)]
    quick: bool,
    /// Only these scenes (statue, room, branches).
    #[arg(long, value_delimiter = ',')]
    scenes: Vec<String>,
    /// Redraw the table and plot from this CSV of an earlier run instead of measuring.
    #[arg(long)]
    from_csv: Option<PathBuf>,
    /// Where the CSV, table and plot go.
    #[arg(long, default_value = "docs")]
    out: PathBuf,
}

/// What one measured point ran.
#[derive(Clone, Debug)]
enum Method {
    Ours {
        ssao: Ssao,
        preset: Option<&'static str>,
    },
    Bevy(&'static str, ScreenSpaceAmbientOcclusionQualityLevel),
}

impl Method {
    fn radius(&self) -> f32 {
        match self {
            Method::Ours { ssao, .. } => ssao.radius,
            Method::Bevy(..) => BEVY_RADIUS,
        }
    }

    /// The curve this point belongs to in the plot.
    fn family(&self) -> String {
        match self {
            Method::Ours { ssao, .. } => family_name(ssao.resolution, ssao.blur),
            Method::Bevy(..) => "Bevy".into(),
        }
    }

    fn label(&self) -> String {
        match self {
            Method::Ours { ssao, preset } => preset.map_or_else(
                || format!("ours {} spp", ssao.samples),
                |p| format!("Ssao::{p}()"),
            ),
            Method::Bevy(name, _) => format!("Bevy {name}"),
        }
    }
}

/// The plot's name for the curve of one resolution and blur.
fn family_name(resolution: AoResolution, blur: AoBlur) -> String {
    format!("{resolution:?}, {}", blur_name(blur))
}

fn blur_name(blur: AoBlur) -> &'static str {
    match blur {
        AoBlur::None => "no blur",
        AoBlur::Box => "box",
        AoBlur::Bilateral { .. } => "bilateral",
    }
}

/// One row of the results.
#[derive(Clone, Debug)]
struct Point {
    scene: &'static str,
    method: Method,
    gpu_ms: f64,
    error: AoError,
    on_front: bool,
}

/// The points of the sweep: a grid at Bevy's radius, a radius sweep, our presets.
fn sweep(quick: bool) -> Vec<Method> {
    let samples: &[u32] = if quick {
        &[4, 32]
    } else {
        &[1, 2, 4, 8, 16, 32, 64, 128]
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
        ..Ssao::high()
    };
    let mut methods = Vec::new();
    for resolution in [AoResolution::Full, AoResolution::Half] {
        for &blur in blurs {
            for &samples in samples {
                let ssao = Ssao {
                    samples,
                    resolution,
                    blur,
                    ..base
                };
                methods.push(Method::Ours { ssao, preset: None });
            }
        }
    }
    if !quick {
        for radius in [0.25, 0.5, 1.0] {
            let ssao = Ssao { radius, ..base };
            methods.push(Method::Ours { ssao, preset: None });
        }
    }
    for (name, preset) in [
        ("low", Ssao::low()),
        ("medium", Ssao::medium()),
        ("high", Ssao::high()),
        ("ultra", Ssao::ultra()),
    ] {
        let ssao = Ssao {
            radius: BEVY_RADIUS,
            intensity: 1.0,
            ..preset
        };
        methods.push(Method::Ours {
            ssao,
            preset: Some(name),
        });
    }
    use ScreenSpaceAmbientOcclusionQualityLevel as Q;
    methods.extend([
        Method::Bevy("Low", Q::Low),
        Method::Bevy("Medium", Q::Medium),
        Method::Bevy("High", Q::High),
        Method::Bevy("Ultra", Q::Ultra),
    ]);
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
            Method::Ours { ssao, .. } => {
                entity.remove::<ScreenSpaceAmbientOcclusion>();
                entity.insert((*ssao, view));
            }
            Method::Bevy(_, quality) => {
                entity.remove::<Ssao>();
                entity.insert((
                    ScreenSpaceAmbientOcclusion {
                        quality_level: *quality,
                        ..default()
                    },
                    NprDebugView::BevySsao,
                ));
            }
        }
        self.renderer
            .render()
            .unwrap_or_else(|e| panic!("render: {e}"))
    }

    /// Mean GPU milliseconds of the AO passes of `method` over the timed frames.
    fn time(&mut self, method: &Method) -> f64 {
        self.renderer.clear_timings();
        for _ in 0..self.frames {
            self.renderer.update().unwrap_or_else(|e| panic!("{e}"));
        }
        let spans: &[&str] = match method {
            Method::Ours { .. } => &["npr/gbuffer", "npr/ssao", "npr/blur"],
            Method::Bevy(..) => &["ssao"],
        };
        self.renderer
            .gpu_timings()
            .into_iter()
            .filter(|(span, _)| spans.contains(&span.as_str()))
            .map(|(_, ms)| ms)
            .sum()
    }
}

fn run_scene(
    scene: &AoScene,
    args: &Args,
    methods: &[Method],
    progress: &ProgressBar,
) -> Vec<Point> {
    let mut bench = Bench::new(scene, args.size, args.frames);
    // The GPU's view depth, to mask pixels where it and the reference see different
    // surfaces.
    let depth_ssao = Ssao {
        radius: ao_error::DEPTH_VIEW_RADIUS,
        ..Ssao::high()
    };
    let depth_frame = bench.show(
        &Method::Ours {
            ssao: depth_ssao,
            preset: None,
        },
        NprDebugView::Depth,
    );
    let gpu_depths = ao_error::depths_from_debug_view(&depth_frame.rgba);
    let same_surface = ao_error::same_surface(&gpu_depths);

    let camera = bench.camera;
    let world = bench.world();
    let ray_scene = RayScene::from_world(world);
    let rays = camera_rays(world, camera, args.size);

    let mut references: Vec<(f32, ReferenceAo, Vec<bool>)> = Vec::new();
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
            let reference = ReferenceAo::compute(&ray_scene, args.size, &rays, radius);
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
            references.push((radius, reference, mask));
        }
        let (_, reference, mask) = references.iter().find(|(r, ..)| *r == radius).unwrap();
        progress.set_message(format!("{}: {}", scene.name, method.label()));
        let values = bench.show(method, NprDebugView::BlurredAo).values();
        let gpu_ms = bench.time(method);
        let error = compare(&reference.ao, &values, mask, args.size.x as usize);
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
            scene: scene.name,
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
        args.size,
        &args.out.join(format!("tradeoff_{}.png", scene.name)),
    );
    points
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

/// Our grid points at Bevy's radius that no other such point beats on both time and
/// error.
fn mark_pareto_front(points: &mut [Point]) {
    let candidates: Vec<(f64, f32)> = points
        .iter()
        .filter(|p| is_grid_point(p))
        .map(|p| (p.gpu_ms, p.error.rmse))
        .collect();
    for point in points.iter_mut().filter(|p| is_grid_point(p)) {
        point.on_front = !candidates.iter().any(|&(ms, rmse)| {
            ms <= point.gpu_ms
                && rmse <= point.error.rmse
                && (ms < point.gpu_ms || rmse < point.error.rmse)
        });
    }
}

fn is_grid_point(point: &Point) -> bool {
    matches!(point.method, Method::Ours { preset: None, ssao } if ssao.radius == BEVY_RADIUS)
}

/// The cheapest of our grid points with an RMSE no higher than `rmse` and an SSIM no
/// lower than `ssim`.
fn cheapest_as_accurate<'a>(
    points: &'a [Point],
    scene: &str,
    rmse: f32,
    ssim: f32,
) -> Option<&'a Point> {
    points
        .iter()
        .filter(|p| {
            p.scene == scene && is_grid_point(p) && p.error.rmse <= rmse && p.error.ssim >= ssim
        })
        .min_by(|a, b| a.gpu_ms.total_cmp(&b.gpu_ms))
}

fn write_csv(points: &[Point], path: &std::path::Path) {
    let mut csv = String::from(
        "scene,method,label,samples,resolution,blur,radius,gpu_ms,rmse,bias,ssim,pixels,pareto\n",
    );
    for p in points {
        let (method, samples, resolution, blur) = match &p.method {
            Method::Ours { ssao, .. } => (
                "ours",
                ssao.samples.to_string(),
                format!("{:?}", ssao.resolution),
                blur_name(ssao.blur).to_string(),
            ),
            Method::Bevy(..) => ("bevy", String::new(), "Full".into(), "bevy denoise".into()),
        };
        writeln!(
            csv,
            "{},{method},{},{samples},{resolution},{blur},{:.4},{:.4},{:.5},{:.5},{:.5},{},{}",
            p.scene,
            p.method.label(),
            p.method.radius(),
            p.gpu_ms,
            p.error.rmse,
            p.error.bias,
            p.error.ssim,
            p.error.pixels,
            p.on_front
        )
        .unwrap();
    }
    std::fs::write(path, csv).expect("write the CSV");
}

fn write_table(points: &[Point], scenes: &[&'static str], args: &Args, path: &std::path::Path) {
    let mut md = format!(
        "# Speed for accuracy\n\nGenerated by `cargo run --features inspector --example tradeoff` at \
         {}x{} on the adapter it ran on; GPU time = mean of the AO passes' time spans over \
         {} frames (ours: `npr/gbuffer` + `npr/ssao` + `npr/blur`; Bevy: `ssao`). Error \
         against the ray-traced reference at radius {BEVY_RADIUS:.4} (Bevy's), intensity 1.\n\n",
        args.size.x, args.size.y, args.frames
    );
    for &scene in scenes {
        writeln!(md, "## {scene}\n").unwrap();
        md.push_str("| method | GPU ms | RMSE | bias | SSIM | cheapest of our grid with RMSE as low | time ratio | ... and SSIM as high | time ratio |\n|---|---|---|---|---|---|---|---|---|\n");
        for p in points
            .iter()
            .filter(|p| p.scene == scene && !is_grid_point(p) && p.method.radius() == BEVY_RADIUS)
        {
            let cheapest = |ssim: f32| match cheapest_as_accurate(points, scene, p.error.rmse, ssim)
            {
                Some(o) => format!(
                    "{:?} {} {} spp, {:.3} ms | {:.2}",
                    resolution(o),
                    blur_name(blur(o)),
                    samples(o),
                    o.gpu_ms,
                    o.gpu_ms / p.gpu_ms
                ),
                None => "none | -".into(),
            };
            writeln!(
                md,
                "| {} | {:.3} | {:.4} | {:+.4} | {:.3} | {} | {} |",
                p.method.label(),
                p.gpu_ms,
                p.error.rmse,
                p.error.bias,
                p.error.ssim,
                cheapest(f32::NEG_INFINITY),
                cheapest(p.error.ssim)
            )
            .unwrap();
        }
        md.push_str("\nPareto front of our grid (time, RMSE):\n\n");
        let mut front: Vec<&Point> = points
            .iter()
            .filter(|p| p.scene == scene && p.on_front)
            .collect();
        front.sort_by(|a, b| a.gpu_ms.total_cmp(&b.gpu_ms));
        for p in front {
            writeln!(
                md,
                "- {:?}, {}, {} spp: {:.3} ms, RMSE {:.4}",
                resolution(p),
                blur_name(blur(p)),
                samples(p),
                p.gpu_ms,
                p.error.rmse
            )
            .unwrap();
        }
        md.push('\n');
    }
    std::fs::write(path, md).expect("write the table");
}

fn ours(point: &Point) -> Ssao {
    match point.method {
        Method::Ours { ssao, .. } => ssao,
        Method::Bevy(..) => unreachable!("only our points"),
    }
}
fn resolution(point: &Point) -> AoResolution {
    ours(point).resolution
}
fn blur(point: &Point) -> AoBlur {
    ours(point).blur
}
fn samples(point: &Point) -> u32 {
    ours(point).samples
}

/// Error against GPU time, one panel per scene: a curve per resolution/blur choice,
/// our presets and Bevy's as marked points, the Pareto front in black.
fn write_plot(points: &[Point], scenes: &[&'static str], path: &std::path::Path) {
    use plotters::prelude::*;
    let (panel_w, panel_h) = (520u32, 420u32);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (panel_w * scenes.len() as u32, panel_h))
            .into_drawing_area();
        root.fill(&WHITE).unwrap();
        let panels = root.split_evenly((1, scenes.len()));
        let families: Vec<String> = [AoResolution::Full, AoResolution::Half]
            .into_iter()
            .flat_map(|r| {
                [AoBlur::None, AoBlur::Box, AoBlur::bilateral()].map(|b| family_name(r, b))
            })
            .collect();
        let colours = [
            RGBColor(31, 119, 180),
            RGBColor(44, 160, 44),
            RGBColor(214, 39, 40),
            RGBColor(148, 103, 189),
            RGBColor(140, 86, 75),
            RGBColor(255, 127, 14),
        ];
        for (panel, &scene) in panels.iter().zip(scenes) {
            let scene_points: Vec<&Point> = points
                .iter()
                .filter(|p| p.scene == scene && p.method.radius() == BEVY_RADIUS)
                .collect();
            let max_ms = scene_points.iter().map(|p| p.gpu_ms).fold(0.01, f64::max) * 1.5;
            let min_ms = scene_points
                .iter()
                .map(|p| p.gpu_ms)
                .fold(f64::MAX, f64::min)
                .max(1e-3)
                / 1.5;
            let max_rmse = scene_points
                .iter()
                .map(|p| p.error.rmse as f64)
                .fold(0.01, f64::max)
                * 1.1;
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("{scene}: AO error vs GPU time"), ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(36)
                .y_label_area_size(50)
                .build_cartesian_2d((min_ms..max_ms).log_scale(), 0.0..max_rmse)
                .unwrap();
            chart
                .configure_mesh()
                .light_line_style(TRANSPARENT)
                .x_labels(8)
                .x_label_formatter(&|ms| format!("{ms}"))
                .x_desc("GPU ms (AO passes, log)")
                .y_desc("RMSE vs reference")
                .label_style(("sans-serif", 12))
                .draw()
                .unwrap();
            for (family, colour) in families.iter().zip(colours) {
                // In order of sample count: time is measured, and noisy.
                let mut family_points: Vec<&&Point> = scene_points
                    .iter()
                    .filter(|p| is_grid_point(p) && p.method.family() == **family)
                    .collect();
                if family_points.is_empty() {
                    continue;
                }
                family_points.sort_by_key(|p| samples(p));
                let curve: Vec<(f64, f64)> = family_points
                    .iter()
                    .map(|p| (p.gpu_ms, p.error.rmse as f64))
                    .collect();
                chart
                    .draw_series(LineSeries::new(curve.clone(), colour.stroke_width(2)))
                    .unwrap()
                    .label(family.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2))
                    });
                chart
                    .draw_series(curve.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                    .unwrap();
            }
            let mut front: Vec<(f64, f64)> = scene_points
                .iter()
                .filter(|p| p.on_front)
                .map(|p| (p.gpu_ms, p.error.rmse as f64))
                .collect();
            front.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(LineSeries::new(front, BLACK.stroke_width(4)))
                .unwrap()
                .label("Pareto front (ours)")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], BLACK.stroke_width(4))
                });
            for p in scene_points.iter().filter(|p| !is_grid_point(p)) {
                let at = (p.gpu_ms, p.error.rmse as f64);
                let (colour, name) = match p.method {
                    Method::Bevy(name, _) => (RGBColor(0, 0, 0), format!("Bevy {name}")),
                    Method::Ours { preset, .. } => {
                        (RGBColor(214, 39, 40), preset.unwrap_or("").to_string())
                    }
                };
                chart
                    .draw_series(std::iter::once(Cross::new(at, 6, colour.stroke_width(2))))
                    .unwrap();
                chart
                    .draw_series(std::iter::once(Text::new(
                        name,
                        at,
                        ("sans-serif", 11).into_font().color(&colour),
                    )))
                    .unwrap();
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 11))
                .position(SeriesLabelPosition::LowerRight)
                .draw()
                .unwrap();
        }
        root.present().unwrap();
    }
    // Rasterise with a bundled font: no system fonts needed.
    let mut options = resvg::usvg::Options::default();
    let fonts = options.fontdb_mut();
    fonts.load_font_data(epaint_default_fonts::UBUNTU_LIGHT.to_vec());
    let family = fonts
        .faces()
        .next()
        .and_then(|f| f.families.first())
        .map(|f| f.0.clone());
    if let Some(family) = family {
        fonts.set_sans_serif_family(family);
    }
    let tree = resvg::usvg::Tree::from_str(&svg, &options).expect("parse the plot");
    let size = tree.size().to_int_size();
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height()).unwrap();
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::default(),
        &mut pixmap.as_mut(),
    );
    pixmap.save_png(path).expect("write the plot");
}

/// The points of a CSV written by [`write_csv`].
fn read_csv(path: &std::path::Path) -> Vec<Point> {
    use ScreenSpaceAmbientOcclusionQualityLevel as Q;
    let text = std::fs::read_to_string(path).expect("read the CSV");
    let leak = |s: &str| -> &'static str { Box::leak(s.to_string().into_boxed_str()) };
    text.lines()
        .skip(1)
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            let number = |i: usize| f[i].parse::<f64>().expect("a number");
            let method = if f[1] == "bevy" {
                let name = f[2].trim_start_matches("Bevy ");
                let quality = match name {
                    "Low" => Q::Low,
                    "Medium" => Q::Medium,
                    "High" => Q::High,
                    _ => Q::Ultra,
                };
                Method::Bevy(leak(name), quality)
            } else {
                let ssao = Ssao {
                    samples: f[3].parse().expect("samples"),
                    resolution: if f[4] == "Half" {
                        AoResolution::Half
                    } else {
                        AoResolution::Full
                    },
                    blur: match f[5] {
                        "no blur" => AoBlur::None,
                        "box" => AoBlur::Box,
                        _ => AoBlur::bilateral(),
                    },
                    radius: number(6) as f32,
                    intensity: 1.0,
                    ..Ssao::high()
                };
                let preset = f[2]
                    .strip_prefix("Ssao::")
                    .and_then(|p| p.strip_suffix("()"))
                    .map(leak);
                Method::Ours { ssao, preset }
            };
            Point {
                scene: leak(f[0]),
                method,
                gpu_ms: number(7),
                error: AoError {
                    rmse: number(8) as f32,
                    bias: number(9) as f32,
                    ssim: number(10) as f32,
                    pixels: f[11].parse().expect("pixels"),
                },
                on_front: f[12] == "true",
            }
        })
        .collect()
}

fn main() {
    let args = Args::parse();
    std::fs::create_dir_all(&args.out).expect("create the output folder");
    if let Some(csv) = &args.from_csv {
        let points = read_csv(csv);
        let mut names: Vec<&'static str> = Vec::new();
        for p in &points {
            if !names.contains(&p.scene) {
                names.push(p.scene);
            }
        }
        write_table(&points, &names, &args, &args.out.join("tradeoff.md"));
        write_plot(&points, &names, &args.out.join("tradeoff.png"));
        println!("redrew {}/tradeoff.{{md,png}}", args.out.display());
        return;
    }
    let scenes: Vec<AoScene> = if args.scenes.is_empty() {
        ao_scenes::SCENES.to_vec()
    } else {
        args.scenes
            .iter()
            .map(|name| ao_scenes::scene(name).unwrap_or_else(|| panic!("no scene {name:?}")))
            .collect()
    };
    let methods = sweep(args.quick);
    let progress = ProgressBar::new((methods.len() * scenes.len()) as u64).with_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} [{elapsed_precise}, ~{eta}] {msg}")
            .unwrap(),
    );
    let mut points = Vec::new();
    for scene in &scenes {
        points.extend(run_scene(scene, &args, &methods, &progress));
    }
    progress.finish_and_clear();
    let names: Vec<&'static str> = scenes.iter().map(|s| s.name).collect();
    write_csv(&points, &args.out.join("tradeoff.csv"));
    write_table(&points, &names, &args, &args.out.join("tradeoff.md"));
    write_plot(&points, &names, &args.out.join("tradeoff.png"));
    println!("wrote {}/tradeoff.{{csv,md,png}}", args.out.display());
}
