//! What the whole NPR frame costs against Bevy's own PBR + SSAO: the statue scene with
//! a heavy torus knot (about 200,000 triangles) and a shadowed sun, rendered by one
//! app per configuration, frame by frame in rotating order so that drift of the
//! machine's speed falls on all of them:
//!
//! - **Bevy**: `StandardMaterial` + `ScreenSpaceAmbientOcclusion` at High (the
//!   baseline every ratio is to),
//! - **ours**: `ToonMaterial` + `Ssao::high()` + `Outlines::default()`,
//! - ours + `TemporalAo`,
//! - ours with one stage off each: no `Ssao`, no `Outlines`, `StandardMaterial`
//!   instead of the toon material,
//! - Bevy without its SSAO (what the prepass-free PBR frame costs).
//!
//! For every size it prints a Markdown table: the median frame time of each, the
//! median of the per-round ratios to Bevy's frame with their quartiles, and the mean
//! GPU milliseconds of each render pass (Bevy's render diagnostics spans). Then the
//! growth of each configuration's frame from one size to the next (4x the pixels
//! should cost at most about 4x). With `--instances N`, N apps per configuration, each
//! round's frame of a configuration the median of its apps' (llvmpipe puts an app in a
//! fast or a slow state for its whole life; see `Args::instances`).
//!
//! ```sh
//! cargo run --features inspector,headless --example frame_cost -- --sizes 512,1024,2048
//! ```

#[path = "common/rotation.rs"]
mod rotation;
#[path = "common/statue_scene.rs"]
mod statue_scene;

use std::collections::BTreeMap;

use bevy::{
    camera::RenderTarget,
    core_pipeline::prepass::{DepthPrepass, NormalPrepass},
    pbr::{ScreenSpaceAmbientOcclusion, ScreenSpaceAmbientOcclusionQualityLevel},
    prelude::*,
};
use bevy_npr_ssao::{headless::HeadlessRenderer, prelude::*};
use clap::Parser;

#[derive(Parser, Debug)]
struct Args {
    /// Square image sizes, in pixels a side.
    #[arg(long, value_delimiter = ',', default_value = "512,1024,2048")]
    sizes: Vec<u32>,
    /// Rounds timed at 512x512 (one frame of every configuration per round); larger
    /// sizes run fewer in proportion to their side, at least 4.
    #[arg(long, default_value_t = 24)]
    rounds: u32,
    /// Rings of the torus knot (48 triangles each): 4108 makes the scene 199,966
    /// triangles.
    #[arg(long, default_value_t = 4108)]
    knot_segments: u32,
    /// Only the configurations whose names contain one of these (comma-separated);
    /// Bevy's baseline is always run.
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Apps per configuration, all in the rotation: each round's frame of a
    /// configuration is the median of its apps' frames. On llvmpipe an app lands in a
    /// fast or a slow state for its whole life (the same code, its prepass 47 or 64 ms),
    /// which at 512x512 moves one app's ratio by 0.3; more apps per configuration take
    /// that lottery's median instead of one draw.
    #[arg(long, default_value_t = 1)]
    instances: usize,
}

/// One timed configuration: what the scene's surfaces are and what the camera has.
#[derive(Clone, Copy)]
struct Config {
    name: &'static str,
    standard_material: bool,
    camera: CameraSetup,
}

#[derive(Clone, Copy)]
enum CameraSetup {
    BevySsao,
    BevyPlain,
    /// Bevy's depth and normal prepasses alone: the floor under ours (its prepass and
    /// opaque pass, with no NPR stage).
    BevyPrepass,
    Ours {
        ssao: bool,
        temporal: bool,
        outlines: bool,
    },
}

const OURS: CameraSetup = CameraSetup::Ours {
    ssao: true,
    temporal: false,
    outlines: true,
};

const CONFIGS: [Config; 8] = [
    Config {
        name: "Bevy: StandardMaterial + SSAO High",
        standard_material: true,
        camera: CameraSetup::BevySsao,
    },
    Config {
        name: "ours: toon + Ssao::high() + Outlines::default()",
        standard_material: false,
        camera: OURS,
    },
    Config {
        name: "ours + TemporalAo",
        standard_material: false,
        camera: CameraSetup::Ours {
            ssao: true,
            temporal: true,
            outlines: true,
        },
    },
    Config {
        name: "ours, no Ssao",
        standard_material: false,
        camera: CameraSetup::Ours {
            ssao: false,
            temporal: false,
            outlines: true,
        },
    },
    Config {
        name: "ours, no Outlines",
        standard_material: false,
        camera: CameraSetup::Ours {
            ssao: true,
            temporal: false,
            outlines: false,
        },
    },
    Config {
        name: "ours, StandardMaterial instead of toon",
        standard_material: true,
        camera: OURS,
    },
    Config {
        name: "toon + Bevy's depth and normal prepasses, no NPR stage",
        standard_material: false,
        camera: CameraSetup::BevyPrepass,
    },
    Config {
        name: "Bevy: StandardMaterial, no SSAO",
        standard_material: true,
        camera: CameraSetup::BevyPlain,
    },
];

