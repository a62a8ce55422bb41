//! What every scene example shares: the command-line options they all take and
//! running either in a window or headless for `--screenshot` and `--bench`.

use bevy::{camera::RenderTarget, prelude::*, render::view::Msaa};
use bevy_npr_ssao::{headless::HeadlessRenderer, prelude::*};
use clap::builder::{PossibleValuesParser, TypedValueParser};

mod size;

/// Options every scene example takes; each example flattens them into its own
/// `Parser`, beside the flags only it understands.
#[derive(clap::Args, Debug, Clone)]
pub struct SceneOptions {
    /// Render headless, save a PNG here and exit.
    #[arg(long)]
    pub screenshot: Option<std::path::PathBuf>,
    /// Window or image size, as WIDTHxHEIGHT.
    #[arg(long, default_value = "1024x768", value_parser = size::parse_size)]
    pub size: UVec2,
    /// Show an NPR buffer instead of the scene.
    #[arg(long, value_parser = debug_view_parser())]
    pub debug_view: Option<NprDebugView>,
    /// Render headless for this many frames after warm-up and print the mean frame time
    /// and per-pass GPU times (milliseconds) as one line of JSON.
    #[arg(long, num_args = 0..=1, default_missing_value = "100")]
    pub bench: Option<u32>,
    /// With `--screenshot`: run this many frames of the animation (1/30 s each) before
    /// the capture, to show the scene moves. 0 captures the still scene.
    #[arg(long, default_value_t = 0)]
    pub frames: u32,
    /// With `--screenshot` and `--frames`: also save the scene after this many frames
    /// (fewer than `--frames`), as `<screenshot>_at_<N>.png` beside it, from the same
    /// run (the animation stands still while it is captured).
    #[arg(long)]
    pub also_at: Option<u32>,
    /// Samples per pixel of the camera's MSAA: 1 (off), 2, 4 or 8.
    #[arg(long, default_value = "1", value_parser = msaa_parser())]
    pub msaa: Msaa,
}

/// `--msaa`: the sample counts Bevy's `Msaa` has.
fn msaa_parser() -> impl TypedValueParser<Value = Msaa> {
    PossibleValuesParser::new(["1", "2", "4", "8"]).map(|samples| match samples.as_str() {
        "2" => Msaa::Sample2,
        "4" => Msaa::Sample4,
        "8" => Msaa::Sample8,
        _ => Msaa::Off,
    })
}

/// The `--debug-view` name of a view. The match is exhaustive so that a new view
/// cannot be added to the library without a name here.
fn debug_view_name(view: NprDebugView) -> &'static str {
    match view {
        NprDebugView::Off => "off",
        NprDebugView::Depth => "depth",
        NprDebugView::Normals => "normals",
        NprDebugView::RawAo => "raw-ao",
        NprDebugView::BlurredAo => "blurred-ao",
        NprDebugView::Edges => "edges",
        NprDebugView::BevySsao => "bevy-ssao",
    }
}

/// The views `--debug-view` offers: every one but `BevySsao`, which shows Bevy's own
/// SSAO and no scene example's camera has it (the scene would be drawn instead).
fn debug_view_parser() -> impl TypedValueParser<Value = NprDebugView> {
    let offered = || {
        NprDebugView::ALL
            .into_iter()
            .filter(|&view| view != NprDebugView::BevySsao)
    };
    PossibleValuesParser::new(offered().map(debug_view_name)).map(move |name| {
        offered()
            .find(|&view| debug_view_name(view) == name)
            .expect("clap only passes the possible values")
    })
}

/// Where the scene's camera renders, the debug view it shows and its MSAA.
#[derive(Clone)]
pub struct CameraTarget {
    target: Option<RenderTarget>,
    debug_view: NprDebugView,
    msaa: Msaa,
}

impl SceneOptions {
    fn camera_target(&self, target: Option<RenderTarget>) -> CameraTarget {
        CameraTarget {
            target,
            debug_view: self.debug_view.unwrap_or_default(),
            msaa: self.msaa,
        }
    }
}

impl CameraTarget {
    /// Components every example camera gets: its target, the debug view and MSAA.
    pub fn bundle(&self) -> impl Bundle {
        (
            self.target.clone().unwrap_or_default(),
            self.debug_view,
            self.msaa,
        )
    }
}

/// Time the examples animate by. In a window it follows the clock; headless it stands
/// still while shaders compile, then advances 1/30 s per frame, so `--frames N` shows
/// the same moment on every machine.
#[derive(Resource, Default)]
pub struct SceneClock {
    /// Seconds of animation so far.
    pub seconds: f32,
    /// Whether time passes.
    pub running: bool,
    /// Fixed step per frame; `None` follows real time.
    pub step: Option<f32>,
}

fn advance_clock(time: Res<Time>, mut clock: ResMut<SceneClock>) {
    if clock.running {
        clock.seconds += clock.step.unwrap_or(time.delta_secs());
    }
}

/// Assets from the repository's `assets/` wherever the example binary is started
/// (Bevy looks beside the executable unless cargo started it).
fn asset_plugin() -> AssetPlugin {
    AssetPlugin {
        file_path: concat!(env!("CARGO_MANIFEST_DIR"), "/assets").into(),
        ..default()
    }
}

