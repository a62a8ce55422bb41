//! The plot: AO error against GPU time, drawn as SVG by plotters and rasterised to
//! PNG by resvg.

use std::path::Path;

use bevy_npr_ssao::prelude::*;

use crate::sweep::{BEVY_RADIUS, Method, Point, family_name};

/// Error against GPU time, one panel per scene: a curve per estimator/resolution/blur
/// choice (the hemisphere's solid with dots, the horizon's dashed with triangles, in
/// the same colour for the same resolution and blur), our presets and Bevy's as marked
/// points, the Pareto front (over both estimators) in black.
pub fn write_plot(points: &[Point], scenes: &[&str], path: &Path) {
    use plotters::prelude::*;
    // Tall enough for the legend's 17 rows.
    let (panel_w, panel_h) = (520u32, 680u32);
    // At most three panels a row, so six scenes make a plot that can be read.
    let columns = scenes.len().clamp(1, 3);
    let rows = scenes.len().div_ceil(columns);
    let mut svg = String::new();
    {
        let root =
            SVGBackend::with_string(&mut svg, (panel_w * columns as u32, panel_h * rows as u32))
                .into_drawing_area();
        root.fill(&WHITE).unwrap();
        let panels = root.split_evenly((rows, columns));
        // Only the variant of an estimator names a family; the counts here are
        // placeholders.
        let estimators = [AoMethod::hemisphere(1), AoMethod::horizon(1, 1)];
        // Hemisphere families first, then the horizon's in the same resolution/blur
        // order, so that `colours.cycle()` pairs each horizon curve with its
        // hemisphere twin's colour.
        let colours = [
            RGBColor(31, 119, 180),
            RGBColor(44, 160, 44),
            RGBColor(214, 39, 40),
            RGBColor(148, 103, 189),
            RGBColor(140, 86, 75),
            RGBColor(255, 127, 14),
        ];
        let mut families: Vec<(String, bool, RGBColor)> = estimators
            .into_iter()
            .flat_map(|m| {
                [AoResolution::Full, AoResolution::Half]
                    .into_iter()
                    .flat_map(move |r| {
                        [AoBlur::None, AoBlur::Box, AoBlur::bilateral()]
                            .map(|b| (family_name(m, r, b), is_horizon(m)))
                    })
            })
            .zip(colours.iter().cycle())
            .map(|((family, horizon), colour)| (family, horizon, *colour))
            .collect();
        // Temporal accumulation (box blur): black at full resolution, grey at half.
        for m in estimators {
            for (r, colour) in [
                (AoResolution::Full, RGBColor(0, 0, 0)),
                (AoResolution::Half, RGBColor(127, 127, 127)),
            ] {
                families.push((
                    format!("{}, temporal", family_name(m, r, AoBlur::Box)),
                    is_horizon(m),
                    colour,
                ));
            }
        }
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
            for (family, horizon, colour) in &families {
                let colour = *colour;
                // In order of reads per pixel: time is measured, and noisy.
                let mut family_points: Vec<&&Point> = scene_points
                    .iter()
                    .filter(|p| p.is_grid_point() && p.method.family() == *family)
                    .collect();
                if family_points.is_empty() {
                    continue;
                }
                family_points.sort_by_key(|p| p.ours().reads_per_pixel());
                let curve: Vec<(f64, f64)> = family_points
                    .iter()
                    .map(|p| (p.gpu_ms, p.error.rmse as f64))
                    .collect();
                if *horizon {
                    chart
                        .draw_series(DashedLineSeries::new(
                            curve.clone(),
                            6,
                            4,
                            colour.stroke_width(2),
                        ))
                        .unwrap()
                        .label(family.as_str())
                        .legend(move |(x, y)| {
                            plotters::element::DashedPathElement::new(
                                vec![(x, y), (x + 16, y)],
                                5,
                                3,
                                colour.stroke_width(2),
                            )
                        });
                    chart
                        .draw_series(
                            curve
                                .iter()
                                .map(|&p| TriangleMarker::new(p, 4, colour.filled())),
                        )
                        .unwrap();
                } else {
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
            for p in scene_points.iter().filter(|p| !p.is_grid_point()) {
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

fn is_horizon(method: AoMethod) -> bool {
    matches!(method, AoMethod::Horizon { .. })
}
