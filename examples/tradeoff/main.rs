//! The speed-for-accuracy trade, measured: on generated scenes, sweeps `Ssao`'s
//! estimator (the hemisphere's sample count, the horizon's directions and steps),
//! resolution, blur and radius, and Bevy's own SSAO at its four presets; for
//! every point, the GPU time of the AO passes (from the render time spans) and the
//! error of the AO buffer against a ray-traced reference (RMSE, bias, SSIM, and the
//! RMSE near depth discontinuities). Writes a CSV of every point, a markdown table, a
//! PNG plot of error against GPU time, and in `errors/` the reference, the estimate and
//! their signed difference for each preset and Bevy High on every scene.
//!
//! ```sh
//! cargo run --features inspector,headless --example tradeoff        # the full sweep, to docs/
//! cargo run --features inspector,headless --example tradeoff -- --quick --out /tmp/tradeoff
//! # the presets against Bevy's levels at the paper's size, error on a 256x256 lattice
//! cargo run --features inspector,headless --example tradeoff -- --presets \
//!     --size 1024x1024 --reference-stride 4 --out docs/1024
//! ```
//!
//! The GPU times do not depend on the build profile (they are the adapter's); the
//! reference's ray casts run in `obvhs`, which the dev profile builds optimised, so
//! the tests' build serves (the full sweep, six scenes of 131 points, takes about 29
//! minutes on 2 cores with Mesa's llvmpipe).
//!
//! `sweep` measures the points, `report` writes (and reads back) the CSV and writes
//! the table, `plot` draws the plot.

#[path = "../common/ao_error.rs"]
mod ao_error;
#[path = "../common/ao_reference.rs"]
mod ao_reference;
#[path = "../common/ao_scenes.rs"]
mod ao_scenes;
#[path = "../common/ao_timing.rs"]
mod ao_timing;
mod plot;
mod report;
#[path = "../common/size.rs"]
mod size;
#[path = "../common/statue_scene.rs"]
mod statue_scene;
mod sweep;

use std::path::PathBuf;

use ao_scenes::AoScene;
use bevy::prelude::*;
use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};

/// Measures AO error against GPU time for our SSAO and Bevy's; writes a CSV, a
/// markdown table and a plot.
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
    /// Only our presets and Bevy's four levels (for large sizes).
    #[arg(long)]
    presets: bool,
    /// Measure the error on every N-th pixel of every N-th row only (the reference is
    /// cast there): a 1024x1024 image with 4 costs the ray tracer what 256x256 does.
    #[arg(long, default_value_t = 1)]
    reference_stride: u32,
    /// Only these scenes (statue, room, branches, pebbles, rocks, field; or the artifact
    /// scenes contact, slab, box).
    #[arg(long, value_delimiter = ',')]
    scenes: Vec<String>,
    /// Only the methods whose family and label ("Horizon Half, box horizon 2x4",
    /// "Horizon Half, box Ssao::high()", "Bevy Bevy High") contain one of these.
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Keep the ray-traced references in this folder and reuse them (for runs that
    /// change only our estimator).
    #[arg(long)]
    reference_cache: Option<PathBuf>,
    /// Redraw the table and plot from this CSV of an earlier run instead of measuring.
    #[arg(long)]
    from_csv: Option<PathBuf>,
    /// Where the CSV, table and plot go.
    #[arg(long, default_value = "docs")]
    out: PathBuf,
}

fn main() {
    let args = Args::parse();
    std::fs::create_dir_all(&args.out).expect("create the output folder");
    if let Some(csv) = &args.from_csv {
        let points = report::read_csv(csv);
        let mut names: Vec<&str> = Vec::new();
        for p in &points {
            if !names.contains(&p.scene.as_str()) {
                names.push(&p.scene);
            }
        }
        report::write_table(
            &points,
            &names,
            args.size,
            args.reference_stride,
            args.frames,
            &args.out.join("tradeoff.md"),
        );
        plot::write_plot(&points, &names, &args.out.join("tradeoff.png"));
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
    let mut methods = if args.presets {
        sweep::presets()
    } else {
        sweep::sweep(args.quick)
    };
    if !args.only.is_empty() {
        methods.retain(|m| {
            let name = format!("{} {}", m.family(), m.label());
            args.only.iter().any(|only| name.contains(only.as_str()))
        });
        assert!(!methods.is_empty(), "no method matches {:?}", args.only);
    }
    let progress = ProgressBar::new((methods.len() * scenes.len()) as u64).with_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} [{elapsed_precise}, ~{eta}] {msg}")
            .unwrap(),
    );
    let run = sweep::Run {
        size: args.size,
        stride: args.reference_stride,
        frames: args.frames,
        out: &args.out,
        reference_cache: args.reference_cache.as_deref(),
    };
    let mut points = Vec::new();
    for scene in &scenes {
        points.extend(sweep::run_scene(scene, &run, &methods, &progress));
    }
    progress.finish_and_clear();
    let names: Vec<&str> = scenes.iter().map(|s| s.name).collect();
    report::write_csv(&points, &args.out.join("tradeoff.csv"));
    report::write_table(
        &points,
        &names,
        args.size,
        args.reference_stride,
        args.frames,
        &args.out.join("tradeoff.md"),
    );
    plot::write_plot(&points, &names, &args.out.join("tradeoff.png"));
    println!("wrote {}/tradeoff.{{csv,md,png}}", args.out.display());
}