/// A headless renderer with the plugin, the scene and its animation, for
/// `--screenshot` and `--bench`.
fn headless<M>(
    options: &SceneOptions,
    scene: impl FnOnce(&mut World, CameraTarget),
    update: impl IntoScheduleConfigs<bevy::ecs::system::ScheduleSystem, M>,
) -> HeadlessRenderer {
    let mut renderer = HeadlessRenderer::with_plugins(options.size, |plugins| {
        plugins
            .disable::<bevy::winit::WinitPlugin>()
            .set(asset_plugin())
    });
    renderer
        .app_mut()
        .add_plugins(NprPlugin)
        .insert_resource(SceneClock {
            step: Some(1.0 / 30.0),
            ..default()
        })
        .add_systems(Update, (advance_clock, update).chain());
    let target = options.camera_target(Some(RenderTarget::Image(renderer.target().into())));
    scene(renderer.app_mut().world_mut(), target);
    renderer
}

/// Where `--also-at N` saves its screenshot: `<stem>_at_<N>.png` beside `path`.
fn early_path(path: &std::path::Path, frames: u32) -> std::path::PathBuf {
    let stem = path.file_stem().unwrap_or_default().to_string_lossy();
    path.with_file_name(format!("{stem}_at_{frames}.png"))
}

fn set_clock(renderer: &mut HeadlessRenderer, running: bool) {
    renderer
        .app_mut()
        .world_mut()
        .resource_mut::<SceneClock>()
        .running = running;
}

/// Runs the example with its parsed options: in a window, headless to a PNG
/// (`--screenshot`), or headless for timings (`--bench`). `scene` builds the scene
/// into the world, inserting [`CameraTarget::bundle`] on every camera it spawns;
/// `update` animates it.
pub fn run<M>(
    title: &str,
    options: &SceneOptions,
    scene: impl FnOnce(&mut World, CameraTarget),
    update: impl IntoScheduleConfigs<bevy::ecs::system::ScheduleSystem, M>,
) {
    if let Some(frames) = options.bench {
        let mut renderer = headless(options, scene, update);
        renderer.app_mut().add_plugins((
            bevy::render::diagnostic::RenderDiagnosticsPlugin,
            bevy::diagnostic::FrameTimeDiagnosticsPlugin::default(),
        ));
        renderer.settle().unwrap_or_else(|e| panic!("{title}: {e}"));
        set_clock(&mut renderer, true);
        // Drop warm-up measurements: only the benchmarked frames count.
        renderer.clear_timings();
        for _ in 0..frames {
            renderer.update().unwrap_or_else(|e| panic!("{title}: {e}"));
        }
        let store = renderer
            .app_mut()
            .world()
            .resource::<bevy::diagnostic::DiagnosticsStore>();
        let frame_ms = store
            .get(&bevy::diagnostic::FrameTimeDiagnosticsPlugin::FRAME_TIME)
            .and_then(|d| d.average())
            .unwrap_or(f64::NAN);
        let passes: Vec<String> = renderer
            .gpu_timings()
            .into_iter()
            .map(|(span, ms)| format!("\"{span}\":{ms:.4}"))
            .collect();
        println!(
            "{{\"example\":\"{title}\",\"size\":[{},{}],\"frames\":{frames},\"frame_ms\":{frame_ms:.3},\"gpu_ms\":{{{}}}}}",
            options.size.x,
            options.size.y,
            passes.join(",")
        );
        return;
    }
    match options.screenshot.clone() {
        Some(path) => {
            if options.also_at.is_some_and(|n| n >= options.frames) {
                eprintln!("{title}: --also-at must be less than --frames");
                std::process::exit(2);
            }
            let mut renderer = headless(options, scene, update);
            let frame = if options.frames == 0 {
                renderer.render()
            } else {
                renderer.settle().and_then(|_| {
                    set_clock(&mut renderer, true);
                    for frame in 0..options.frames {
                        if options.also_at == Some(frame) {
                            let path = early_path(&path, frame);
                            set_clock(&mut renderer, false);
                            renderer
                                .capture()?
                                .save_png(&path)
                                .expect("write the screenshot");
                            set_clock(&mut renderer, true);
                            println!("saved {}", path.display());
                        }
                        renderer.update()?;
                    }
                    renderer.capture()
                })
            }
            .unwrap_or_else(|e| {
                eprintln!("{title}: {e}");
                std::process::exit(1);
            });
            frame.save_png(&path).expect("write the screenshot");
            println!("saved {}", path.display());
        }
        None => {
            let mut app = App::new();
            app.add_plugins((
                DefaultPlugins
                    .set(WindowPlugin {
                        primary_window: Some(Window {
                            title: title.into(),
                            resolution: (options.size.x, options.size.y).into(),
                            ..default()
                        }),
                        ..default()
                    })
                    .set(asset_plugin()),
                NprPlugin,
            ));
            #[cfg(feature = "inspector")]
            app.add_plugins(bevy_npr_ssao::inspector::NprInspectorPlugin);
            app.insert_resource(SceneClock {
                running: true,
                ..default()
            })
            .add_systems(Update, (advance_clock, update).chain());
            scene(app.world_mut(), options.camera_target(None));
            app.run();
        }
    }
}
