//! How the AO passes' GPU time grows with the image: our presets (and the horizon
//! method, and temporal accumulation) against Bevy's own SSAO at High, at several
//! sizes, in one process. At every size each method is timed in turn, for several
//! rounds (so that drift of the machine's speed falls on all of them), and the
//! medians of the rounds are compared: the ratio to Bevy High at each size, and how
//! much each method grew from one size to the next (4x the pixels should cost no more
//! than about 4x).
//!
//! ```sh
//! cargo run --features inspector,headless --example ao_cost -- --sizes 256,512,1024
//! ```

#[path = "common/ao_scenes.rs"]
mod ao_scenes;
#[path = "common/ao_timing.rs"]
mod ao_timing;
#[path = "common/statue_scene.rs"]
mod statue_scene;

use bevy::{pbr::ScreenSpaceAmbientOcclusionQualityLevel, prelude::*};
use bevy_npr_ssao::{headless::HeadlessRenderer, prelude::*};
use clap::Parser;

#[derive(Parser, Debug)]
struct Args {
    /// Square image sizes, in pixels a side.
    #[arg(long, value_delimiter = ',', default_value = "256,512,1024")]
    sizes: Vec<u32>,
    /// The scene (statue, room, branches, pebbles, rocks, field).
    #[arg(long, default_value = "statue")]
    scene: String,
    /// Frames timed per method and round.
    #[arg(long, default_value_t = 8)]
    frames: u32,
    /// Rounds over all methods.
    #[arg(long, default_value_t = 3)]
    rounds: u32,
}

/// What one timed configuration puts on the camera.
#[derive(Clone, Copy)]
enum Setting {
    Ours(Ssao, bool),
    Bevy,
}

const METHODS: [(&str, Setting); 5] = [
    ("Ssao::low()", Setting::Ours(Ssao::low(), false)),
    ("Ssao::high()", Setting::Ours(Ssao::high(), false)),
    ("Ssao::ultra()", Setting::Ours(Ssao::ultra(), false)),
    ("Ssao::low() + TemporalAo", Setting::Ours(Ssao::low(), true)),
    ("Bevy High", Setting::Bevy),
];

/// Mean GPU ms of the AO passes over `frames` frames with `setting` on `camera`.
fn time(renderer: &mut HeadlessRenderer, camera: Entity, setting: Setting, frames: u32) -> f64 {
    let mut entity = renderer.app_mut().world_mut().entity_mut(camera);
    let spans: &[&str] = match setting {
        Setting::Ours(ssao, temporal) => {
            ao_timing::use_ours(&mut entity, ssao, temporal);
            &ao_timing::OUR_AO_SPANS
        }
        Setting::Bevy => {
            ao_timing::use_bevy(&mut entity, ScreenSpaceAmbientOcclusionQualityLevel::High);
            &ao_timing::BEVY_AO_SPANS
        }
    };
    renderer.settle().unwrap_or_else(|e| panic!("{e}"));
    ao_timing::time_ao_passes(renderer, frames, spans)
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn main() {
    let args = Args::parse();
    let scene = ao_scenes::scene(&args.scene).unwrap_or_else(|| panic!("no scene {}", args.scene));
    println!(
        "scene {}, {} frames x {} rounds per point",
        scene.name, args.frames, args.rounds
    );
    println!("| size | method | GPU ms | / Bevy High | growth from the previous size |");
    println!("|---|---|---|---|---|");
    let mut previous: Option<Vec<f64>> = None;
    for &side in &args.sizes {
        let size = UVec2::splat(side);
        let mut renderer = HeadlessRenderer::with_plugins(size, |plugins| {
            plugins.disable::<bevy::winit::WinitPlugin>()
        });
        renderer
            .app_mut()
            .add_plugins((NprPlugin, bevy::render::diagnostic::RenderDiagnosticsPlugin));
        let target = renderer.target();
        let camera = scene.spawn_with_camera(renderer.app_mut().world_mut(), target);
        let mut times = vec![Vec::new(); METHODS.len()];
        for _ in 0..args.rounds {
            for (i, (_, setting)) in METHODS.iter().enumerate() {
                times[i].push(time(&mut renderer, camera, *setting, args.frames));
            }
        }
        let medians: Vec<f64> = times.into_iter().map(median).collect();
        let bevy = medians[METHODS.len() - 1];
        for (i, (name, _)) in METHODS.iter().enumerate() {
            let growth = previous
                .as_ref()
                .map_or("-".into(), |p| format!("{:.2}x", medians[i] / p[i]));
            println!(
                "| {side}x{side} | {name} | {:.2} | {:.2} | {growth} |",
                medians[i],
                medians[i] / bevy
            );
        }
        previous = Some(medians);
    }
}