/// The camera of `config`, looking at the statue from the front and above.
fn spawn_camera(world: &mut World, target: Handle<Image>, camera: CameraSetup) {
    let mut entity = world.spawn((
        Camera3d::default(),
        RenderTarget::Image(target.into()),
        // Bevy's SSAO needs MSAA off; every configuration renders the same samples.
        Msaa::Off,
        Transform::from_xyz(5.5, 4.5, 7.5).looking_at(Vec3::new(0.0, 1.4, 0.0), Vec3::Y),
    ));
    match camera {
        CameraSetup::BevySsao => {
            entity.insert(ScreenSpaceAmbientOcclusion {
                quality_level: ScreenSpaceAmbientOcclusionQualityLevel::High,
                ..default()
            });
        }
        CameraSetup::BevyPlain => {}
        CameraSetup::BevyPrepass => {
            entity.insert((DepthPrepass, NormalPrepass));
        }
        CameraSetup::Ours {
            ssao,
            temporal,
            outlines,
        } => {
            if ssao {
                entity.insert(Ssao::high());
            }
            if temporal {
                entity.insert(TemporalAo::default());
            }
            if outlines {
                entity.insert(Outlines::default());
            }
        }
    }
}

/// Triangles drawn: every `Mesh3d`'s index count over three.
fn triangles(world: &mut World) -> usize {
    let handles: Vec<Handle<Mesh>> = world
        .query::<&Mesh3d>()
        .iter(world)
        .map(|mesh| mesh.0.clone())
        .collect();
    let meshes = world.resource::<Assets<Mesh>>();
    handles
        .iter()
        .filter_map(|handle| meshes.get(handle))
        .map(|mesh| mesh.indices().map_or(0, |indices| indices.len() / 3))
        .sum()
}

fn renderer(side: u32, config: &Config, knot_segments: u32) -> (HeadlessRenderer, usize) {
    let mut renderer = HeadlessRenderer::with_plugins(UVec2::splat(side), |plugins| {
        plugins.disable::<bevy::winit::WinitPlugin>()
    });
    renderer
        .app_mut()
        .add_plugins((NprPlugin, bevy::render::diagnostic::RenderDiagnosticsPlugin));
    let target = renderer.target();
    let world = renderer.app_mut().world_mut();
    statue_scene::spawn_statue(world, config.standard_material, knot_segments);
    spawn_camera(world, target, config.camera);
    let triangles = triangles(world);
    renderer
        .settle()
        .unwrap_or_else(|e| panic!("{}: {e}", config.name));
    renderer.clear_timings();
    (renderer, triangles)
}

/// The value at `q` (0 to 1) of sorted `values`.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn sorted(values: &[f64]) -> Vec<f64> {
    let mut values = values.to_vec();
    values.sort_by(f64::total_cmp);
    values
}

fn main() {
    let args = Args::parse();
    let configs: Vec<&Config> = CONFIGS
        .iter()
        .enumerate()
        .filter(|(i, config)| {
            *i == 0 || args.only.is_empty() || args.only.iter().any(|o| config.name.contains(o))
        })
        .map(|(_, config)| config)
        .collect();
    let mut previous: Option<Vec<f64>> = None;
    for &side in &args.sizes {
        let instances = args.instances.max(1);
        let mut apps: Vec<HeadlessRenderer> = Vec::new();
        let mut triangle_count = 0;
        for config in &configs {
            for _ in 0..instances {
                let (app, triangles) = renderer(side, config, args.knot_segments);
                triangle_count = triangles;
                apps.push(app);
            }
        }
        let rounds = (args.rounds * 512 / side).max(4);
        let app_times = rotation::time_in_rotation(&mut apps, rounds as usize);
        // times[config][round]: the median of the configuration's apps that round.
        let times: Vec<Vec<f64>> = app_times
            .chunks(instances)
            .map(|own| {
                (0..rounds as usize)
                    .map(|round| {
                        rotation::median(&mut own.iter().map(|t| t[round]).collect::<Vec<_>>())
                    })
                    .collect()
            })
            .collect();
        println!(
            "\n### {side}x{side}: {triangle_count} triangles (a knot of {} rings; the \
             statue's has {}), {rounds} rounds, {instances} app(s) per configuration\n",
            args.knot_segments,
            statue_scene::KNOT_SEGMENTS
        );
        println!(
            "| configuration | frame ms (median) | / Bevy (median of rounds) | quartiles | \
             GPU ms by pass | rest of the frame (shadow maps, CPU) |"
        );
        println!("|---|---|---|---|---|---|");
        let mut medians = Vec::new();
        for (i, config) in configs.iter().enumerate() {
            let ratios: Vec<f64> = times[i]
                .iter()
                .zip(&times[0])
                .map(|(t, bevy)| t / bevy)
                .collect();
            let ratios = sorted(&ratios);
            let median = rotation::median(&mut times[i].clone());
            medians.push(median);
            // Each span's mean over the configuration's apps.
            let mut passes: BTreeMap<String, f64> = BTreeMap::new();
            for app in &apps[i * instances..(i + 1) * instances] {
                for (span, ms) in app.gpu_timings() {
                    *passes.entry(span).or_default() += ms / instances as f64;
                }
            }
            let rest = median - passes.values().sum::<f64>();
            let passes: Vec<String> = passes
                .iter()
                .filter(|(_, ms)| **ms >= 0.05)
                .map(|(span, ms)| format!("{span} {ms:.1}"))
                .collect();
            println!(
                "| {} | {median:.1} | {:.3} | {:.3}-{:.3} | {} | {rest:.1} |",
                config.name,
                quantile(&ratios, 0.5),
                quantile(&ratios, 0.25),
                quantile(&ratios, 0.75),
                passes.join(", ")
            );
        }
        if let Some(previous) = &previous {
            let growth: Vec<String> = configs
                .iter()
                .zip(medians.iter().zip(previous))
                .map(|(config, (now, before))| format!("{} {:.2}x", config.name, now / before))
                .collect();
            println!("\ngrowth from the previous size: {}", growth.join("; "));
        }
        previous = Some(medians);
    }
}
