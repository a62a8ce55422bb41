//! What each camera's NPR stages hold on the GPU, read from `NprMemory` (the textures as
//! the render world allocated them), at 1920x1080 and 3840x2160, for the presets, the
//! temporal accumulation, the outlines and everything at once. Prints the README's
//! table (Markdown) and each configuration's textures.
//!
//! ```sh
//! cargo run --features inspector,headless --example memory
//! ```

use bevy::{camera::RenderTarget, prelude::*};
use bevy_npr_ssao::{
    headless::HeadlessRenderer,
    memory::{NprMemory, NprTexture},
    prelude::*,
};

/// A configuration of one camera: its name and what it puts on the camera and scene.
struct Config {
    name: &'static str,
    spawn: fn(&mut EntityWorldMut),
    /// An `EntityOutline` on the box (the entity mask).
    entity_line: bool,
}

const CONFIGS: [Config; 6] = [
    Config {
        name: "`Ssao::low()`",
        spawn: |c| {
            c.insert(Ssao::low());
        },
        entity_line: false,
    },
    Config {
        name: "`Ssao::high()`",
        spawn: |c| {
            c.insert(Ssao::high());
        },
        entity_line: false,
    },
    Config {
        name: "`Ssao::high()` + `TemporalAo`",
        spawn: |c| {
            c.insert((Ssao::high(), TemporalAo::default()));
        },
        entity_line: false,
    },
    Config {
        name: "`Outlines::default()`",
        spawn: |c| {
            c.insert(Outlines::default());
        },
        entity_line: false,
    },
    Config {
        name: "`high()` + `TemporalAo` + `Outlines::default()`",
        spawn: |c| {
            c.insert((Ssao::high(), TemporalAo::default(), Outlines::default()));
        },
        entity_line: false,
    },
    Config {
        name: "everything: `ultra()` + `TemporalAo` + `AmbientOnly` + `Outlines` (wide lines, suggestive) + an `EntityOutline`",
        spawn: |c| {
            c.insert((
                Ssao {
                    apply: AoApply::AmbientOnly,
                    ..Ssao::ultra()
                },
                TemporalAo::default(),
                Outlines {
                    silhouette: Some(SilhouetteStyle {
                        width: 8.0,
                        ..default()
                    }),
                    suggestive: Some(SuggestiveStyle::default()),
                    ..default()
                },
            ));
        },
        entity_line: true,
    },
];

/// The textures of one configuration at `size` (and the shared ones).
fn measure(config: &Config, size: UVec2) -> (Vec<NprTexture>, Vec<NprTexture>) {
    let mut renderer = HeadlessRenderer::with_plugins(size, |plugins| {
        plugins.disable::<bevy::winit::WinitPlugin>()
    });
    renderer.app_mut().add_plugins(NprPlugin);
    let target = renderer.target();
    let world = renderer.app_mut().world_mut();
    let cube = world
        .resource_mut::<Assets<Mesh>>()
        .add(Cuboid::from_length(1.0));
    let floor = world
        .resource_mut::<Assets<Mesh>>()
        .add(Plane3d::default().mesh().size(20.0, 20.0));
    // Toon, as a game with this plugin draws: a camera that sees only toon meshes has
    // them apply its AO (the shared material AO texture, at the target's size).
    let material = world
        .resource_mut::<Assets<ToonMaterial>>()
        .add(ToonMaterial::default());
    world.spawn((Mesh3d(floor), MeshMaterial3d(material.clone())));
    let mut cube = world.spawn((
        Mesh3d(cube),
        MeshMaterial3d(material),
        Transform::from_xyz(0.0, 0.5, 0.0),
    ));
    if config.entity_line {
        cube.insert(EntityOutline::default());
    }
    let mut camera = world.spawn((
        Camera3d::default(),
        RenderTarget::Image(target.into()),
        Transform::from_xyz(2.0, 1.6, 2.4).looking_at(Vec3::new(0.0, 0.3, 0.0), Vec3::Y),
    ));
    (config.spawn)(&mut camera);
    let camera = camera.id();
    renderer.render().expect("renders");
    let report = renderer.app_mut().world().resource::<NprMemory>().report();
    let textures = report.cameras.get(&camera).cloned().unwrap_or_default();
    (textures, report.shared)
}

fn mib(bytes: u64) -> f64 {
    bytes as f64 / (1024.0 * 1024.0)
}

fn main() {
    let sizes = [UVec2::new(1920, 1080), UVec2::new(3840, 2160)];
    let mut rows = Vec::new();
    for config in &CONFIGS {
        let mut cells = Vec::new();
        for size in sizes {
            let (textures, shared) = measure(config, size);
            let bytes: u64 = textures.iter().chain(&shared).map(NprTexture::bytes).sum();
            let pixels = u64::from(size.x) * u64::from(size.y);
            println!("{} at {}x{}:", config.name, size.x, size.y);
            for t in textures.iter().chain(&shared) {
                println!(
                    "  {:<24} {:?} {}x{} x{} mips: {:.2} MiB",
                    t.label,
                    t.format,
                    t.size.x,
                    t.size.y,
                    t.mip_levels,
                    mib(t.bytes())
                );
            }
            cells.push(format!(
                "{:.1} MiB ({:.2} B/px)",
                mib(bytes),
                bytes as f64 / pixels as f64
            ));
        }
        rows.push(format!("| {} | {} | {} |", config.name, cells[0], cells[1]));
    }
    println!();
    println!("| camera | 1920x1080 | 3840x2160 |");
    println!("|---|---|---|");
    for row in rows {
        println!("{row}");
    }
}
