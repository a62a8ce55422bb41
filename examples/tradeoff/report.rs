//! The results as text: the CSV of every point (written, and read back by its header
//! row to redraw from an earlier run) and the markdown table.

use std::{collections::HashMap, fmt::Write as _, path::Path, str::FromStr};

use bevy::prelude::*;
use bevy_npr_ssao::prelude::*;

use crate::ao_error::AoError;
use crate::sweep::{
    BEVY_QUALITIES, BEVY_RADIUS, EDGE_BAND, Method, Point, blur_name, cost_name, estimator_name,
};

/// The CSV's columns, in the order [`write_csv`] writes them. `samples` is filled for
/// the hemisphere estimator only, `directions` and `steps` for the horizon only; all
/// three, `estimator` and `thickness` are empty for Bevy's points; `temporal` says
/// whether `TemporalAo` was on.
const COLUMNS: [&str; 19] = [
    "scene",
    "method",
    "label",
    "estimator",
    "samples",
    "directions",
    "steps",
    "resolution",
    "blur",
    "temporal",
    "radius",
    "gpu_ms",
    "rmse",
    "bias",
    "ssim",
    "pixels",
    "pareto",
    "edge_rmse",
    "thickness",
];

/// Columns a CSV written before they existed lacks: read as NaN.
const OPTIONAL_COLUMNS: [&str; 2] = ["edge_rmse", "thickness"];

/// Writes every point, one row each, after a header row of [`COLUMNS`].
pub fn write_csv(points: &[Point], path: &Path) {
    let mut csv = COLUMNS.join(",") + "\n";
    for p in points {
        let (method, estimator, resolution, blur, temporal) = match &p.method {
            Method::Ours { ssao, temporal, .. } => (
                "ours",
                estimator_name(ssao.method),
                format!("{:?}", ssao.resolution),
                blur_name(ssao.blur).to_string(),
                *temporal,
            ),
            Method::Bevy(..) => ("bevy", "", "Full".into(), "bevy denoise".into(), false),
        };
        let (samples, directions, steps) = match &p.method {
            Method::Ours { ssao, .. } => match ssao.method {
                AoMethod::Hemisphere { samples } => {
                    (samples.to_string(), String::new(), String::new())
                }
                AoMethod::Horizon { directions, steps } => {
                    (String::new(), directions.to_string(), steps.to_string())
                }
            },
            Method::Bevy(..) => (String::new(), String::new(), String::new()),
        };
        let thickness = match &p.method {
            Method::Ours { ssao, .. } => ssao.thickness.to_string(),
            Method::Bevy(..) => String::new(),
        };
        writeln!(
            csv,
            "{},{method},{},{estimator},{samples},{directions},{steps},{resolution},{blur},{temporal},{:.4},{:.4},{:.5},{:.5},{:.5},{},{},{:.5},{}",
            p.scene,
            p.method.label(),
            p.method.radius(),
            p.gpu_ms,
            p.error.rmse,
            p.error.bias,
            p.error.ssim,
            p.error.pixels,
            p.on_front,
            p.error.edge_rmse,
            thickness
        )
        .unwrap();
    }
    std::fs::write(path, csv).expect("write the CSV");
}

/// The points of a CSV written by [`write_csv`]. Fields are found by the header row's
/// column names, so a CSV with its columns reordered or others added still reads.
pub fn read_csv(path: &Path) -> Vec<Point> {
    let text = std::fs::read_to_string(path).expect("read the CSV");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header row").split(',').collect();
    // Every column is looked up before any row is read, so a missing one is reported
    // by name rather than as a failed parse further down.
    let index: HashMap<&str, usize> = COLUMNS
        .iter()
        .filter_map(|&name| {
            let column = header.iter().position(|&h| h == name);
            if column.is_none() && OPTIONAL_COLUMNS.contains(&name) {
                return None;
            }
            Some((
                name,
                column.unwrap_or_else(|| panic!("{}: no column {name:?}", path.display())),
            ))
        })
        .collect();
    lines
        .filter(|line| !line.is_empty())
        .map(|line| {
            let fields: Vec<&str> = line.split(',').collect();
            let field = |name: &str| fields[index[name]];
            let number = |name: &str| parse::<f64>(name, field(name));
            let method = if field("method") == "bevy" {
                let name = field("label").trim_start_matches("Bevy ");
                let &(name, quality) = BEVY_QUALITIES
                    .iter()
                    .find(|(n, _)| *n == name)
                    .unwrap_or_else(|| panic!("no Bevy SSAO quality {name:?}"));
                Method::Bevy(name, quality)
            } else {
                let estimator = match field("estimator") {
                    "hemisphere" => AoMethod::hemisphere(parse("samples", field("samples"))),
                    "horizon" => AoMethod::horizon(
                        parse("directions", field("directions")),
                        parse("steps", field("steps")),
                    ),
                    other => panic!("no estimator {other:?}"),
                };
                let ssao = Ssao {
                    method: estimator,
                    resolution: match field("resolution") {
                        "Full" => AoResolution::Full,
                        "Half" => AoResolution::Half,
                        other => panic!("no resolution {other:?}"),
                    },
                    blur: match field("blur") {
                        "no blur" => AoBlur::None,
                        "box" => AoBlur::Box,
                        "bilateral" => AoBlur::bilateral(),
                        other => panic!("no blur {other:?}"),
                    },
                    radius: number("radius") as f32,
                    intensity: 1.0,
                    // Before the column: the horizon's stretch heuristic, no thickness.
                    thickness: index
                        .get("thickness")
                        .map_or(Ssao::high().thickness, |&i| parse("thickness", fields[i])),
                    ..Ssao::high()
                };
                let preset = field("label")
                    .strip_prefix("Ssao::")
                    .and_then(|p| p.strip_suffix("()"))
                    .map(|label| {
                        Ssao::PRESETS
                            .iter()
                            .find(|(name, _)| *name == label)
                            .unwrap_or_else(|| panic!("no preset Ssao::{label}()"))
                            .0
                    });
                Method::Ours {
                    ssao,
                    preset,
                    temporal: field("temporal") == "true",
                }
            };
            Point {
                scene: field("scene").to_string(),
                method,
                gpu_ms: number("gpu_ms"),
                error: AoError {
                    rmse: number("rmse") as f32,
                    bias: number("bias") as f32,
                    ssim: number("ssim") as f32,
                    pixels: parse("pixels", field("pixels")),
                    edge_rmse: index
                        .get("edge_rmse")
                        .map_or(f32::NAN, |&i| parse("edge_rmse", fields[i])),
                },
                on_front: field("pareto") == "true",
            }
        })
        .collect()
}

