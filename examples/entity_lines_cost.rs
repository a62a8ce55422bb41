//! What per-entity lines (`EntityOutline`) cost: the same scene of 1,000 spheres seen by
//! an NPR camera (`Ssao::high()`, `Outlines::default()`), in one app per count of
//! marked spheres (0, 1, 100, 1,000 by default), frame by frame in rotating order so
//! that drift of the machine's speed falls on all. Prints, per count, the median frame
//! time, its ratio to the unmarked app's with the quartiles of the per-round ratios,
//! and the mean GPU time of the mask and line passes.
//!
//! ```sh
//! cargo run --features inspector,headless --example entity_lines_cost -- --rounds 60
//! ```

#[path = "common/rotation.rs"]
mod rotation;
#[path = "common/size.rs"]
mod size;

use bevy::{camera::RenderTarget, prelude::*};
use bevy_npr_ssao::{headless::HeadlessRenderer, prelude::*};
use clap::Parser;

#[derive(Parser, Debug)]
struct Args {
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "512x512", value_parser = size::parse_size)]
    size: UVec2,
    /// Rounds timed: one frame of every app per round.
    #[arg(long, default_value_t = 40)]
    rounds: u32,
    /// Spheres in the scene (320 triangles each), on a square grid.
    #[arg(long, default_value_t = 1000)]
    spheres: u32,
    /// How many of them are marked, one app each, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0,1,100,1000")]
    marked: Vec<u32>,
}

/// A floor, `spheres` icospheres on a grid, a shadowed sun and the NPR camera; the
/// first `marked` spheres get an orange `EntityOutline`.
fn spawn_scene(world: &mut World, target: Handle<Image>, spheres: u32, marked: u32) {
    let sphere = world
        .resource_mut::<Assets<Mesh>>()
        .add(Sphere::new(0.3).mesh().ico(2).expect("ico(2) is valid"));
    let floor = world
        .resource_mut::<Assets<Mesh>>()
        .add(Plane3d::default().mesh().size(60.0, 60.0));
    let material = world
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial::from_color(Color::srgb(0.8, 0.7, 0.6)));
    world.spawn((Mesh3d(floor), MeshMaterial3d(material.clone())));
    let side = (spheres as f32).sqrt().ceil() as u32;
    for i in 0..spheres {
        let (x, z) = ((i % side) as f32, (i / side) as f32);
        let offset = (side as f32 - 1.0) * 0.5;
        let mut entity = world.spawn((
            Mesh3d(sphere.clone()),
            MeshMaterial3d(material.clone()),
            Transform::from_xyz((x - offset) * 0.8, 0.3, (z - offset) * 0.8),
        ));
        if i < marked {
            entity.insert(EntityOutline::line(Color::srgb(1.0, 0.55, 0.1)));
        }
    }
    world.spawn((
        DirectionalLight {
            shadow_maps_enabled: true,
            ..default()
        },
        Transform::from_xyz(3.0, 6.0, 2.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    world.spawn((
        Camera3d::default(),
        RenderTarget::Image(target.into()),
        Transform::from_xyz(0.0, 22.0, 22.0).looking_at(Vec3::ZERO, Vec3::Y),
        Ssao::high(),
        Outlines::default(),
    ));
}

fn renderer(args: &Args, marked: u32) -> HeadlessRenderer {
    let mut renderer = HeadlessRenderer::with_plugins(args.size, |plugins| {
        plugins.disable::<bevy::winit::WinitPlugin>()
    });
    renderer
        .app_mut()
        .add_plugins((NprPlugin, bevy::render::diagnostic::RenderDiagnosticsPlugin));
    let target = renderer.target();
    spawn_scene(renderer.app_mut().world_mut(), target, args.spheres, marked);
    renderer.settle().unwrap_or_else(|e| panic!("{e}"));
    renderer.clear_timings();
    renderer
}

fn main() {
    let args = Args::parse();
    let mut apps: Vec<HeadlessRenderer> = args
        .marked
        .iter()
        .map(|&marked| renderer(&args, marked.min(args.spheres)))
        .collect();
    let times = rotation::time_in_rotation(&mut apps, args.rounds as usize);
    let baseline = times[0].clone();
    for ((marked, app), times) in args.marked.iter().zip(&apps).zip(&times) {
        let mut ratios: Vec<f64> = times.iter().zip(&baseline).map(|(t, b)| t / b).collect();
        ratios.sort_by(f64::total_cmp);
        let quartile = |q: usize| ratios[(ratios.len() - 1) * q / 4];
        let gpu: Vec<String> = app
            .gpu_timings()
            .into_iter()
            .filter(|(span, _)| span.starts_with("npr/entity"))
            .map(|(span, ms)| format!("\"{span}\":{ms:.3}"))
            .collect();
        println!(
            "{{\"marked\":{marked},\"spheres\":{},\"size\":[{},{}],\"rounds\":{},\
             \"frame_ms\":{:.3},\"ratio_to_first\":{:.4},\"ratio_quartiles\":[{:.4},{:.4},{:.4}],\
             \"gpu_ms\":{{{}}}}}",
            args.spheres,
            args.size.x,
            args.size.y,
            args.rounds,
            rotation::median(&mut times.clone()),
            quartile(2),
            quartile(1),
            quartile(2),
            quartile(3),
            gpu.join(",")
        );
    }
}
