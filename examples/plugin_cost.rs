//! What `NprPlugin` costs a camera that uses none of its components: the same scene
//! rendered by two apps in one process, one with the plugin and one without, frame by
//! frame in alternating order (A B, B A, ...) so that drift of the machine's speed
//! falls on both. Prints the median frame time of each, their ratio, and the quartiles
//! of the per-pair ratios (how much to trust it).
//!
//! ```sh
//! cargo run --features inspector,headless --example plugin_cost -- --pairs 400 --size 64x64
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
    /// Frame pairs timed: one frame of each app per pair.
    #[arg(long, default_value_t = 200)]
    pairs: u32,
    /// Spheres in the scene (5,120 triangles each).
    #[arg(long, default_value_t = 40)]
    spheres: u32,
    /// A control: neither app has the plugin, so the ratio shows the measurement's own
    /// bias and spread.
    #[arg(long)]
    control: bool,
}

/// A floor, `spheres` icospheres in a ring and a shadow-casting sun, seen by a plain
/// camera (Bevy's default MSAA, no prepass).
fn spawn_scene(world: &mut World, target: Handle<Image>, spheres: u32) {
    let sphere = world
        .resource_mut::<Assets<Mesh>>()
        .add(Sphere::new(0.5).mesh().ico(4).expect("ico(4) is valid"));
    let floor = world
        .resource_mut::<Assets<Mesh>>()
        .add(Plane3d::default().mesh().size(40.0, 40.0));
    let material = world
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial::from_color(Color::srgb(0.8, 0.7, 0.6)));
    world.spawn((Mesh3d(floor), MeshMaterial3d(material.clone())));
    for i in 0..spheres {
        let angle = i as f32 / spheres as f32 * std::f32::consts::TAU;
        let radius = 3.0 + (i % 4) as f32 * 1.5;
        world.spawn((
            Mesh3d(sphere.clone()),
            MeshMaterial3d(material.clone()),
            Transform::from_xyz(radius * angle.cos(), 0.5, radius * angle.sin()),
        ));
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
        Transform::from_xyz(0.0, 9.0, 12.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
}

fn renderer(args: &Args, with_plugin: bool) -> HeadlessRenderer {
    let mut renderer = HeadlessRenderer::with_plugins(args.size, |plugins| {
        plugins.disable::<bevy::winit::WinitPlugin>()
    });
    if with_plugin {
        renderer.app_mut().add_plugins(NprPlugin);
    }
    let target = renderer.target();
    spawn_scene(renderer.app_mut().world_mut(), target, args.spheres);
    renderer.settle().unwrap_or_else(|e| panic!("{e}"));
    renderer
}

fn main() {
    let args = Args::parse();
    let mut apps = [renderer(&args, !args.control), renderer(&args, false)];
    // Each app goes first in every other pair.
    let [mut with_ms, mut without_ms]: [Vec<f64>; 2] =
        rotation::time_in_rotation(&mut apps, args.pairs as usize)
            .try_into()
            .expect("two apps");
    let mut pair_ratios: Vec<f64> = with_ms
        .iter()
        .zip(&without_ms)
        .map(|(a, b)| a / b)
        .collect();
    let (with_median, without_median) = (
        rotation::median(&mut with_ms),
        rotation::median(&mut without_ms),
    );
    pair_ratios.sort_by(f64::total_cmp);
    let quartile = |q: usize| pair_ratios[(pair_ratios.len() - 1) * q / 4];
    println!(
        "{{\"control\":{},\"size\":[{},{}],\"spheres\":{},\"pairs\":{},\
         \"with_plugin_ms\":{with_median:.3},\"without_plugin_ms\":{without_median:.3},\
         \"ratio\":{:.4},\"pair_ratio_quartiles\":[{:.4},{:.4},{:.4}]}}",
        args.control,
        args.size.x,
        args.size.y,
        args.spheres,
        args.pairs,
        with_median / without_median,
        quartile(1),
        quartile(2),
        quartile(3),
    );
}