/// A CSV field as a `T`, or a panic naming the column.
fn parse<T: FromStr>(column: &str, text: &str) -> T
where
    T::Err: std::fmt::Display,
{
    text.parse()
        .unwrap_or_else(|e| panic!("{column} {text:?}: {e}"))
}

/// The cheapest of our grid points (either estimator) with an RMSE no higher than
/// `rmse` and an SSIM no lower than `ssim`.
fn cheapest_as_accurate<'a>(
    points: &'a [Point],
    scene: &str,
    rmse: f32,
    ssim: f32,
) -> Option<&'a Point> {
    points
        .iter()
        .filter(|p| {
            p.scene == scene && p.is_grid_point() && p.error.rmse <= rmse && p.error.ssim >= ssim
        })
        .min_by(|a, b| a.gpu_ms.total_cmp(&b.gpu_ms))
}

/// The markdown table: per scene, every point off the grid at Bevy's radius beside the
/// cheapest grid points as accurate, then the grid's Pareto front. `size` and
/// `frames` are what the points were measured with, for the heading.
pub fn write_table(
    points: &[Point],
    scenes: &[&str],
    size: UVec2,
    reference_stride: u32,
    frames: u32,
    path: &Path,
) {
    let mut md = format!(
        "# Speed for accuracy\n\nGenerated by `cargo run --features inspector,headless --example tradeoff` at \
         {}x{} on the adapter it ran on; GPU time = mean of the AO passes' time spans over \
         {} frames (ours: `npr/gbuffer` + `npr/ssao` + `npr/temporal` + `npr/blur`; Bevy: `ssao`). Error \
         against the ray-traced reference at radius {BEVY_RADIUS:.4} (Bevy's), intensity 1. \
         Our grid has both estimators: the hemisphere's points are named by samples per \
         pixel (\"32 spp\"), the horizon's by directions x steps (\"horizon 4x8\", \
         2 x 4 x 8 = 64 depth reads a pixel). Edge RMSE: over the compared pixels within \
         {EDGE_BAND} pixels of a depth discontinuity (silhouettes, contacts, creases), where \
         the artifacts are; `errors/` beside this table has, for every preset and Bevy High, \
         the reference, the estimate and their signed difference.{}\n\n",
        size.x,
        size.y,
        frames,
        if reference_stride > 1 {
            format!(
                " The error is measured on every {reference_stride}th pixel of every \
                 {reference_stride}th row (the reference is cast there only)."
            )
        } else {
            String::new()
        }
    );
    for &scene in scenes {
        writeln!(md, "## {scene}\n").unwrap();
        md.push_str("| method | GPU ms | / Bevy High | RMSE | edge RMSE | bias | SSIM | cheapest of our grid with RMSE as low | time ratio | ... and SSIM as high | time ratio |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
        let bevy_high = points
            .iter()
            .find(|p| p.scene == scene && matches!(p.method, Method::Bevy("High", _)))
            .map_or(f64::NAN, |p| p.gpu_ms);
        for p in points
            .iter()
            .filter(|p| p.scene == scene && !p.is_grid_point() && p.method.radius() == BEVY_RADIUS)
        {
            let cheapest = |ssim: f32| match cheapest_as_accurate(points, scene, p.error.rmse, ssim)
            {
                Some(o) => format!(
                    "{:?} {} {}{}, {:.3} ms | {:.2}",
                    o.ours().resolution,
                    blur_name(o.ours().blur),
                    cost_name(&o.ours()),
                    if o.method.temporal() {
                        " + temporal"
                    } else {
                        ""
                    },
                    o.gpu_ms,
                    o.gpu_ms / p.gpu_ms
                ),
                None => "none | -".into(),
            };
            writeln!(
                md,
                "| {} | {:.3} | {:.2} | {:.4} | {:.4} | {:+.4} | {:.3} | {} | {} |",
                p.method.label(),
                p.gpu_ms,
                p.gpu_ms / bevy_high,
                p.error.rmse,
                p.error.edge_rmse,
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
                "- {:?}, {}, {}{}: {:.3} ms, RMSE {:.4}",
                p.ours().resolution,
                blur_name(p.ours().blur),
                cost_name(&p.ours()),
                if p.method.temporal() {
                    " + temporal"
                } else {
                    ""
                },
                p.gpu_ms,
                p.error.rmse
            )
            .unwrap();
        }
        md.push('\n');
    }
    std::fs::write(path, md).expect("write the table");
}
