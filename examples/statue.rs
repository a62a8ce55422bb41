//! The paper's AO figure: a statue-like object full of crevices on a floor, with SSAO.
//! Everything is generated: stairs, a torus knot, stacked spheres and a noise-displaced
//! sphere, no downloaded models.
//!
//! `--figure` draws the paper's statue figure in four views: raw AO, blurred AO, toon
//! shading without and with SSAO.
//!
//! ```sh
//! cargo run --example statue
//! cargo run --example statue -- --screenshot statue.png --size 512x512 --debug-view raw-ao
//! cargo run --example statue -- --screenshot figure.png --figure
//! cargo run --example statue -- --screenshot tint.png --ao-tint 0.15,0.25,0.6
//! cargo run --example statue -- --screenshot ramp.png --ramp
//! cargo run --example statue -- --screenshot summed.png --fill-light --summed
//! cargo run --example statue -- --screenshot accent.png --stone-lines accent
//! cargo run --example statue -- --screenshot ambient.png --ao-apply ambient-only
//! cargo run --example statue -- --screenshot suggestive.png --suggestive
//! ```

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

/// The statue with SSAO and outlines, or the paper's statue figure.
#[derive(Parser, Debug)]
struct Args {
    #[command(flatten)]
    scene: SceneOptions,
    /// Draw the paper's figure: raw AO, blurred AO, toon without and with SSAO.
    #[arg(long)]
    figure: bool,
    /// Use Bevy's StandardMaterial instead of ToonMaterial (to compare looks and cost).
    #[arg(long)]
    standard_material: bool,
    /// Occlusion darkens towards this sRGB colour (`Ssao::tint`), e.g. 0.15,0.25,0.6.
    #[arg(long, value_parser = parse_rgb)]
    ao_tint: Option<Color>,
    /// Shade the toon materials with a four-colour ramp (`ToonShading::ramp`): violet
    /// shade, warm half-tone, light, pale highlight.
    #[arg(long)]
    ramp: bool,
    /// A second, bluish light from the left, half as bright as the sun.
    #[arg(long)]
    fill_light: bool,
    /// Band the lights' sum (`ToonBanding::Summed`) instead of each light alone.
    #[arg(long)]
    summed: bool,
    /// Lines on the statue (not the floor), `ToonShading::outline`: drawn, hidden, or
    /// accent (`Outlines::accent_color`, a warm brown).
    #[arg(long, default_value = "drawn", value_parser = ["drawn", "hidden", "accent"])]
    stone_lines: String,
    /// Toon materials filter shadows as the camera does (`ToonShadowFilter::Camera`,
    /// Bevy's Gaussian) instead of one hardware 2x2 sample, to compare looks and cost.
    #[arg(long)]
    camera_shadow_filter: bool,
    /// How the AO meets the toon bands (`Ssao::apply`): multiply (the paper),
    /// ambient-only (direct light keeps its brightness) or band-shift (occlusion
    /// lowers whole bands).
    #[arg(long, default_value = "multiply", value_parser = ["multiply", "ambient-only", "band-shift"])]
    ao_apply: String,
    /// Also draw suggestive contours (`Outlines::suggestive`).
    #[arg(long)]
    suggestive: bool,
}

/// The `--ramp` gradient: four texels, from the unlit side to the lit.
fn warm_ramp() -> Image {
    let texels: [[u8; 4]; 4] = [
        [92, 78, 140, 255],
        [196, 150, 128, 255],
        [240, 222, 196, 255],
        [255, 250, 236, 255],
    ];
    Image::new(
        bevy::render::render_resource::Extent3d {
            width: texels.len() as u32,
            height: 1,
            depth_or_array_layers: 1,
        },
        bevy::render::render_resource::TextureDimension::D2,
        texels.concat(),
        bevy::render::render_resource::TextureFormat::Rgba8UnormSrgb,
        bevy::asset::RenderAssetUsages::default(),
    )
}

