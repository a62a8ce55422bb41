//! A glTF scene toon-shaded in one line: `ToonScene` on the scene's root converts every
//! `StandardMaterial` the file brings (a skinned character playing its "Wave" clip,
//! trees with alpha-masked leaf cards, textured crates and a barrel, a rock, a lantern
//! with a blended glass that stays `StandardMaterial` by name), lit by the scene's own
//! ambient light (`ToonAmbient::Scene`).
//!
//! The file, `assets/models/camp.glb`, is made by `assets/make_camp.py`.
//!
//! ```sh
//! cargo run --example gltf_scene
//! cargo run --example gltf_scene -- --screenshot camp.png --frames 30
//! cargo run --example gltf_scene -- --screenshot camp_pbr.png --standard
//! ```

#[path = "common/mod.rs"]
mod common;

use bevy::{prelude::*, world_serialization::WorldInstanceReady};
use bevy_npr_ssao::{headless::AwaitedAssets, prelude::*};
use clap::Parser;
use common::{CameraTarget, SceneClock, SceneOptions};

/// The camp scene from `assets/models/camp.glb`, toon-shaded.
#[derive(Parser, Debug, Clone)]
struct Args {
    #[command(flatten)]
    scene: SceneOptions,
    /// Leave the scene's StandardMaterials as they are (Bevy's PBR, to compare).
    #[arg(long)]
    standard: bool,
    /// Shade with the fixed `shadow_color` instead of the scene's ambient light.
    #[arg(long)]
    fixed_ambient: bool,
    /// Select the character: an orange `EntityOutline` line, drawn through the crates
    /// and trees (x-ray).
    #[arg(long)]
    select: bool,
}

const SCENE: &str = "models/camp.glb";

fn main() {
    let args = Args::parse();
    let options = args.scene.clone();
    common::run(
        "gltf_scene",
        &options,
        move |world, target| build_scene(world, target, &args),
        animate,
    );
}

/// The clip to play, found when the scene has spawned, and whether the character is
/// selected.
#[derive(Component)]
struct Wave {
    graph: Handle<AnimationGraph>,
    clip: AnimationNodeIndex,
    select: bool,
}

fn build_scene(world: &mut World, target: CameraTarget, args: &Args) {
    let assets = world.resource::<AssetServer>().clone();
    let scene = assets.load(GltfAssetLabel::Scene(0).from_asset(SCENE));
    let clip = assets.load(GltfAssetLabel::Animation(0).from_asset(SCENE));
    // Headless renders wait for the file (and the clip) before they count frames.
    world.insert_resource(AwaitedAssets(vec![
        scene.clone().untyped(),
        clip.clone().untyped(),
    ]));
    let (graph, clip) = AnimationGraph::from_clip(clip);
    let graph = world.resource_mut::<Assets<AnimationGraph>>().add(graph);

    let ambient = if args.fixed_ambient {
        ToonAmbient::Fixed
    } else {
        ToonAmbient::Scene
    };
    let mut root = world.spawn((
        WorldAssetRoot(scene),
        Wave {
            graph,
            clip,
            select: args.select,
        },
    ));
    root.observe(start_waving);
    if !args.standard {
        // The one line: every material of the scene, toon-shaded; the glass stays PBR.
        root.insert(
            ToonScene::new(ToonShading {
                ambient,
                ..default()
            })
            .with_material("Glass", ToonChoice::Standard),
        );
    }

    world.spawn((
        DirectionalLight {
            illuminance: 2_500.0,
            shadow_maps_enabled: true,
            ..default()
        },
        ToonLight::default(),
        Transform::from_xyz(3.0, 6.0, 4.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    world.spawn((
        Camera3d::default(),
        Camera {
            clear_color: ClearColorConfig::Custom(Color::srgb(0.55, 0.72, 0.9)),
            ..default()
        },
        Transform::from_xyz(0.6, 1.7, 4.6).looking_at(Vec3::new(0.0, 0.8, -0.6), Vec3::Y),
        // A cool sky light: with `ToonAmbient::Scene` it lights the shade.
        AmbientLight {
            color: Color::srgb(0.75, 0.85, 1.0),
            brightness: 350.0,
            ..default()
        },
        Ssao::high(),
        Outlines::default(),
        target.bundle(),
    ));
}

/// Starts the clip on the scene's animation player once the scene has spawned, and
/// selects the character's meshes (`--select`).
fn start_waving(
    ready: On<WorldInstanceReady>,
    mut commands: Commands,
    waves: Query<&Wave>,
    children: Query<&Children>,
    mut players: Query<&mut AnimationPlayer>,
    meshes: Query<&Name, With<Mesh3d>>,
) {
    let Ok(wave) = waves.get(ready.entity) else {
        return;
    };
    for entity in children.iter_descendants(ready.entity) {
        // The skinned mesh's primitives are named after it ("Character.Tunic").
        if wave.select
            && meshes
                .get(entity)
                .is_ok_and(|name| name.starts_with("Character"))
        {
            commands
                .entity(entity)
                .insert(EntityOutline::x_ray(Color::srgb(1.0, 0.55, 0.1)));
        }
        if let Ok(mut player) = players.get_mut(entity) {
            player.play(wave.clip).repeat().pause();
            commands
                .entity(entity)
                .insert(AnimationGraphHandle(wave.graph.clone()));
        }
    }
}

/// The clip follows the example's clock, so a headless `--frames N` shows the same
/// pose on every machine.
fn animate(clock: Res<SceneClock>, waves: Query<&Wave>, mut players: Query<&mut AnimationPlayer>) {
    let Some(wave) = waves.iter().next() else {
        return;
    };
    for mut player in &mut players {
        if let Some(active) = player.animation_mut(wave.clip) {
            // The clip is two seconds long.
            active.seek_to(clock.seconds % 2.0);
        }
    }
}
