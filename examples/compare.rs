//! Per-camera styling, as in the paper's first figure: the same scene through four
//! cameras in a 2x2 split, each with its own components: toon shading only (top left),
//! + SSAO (top right), + outlines (bottom left), both (bottom right).
//!
//! ```sh
//! cargo run --example compare
//! cargo run --example compare -- --screenshot compare.png --size 1024x768
//! cargo run --example compare -- --screenshot mixed.png --mixed-ao
//! ```
//!
//! `--mixed-ao`: the two cameras with SSAO apply it differently (`Ssao::apply`):
//! ambient only (top right) and band shift (bottom right).

#[path = "common/mod.rs"]
mod common;
#[path = "common/quadrants.rs"]
mod quadrants;
#[path = "common/statue_scene.rs"]
mod statue_scene;

use bevy::prelude::*;
use bevy_npr_ssao::prelude::*;
use clap::Parser;
use common::{CameraTarget, SceneOptions};
use quadrants::Quadrant;

/// The statue through four cameras: toon only, + SSAO, + outlines, both.
#[derive(Parser, Debug)]
struct Args {
    #[command(flatten)]
    scene: SceneOptions,
    /// Use Bevy's StandardMaterial instead of ToonMaterial (to compare looks and cost).
    #[arg(long)]
    standard_material: bool,
    /// The SSAO cameras apply their AO as ambient only (top right) and band shift
    /// (bottom right) instead of multiplying it.
    #[arg(long)]
    mixed_ao: bool,
}

fn main() {
    let args = Args::parse();
    common::run(
        "compare",
        &args.scene,
        |world, target| build_scene(world, &args, target),
        quadrants::fit_quadrants,
    );
}

fn build_scene(world: &mut World, args: &Args, target: CameraTarget) {
    statue_scene::spawn_statue(world, args.standard_material, statue_scene::KNOT_SEGMENTS);
    for quadrant in 0..4u32 {
        let mut camera = world.spawn((
            Camera3d::default(),
            // The inspector lists cameras by name.
            Name::new(
                [
                    "toon only",
                    "toon + SSAO",
                    "toon + outlines",
                    "toon + SSAO + outlines",
                ][quadrant as usize],
            ),
            Camera {
                order: quadrant as isize,
                ..default()
            },
            Transform::from_xyz(5.5, 4.5, 7.5).looking_at(Vec3::new(0.0, 1.6, 0.0), Vec3::Y),
            target.bundle(),
            Quadrant(quadrant),
        ));
        if quadrant % 2 == 1 {
            let apply = match (args.mixed_ao, quadrant) {
                (false, _) => AoApply::Multiply,
                (true, 1) => AoApply::AmbientOnly,
                (true, _) => AoApply::BandShift,
            };
            camera.insert(Ssao {
                apply,
                ..Ssao::high()
            });
        }
        if quadrant >= 2 {
            camera.insert(Outlines::default());
        }
    }
}
