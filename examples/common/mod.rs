//! What every example shares: command-line options and running either in a window or
//! headless for `--screenshot`.

use bevy::{camera::RenderTarget, prelude::*};
use bevy_npr_ssao::{headless::HeadlessRenderer, prelude::*};
use clap::Parser;

mod size;

/// Options every example takes.
#[derive(Parser, Debug, Clone)]
pub struct Options {
    /// Render headless, save a PNG here and exit.
    #[arg(long)]
    pub screenshot: Option<std::path::PathBuf>,
    /// Window or image size, as WIDTHxHEIGHT.
    #[arg(long, default_value = "1024x768", value_parser = size::parse_size)]
    pub size: UVec2,
    /// Show an NPR buffer instead of the scene.
    #[arg(long, value_enum)]
    pub debug_view: Option<DebugViewArg>,
    /// Render headless for this many frames after warm-up and print the mean frame time
    /// and per-pass GPU times (milliseconds) as one line of JSON.
    #[arg(long, num_args = 0..=1, default_missing_value = "100")]
    pub bench: Option<u32>,
    /// With `--screenshot`: run this many frames of the animation (1/30 s each) before
    /// the capture, to show the scene moves. 0 captures the still scene.
    #[arg(long, default_value_t = 0)]
    pub frames: u32,
    /// (forest) Turn SSAO, outlines and shadows off, to measure what they cost.
    #[arg(long)]
    pub effects_off: bool,
    /// (forest) No shadow maps (SSAO and outlines stay): to see what the shadows draw.
    #[arg(long)]
    pub no_shadows: bool,
    /// (forest) Keep the camera still while the scene animates.
    #[arg(long)]
    pub still_camera: bool,
    /// (statue) Draw the paper's figure: raw AO, blurred AO, toon without and with SSAO.
    #[arg(long)]
    pub figure: bool,
    /// Use Bevy's StandardMaterial instead of ToonMaterial (to compare looks and cost).
    #[arg(long)]
    pub standard_material: bool,
}

/// `--debug-view` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum DebugViewArg {
    RawAo,
    BlurredAo,
    Normals,
    Depth,
    Edges,
}

impl From<DebugViewArg> for NprDebugView {
    fn from(arg: DebugViewArg) -> Self {
        match arg {
            DebugViewArg::RawAo => NprDebugView::RawAo,
            DebugViewArg::BlurredAo => NprDebugView::BlurredAo,
            DebugViewArg::Normals => NprDebugView::Normals,
            DebugViewArg::Depth => NprDebugView::Depth,
            DebugViewArg::Edges => NprDebugView::Edges,
        }
    }
}

/// Builds the scene into `world`; `camera` is inserted on the camera the scene spawns.
pub type SceneBuilder = fn(&mut World, &Options, CameraTarget);

/// Where the scene's camera renders.
#[derive(Clone)]
pub struct CameraTarget(pub Option<RenderTarget>);

impl CameraTarget {
    /// Components every example camera gets: its target and the debug view.
    pub fn bundle(&self, options: &Options) -> impl Bundle {
        (
            self.0.clone().unwrap_or_default(),
            options
                .debug_view
                .map(NprDebugView::from)
                .unwrap_or_default(),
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

/// A headless renderer with the plugin, the scene and its animation, for
/// `--screenshot` and `--bench`.
fn headless<M>(
    options: &Options,
    scene: SceneBuilder,
    update: impl IntoScheduleConfigs<bevy::ecs::system::ScheduleSystem, M>,
) -> HeadlessRenderer {
    let mut renderer = HeadlessRenderer::with_plugins(options.size, |plugins| {
        plugins.disable::<bevy::winit::WinitPlugin>()
    });
    renderer
        .app_mut()
        .add_plugins(NprPlugin)
        .insert_resource(SceneClock {
            step: Some(1.0 / 30.0),
            ..default()
        })
        .add_systems(Update, (advance_clock, update).chain());
    let target = CameraTarget(Some(RenderTarget::Image(renderer.target().into())));
    scene(renderer.app_mut().world_mut(), options, target);
    renderer
}

fn start_clock(renderer: &mut HeadlessRenderer) {
    renderer
        .app_mut()
        .world_mut()
        .resource_mut::<SceneClock>()
        .running = true;
}

/// Parses the options and runs the example: in a window, or headless to a PNG.
pub fn run<M>(
    title: &str,
    scene: SceneBuilder,
    update: impl IntoScheduleConfigs<bevy::ecs::system::ScheduleSystem, M>,
) {
    let options = Options::parse();
    if let Some(frames) = options.bench {
        let mut renderer = headless(&options, scene, update);
        renderer.app_mut().add_plugins((
            bevy::render::diagnostic::RenderDiagnosticsPlugin,
            bevy::diagnostic::FrameTimeDiagnosticsPlugin::default(),
        ));
        renderer.settle().unwrap_or_else(|e| panic!("{title}: {e}"));
        start_clock(&mut renderer);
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
            let mut renderer = headless(&options, scene, update);
            let frame = if options.frames == 0 {
                renderer.render()
            } else {
                renderer.settle().and_then(|_| {
                    start_clock(&mut renderer);
                    for _ in 0..options.frames {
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
                DefaultPlugins.set(WindowPlugin {
                    primary_window: Some(Window {
                        title: title.into(),
                        resolution: (options.size.x, options.size.y).into(),
                        ..default()
                    }),
                    ..default()
                }),
                NprPlugin,
            ));
            #[cfg(feature = "inspector")]
            app.add_plugins(bevy_npr_ssao::inspector::NprInspectorPlugin);
            app.insert_resource(SceneClock {
                running: true,
                ..default()
            })
            .add_systems(Update, (advance_clock, update).chain());
            scene(app.world_mut(), &options, CameraTarget(None));
            app.run();
        }
    }
}