/// `--ramp`, `--summed`, `--stone-lines`, `--camera-shadow-filter` and `--fill-light` applied to
/// the statue's toon materials.
fn restyle(world: &mut World, args: &Args) {
    let ramp = args
        .ramp
        .then(|| world.resource_mut::<Assets<Image>>().add(warm_ramp()));
    let stone_lines = match args.stone_lines.as_str() {
        "hidden" => MaterialOutline::Hidden,
        "accent" => MaterialOutline::Accent,
        _ => MaterialOutline::Drawn,
    };
    for (_, material) in world.resource_mut::<Assets<ToonMaterial>>().iter_mut() {
        material.extension.ramp = ramp.clone();
        if args.summed {
            material.extension.banding = ToonBanding::Summed;
        }
        if args.camera_shadow_filter {
            material.extension.shadow_filter = ToonShadowFilter::Camera;
        }
        if material.base.base_color == statue_scene::STONE {
            material.extension.outline = stone_lines;
        }
    }
    if args.fill_light {
        world.spawn((
            DirectionalLight {
                illuminance: 2_500.0,
                color: Color::srgb(0.75, 0.85, 1.0),
                ..default()
            },
            Transform::from_xyz(-6.0, 3.0, 2.0).looking_at(Vec3::ZERO, Vec3::Y),
        ));
    }
}

/// An sRGB colour written `r,g,b`, each in `0..=1`.
fn parse_rgb(text: &str) -> Result<Color, String> {
    let channels: Vec<f32> = text
        .split(',')
        .map(|c| c.trim().parse::<f32>().map_err(|e| format!("{c:?}: {e}")))
        .collect::<Result<_, _>>()?;
    match channels[..] {
        [r, g, b] => Ok(Color::srgb(r, g, b)),
        _ => Err(format!("three channels r,g,b, not {}", channels.len())),
    }
}

fn main() {
    let args = Args::parse();
    common::run(
        "statue",
        &args.scene,
        |world, target| build_scene(world, &args, target),
        (orbit_camera, quadrants::fit_quadrants),
    );
}

#[derive(Component)]
struct Orbit;

fn build_scene(world: &mut World, args: &Args, target: CameraTarget) {
    statue_scene::spawn_statue(world, args.standard_material, statue_scene::KNOT_SEGMENTS);
    restyle(world, args);
    let camera = || {
        (
            Transform::from_xyz(5.5, 4.5, 7.5).looking_at(Vec3::new(0.0, 1.6, 0.0), Vec3::Y),
            target.bundle(),
            Orbit,
        )
    };
    if !args.figure {
        world.spawn((
            Camera3d::default(),
            Name::new("statue camera"),
            camera(),
            Ssao {
                tint: args.ao_tint.unwrap_or(Color::BLACK),
                apply: match args.ao_apply.as_str() {
                    "ambient-only" => AoApply::AmbientOnly,
                    "band-shift" => AoApply::BandShift,
                    _ => AoApply::Multiply,
                },
                ..Ssao::high()
            },
            Outlines {
                suggestive: args.suggestive.then(SuggestiveStyle::default),
                ..default()
            },
        ));
        return;
    }
    // The paper's statue figure: raw AO, blurred AO, toon without and with SSAO.
    for quadrant in 0..4 {
        let mut entity = world.spawn((
            Camera3d::default(),
            Camera {
                order: quadrant as isize,
                ..default()
            },
            camera(),
            Quadrant(quadrant),
        ));
        match quadrant {
            0 => entity.insert((Ssao::high(), NprDebugView::RawAo)),
            1 => entity.insert((Ssao::high(), NprDebugView::BlurredAo)),
            2 => entity.insert(NprDebugView::Off),
            _ => entity.insert((Ssao::high(), NprDebugView::Off)),
        };
    }
}

/// Slowly orbits the camera in a window; static in screenshots (no time passes there
/// before pipelines settle, and the capture waits for a stable image).
fn orbit_camera(
    time: Res<Time>,
    windows: Query<(), With<Window>>,
    mut cameras: Query<&mut Transform, With<Orbit>>,
) {
    if windows.is_empty() {
        return;
    }
    for mut transform in &mut cameras {
        transform.rotate_around(Vec3::ZERO, Quat::from_rotation_y(0.1 * time.delta_secs()));
    }
}
