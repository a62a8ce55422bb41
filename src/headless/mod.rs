//! Render a scene to an image without a window: for tests, benchmarks, screenshots,
//! and snapshot tests of your own scenes.
//!
//! ```no_run
//! use bevy::{camera::RenderTarget, prelude::*};
//! use bevy_npr_ssao::{headless::HeadlessRenderer, prelude::*};
//!
//! let mut renderer = HeadlessRenderer::new(UVec2::new(256, 256));
//! renderer.app_mut().add_plugins(NprPlugin);
//! let target = renderer.target();
//! renderer.app_mut().world_mut().spawn((
//!     Camera3d::default(),
//!     RenderTarget::Image(target.into()),
//!     Ssao::default(),
//! ));
//! let frame = renderer.render().expect("rendered");
//! frame.save_png("scene.png").unwrap();
//! ```

use std::sync::{
    Arc, Mutex,
    atomic::{AtomicBool, Ordering},
};

use bevy::{
    app::{PluginGroupBuilder, PluginsState, ScheduleRunnerPlugin},
    asset::RenderAssetUsages,
    log::LogPlugin,
    prelude::*,
    render::{
        RenderApp, RenderPlugin,
        error_handler::RenderErrorHandler,
        pipelined_rendering::PipelinedRenderingPlugin,
        render_resource::{
            CachedPipeline, CachedPipelineState, PipelineCache, PipelineDescriptor, TextureFormat,
            TextureUsages,
        },
        renderer::RenderDevice,
        view::screenshot::{Screenshot, ScreenshotCaptured},
    },
    shader::ShaderCacheError,
    window::ExitCondition,
};

use crate::prelude::TemporalAo;
use crate::validation::Sanitize;

mod error;
mod frame;

pub use error::HeadlessError;
use error::{RenderErrors, record_render_error};
pub use frame::{FLOAT_JITTER, Frame};

/// Assets a headless render waits for, loaded with their dependencies, before it counts
/// a frame as settled: a glTF scene that spawns asynchronously, say. Insert it into the
/// renderer's world; a window app ignores it. Only assets the `AssetServer` loads count
/// as loaded (one made with `Assets::add` never does: the render then times out and
/// names it).
#[derive(Resource, Default, Clone)]
pub struct AwaitedAssets(pub Vec<UntypedHandle>);

/// A Bevy app with no window that renders into an [`Image`], for tests and screenshots.
///
/// Add your plugins (for instance [`NprPlugin`](crate::NprPlugin)) and spawn cameras
/// with `RenderTarget::Image(renderer.target().into())`, then call [`render`](Self::render).
pub struct HeadlessRenderer {
    app: App,
    target: Handle<Image>,
    size: UVec2,
    finished: bool,
    /// Upper bound on frames spent waiting for pipelines and a stable image.
    pub max_frames: u32,
}

/// Only the first app of a process may install the global logger.
static LOGGER_INSTALLED: AtomicBool = AtomicBool::new(false);

impl HeadlessRenderer {
    /// A headless app with Bevy's default plugins (no window) and an 8-bit sRGB render
    /// target of `size` pixels (each side at least 1). It logs warnings and errors
    /// only (set `RUST_LOG` for more), and a wgpu error makes the next frame fail with
    /// [`HeadlessError::RenderError`] instead of quitting the app.
    pub fn new(size: UVec2) -> Self {
        Self::with_plugins(size, |plugins| plugins)
    }

    /// Like [`new`](Self::new), with a chance to change Bevy's default plugins first.
    /// Builds with Bevy's `bevy_winit` feature must disable `WinitPlugin` here (it opens
    /// a display): `|plugins| plugins.disable::<bevy::winit::WinitPlugin>()`.
    pub fn with_plugins(
        size: UVec2,
        adjust: impl FnOnce(PluginGroupBuilder) -> PluginGroupBuilder,
    ) -> Self {
        let size = size.max(UVec2::ONE);
        let mut app = App::new();
        let plugins = DefaultPlugins
            .set(WindowPlugin {
                primary_window: None,
                exit_condition: ExitCondition::DontExit,
                ..default()
            })
            .set(RenderPlugin {
                // Compile pipelines in the frame that queues them: a capture never races
                // a background compile, and the software driver settles sooner.
                synchronous_pipeline_compilation: true,
                ..default()
            })
            // Warnings and errors only, so a failing test's message is not buried under
            // Bevy's INFO lines; `RUST_LOG` still overrides it.
            .set(LogPlugin {
                level: bevy::log::Level::WARN,
                ..default()
            })
            // Rendering on the main thread lets us inspect the render world between frames.
            .disable::<PipelinedRenderingPlugin>();
        let plugins = adjust(plugins);
        if LOGGER_INSTALLED.swap(true, Ordering::SeqCst) {
            app.add_plugins(plugins.disable::<LogPlugin>());
        } else {
            app.add_plugins(plugins);
        }
        app.add_plugins(ScheduleRunnerPlugin::default())
            .init_resource::<RenderErrors>()
            .insert_resource(RenderErrorHandler(record_render_error));

        let image = Self::target_image(size, TextureFormat::Rgba8UnormSrgb);
        let target = app.world_mut().resource_mut::<Assets<Image>>().add(image);
        Self {
            app,
            target,
            size,
            finished: false,
            max_frames: 3000,
        }
    }

    /// Makes the target an `Rgba32Float` image, so that captured frames carry the raw
    /// floats ([`Frame::floats`]): what the debug view writes there is the buffers'
    /// values, NaN included. Call before spawning cameras on [`target`](Self::target).
    pub fn with_float_target(mut self) -> Self {
        self.replace_target(self.size, TextureFormat::Rgba32Float);
        self
    }

    /// Gives the target a new size (each side at least 1), in its format, keeping its
    /// handle: cameras on [`target`](Self::target) render at the new size from the next
    /// frame. One app can then render many sizes and reuse its compiled pipelines.
    pub fn resize(&mut self, size: UVec2) {
        let format = self
            .app
            .world()
            .resource::<Assets<Image>>()
            .get(&self.target)
            .map_or(TextureFormat::Rgba8UnormSrgb, |image| {
                image.texture_descriptor.format
            });
        self.replace_target(size.max(UVec2::ONE), format);
    }

    /// A new image of `size` and `format` behind the target's handle.
    fn replace_target(&mut self, size: UVec2, format: TextureFormat) {
        let image = Self::target_image(size, format);
        let _ = self
            .app
            .world_mut()
            .resource_mut::<Assets<Image>>()
            .insert(&self.target, image);
        self.size = size;
    }

    fn target_image(size: UVec2, format: TextureFormat) -> Image {
        let mut image = Image::new_target_texture(size.x, size.y, format, None);
        image.texture_descriptor.usage |= TextureUsages::COPY_SRC;
        image.asset_usage = RenderAssetUsages::RENDER_WORLD;
        image
    }

    /// The app, to add plugins, resources, systems and entities.
    pub fn app_mut(&mut self) -> &mut App {
        &mut self.app
    }

    /// The image cameras should render into.
    pub fn target(&self) -> Handle<Image> {
        self.target.clone()
    }

    /// Size of the target in pixels.
    pub fn size(&self) -> UVec2 {
        self.size
    }

    fn finish_setup(&mut self) {
        if self.finished {
            return;
        }
        while self.app.plugins_state() == PluginsState::Adding {
            bevy::tasks::tick_global_task_pools_on_main_thread();
        }
        self.app.finish();
        self.app.cleanup();
        self.finished = true;
    }

    /// Runs one frame; fails when there is no adapter or a pipeline failed to compile.
    pub fn update(&mut self) -> Result<(), HeadlessError> {
        self.finish_setup();
        self.app.update();
        self.pending_pipelines().map(|_| ())
    }

    fn timeout(&self, frames: u32) -> HeadlessError {
        let mut pending: Vec<String> = self
            .app
            .get_sub_app(RenderApp)
            .and_then(|app| app.world().get_resource::<PipelineCache>())
            .map(|cache| {
                let pipelines: Vec<_> = cache.pipelines().collect();
                cache
                    .waiting_pipelines()
                    .filter_map(|id| pipelines.get(id))
                    .map(|pipeline| match &pipeline.state {
                        CachedPipelineState::Err(error) => {
                            format!("{} ({error})", pipeline_label(pipeline))
                        }
                        _ => pipeline_label(pipeline),
                    })
                    .collect()
            })
            .unwrap_or_default();
        let world = self.app.world();
        if let (Some(awaited), Some(server)) = (
            world.get_resource::<AwaitedAssets>(),
            world.get_resource::<AssetServer>(),
        ) {
            pending.extend(
                awaited
                    .0
                    .iter()
                    .filter(|handle| !server.is_loaded_with_dependencies(handle.id()))
                    .map(|handle| match handle.path() {
                        Some(path) => format!("asset {path}"),
                        None => format!("asset {:?} (not loaded from a file)", handle.id()),
                    }),
            );
        }
        HeadlessError::Timeout { frames, pending }
    }

    /// Pipelines not yet compiled, or the first failure.
    fn pending_pipelines(&mut self) -> Result<usize, HeadlessError> {
        if let Some(error) = self.app.world().resource::<RenderErrors>().0.first() {
            return Err(HeadlessError::RenderError(error.clone()));
        }
        let Some(render_app) = self.app.get_sub_app(RenderApp) else {
            return Err(HeadlessError::NoAdapter);
        };
        let world = render_app.world();
        if world.get_resource::<RenderDevice>().is_none() {
            return Err(HeadlessError::NoAdapter);
        }
        let Some(cache) = world.get_resource::<PipelineCache>() else {
            return Ok(1);
        };
        for pipeline in cache.pipelines() {
            let CachedPipelineState::Err(error) = &pipeline.state else {
                continue;
            };
            // These two are retried by the cache once the shader assets arrive.
            if matches!(
                error,
                ShaderCacheError::ShaderNotLoaded(_)
                    | ShaderCacheError::ShaderImportNotYetAvailable
            ) {
                continue;
            }
            return Err(HeadlessError::PipelineFailed(format!(
                "{}: {error}",
                pipeline_label(pipeline)
            )));
        }
        let pipelines: Vec<_> = cache.pipelines().collect();
        Ok(cache
            .waiting_pipelines()
            .filter(|&id| !pipelines.get(id).is_some_and(|p| never_compiles(p)))
            .count())
    }

    /// Captures the target once, running frames until the read-back arrives.
    pub fn capture(&mut self) -> Result<Frame, HeadlessError> {
        self.finish_setup();
        let slot: Arc<Mutex<Option<Image>>> = default();
        let sink = slot.clone();
        self.app
            .world_mut()
            .spawn(Screenshot::image(self.target.clone()))
            .observe(move |captured: On<ScreenshotCaptured>| {
                *sink.lock().unwrap() = Some(captured.image.clone());
            });
        for _ in 0..self.max_frames {
            self.app.update();
            self.pending_pipelines()?;
            if let Some(image) = slot.lock().unwrap().take() {
                return Ok(Frame::from_image(image));
            }
        }
        Err(self.timeout(self.max_frames))
    }

    /// Renders until every pipeline has compiled and two consecutive captures are
    /// identical ([`Frame::same_image`]), then returns the image. Never a fixed small frame count: the software
    /// driver takes many frames to compile shaders. A camera with
    /// [`TemporalAo`] never repeats a frame bit for bit
    /// (its noise turns every frame): with one, the capture is taken once the history
    /// has filled twice over (`2 * max_frames` frames after the pipelines settled).
    pub fn render(&mut self) -> Result<Frame, HeadlessError> {
        const CAPTURES: u32 = 8;
        self.settle()?;
        let mut temporal = self.app.world_mut().query::<&TemporalAo>();
        let history = temporal
            .iter(self.app.world())
            .map(|t| t.sanitized().0.max_frames)
            .max();
        if let Some(frames) = history {
            for _ in 0..2 * frames {
                self.app.update();
            }
            return self.capture();
        }
        let mut previous = self.capture()?;
        for _ in 0..CAPTURES {
            let next = self.capture()?;
            if next.same_image(&previous) {
                return Ok(next);
            }
            previous = next;
        }
        Err(HeadlessError::Unstable {
            captures: CAPTURES + 1,
        })
    }

    /// Mean GPU milliseconds of every render time span recorded so far (Bevy's
    /// `DiagnosticsStore` paths `render/<span>/elapsed_gpu`), keyed by span name, e.g.
    /// `npr/ssao`. Empty unless Bevy's `RenderDiagnosticsPlugin` was added and the
    /// adapter supports timestamp queries (the software Vulkan driver does).
    pub fn gpu_timings(&self) -> Vec<(String, f64)> {
        let Some(store) = self
            .app
            .world()
            .get_resource::<bevy::diagnostic::DiagnosticsStore>()
        else {
            return Vec::new();
        };
        let mut timings: Vec<(String, f64)> = store
            .iter()
            .filter_map(|diagnostic| {
                let span = crate::diagnostics::gpu_span(diagnostic.path().as_str())?;
                Some((span.to_string(), diagnostic.average()?))
            })
            .collect();
        timings.sort_by(|a, b| a.0.cmp(&b.0));
        timings
    }

    /// Forgets every diagnostic measured so far, so that [`gpu_timings`](Self::gpu_timings)
    /// and the frame time average only the frames that follow (for instance, after
    /// warm-up or a change of settings).
    pub fn clear_timings(&mut self) {
        if let Some(mut store) = self
            .app
            .world_mut()
            .get_resource_mut::<bevy::diagnostic::DiagnosticsStore>()
        {
            store.iter_mut().for_each(|d| d.clear_history());
        }
    }

    /// Runs frames until every pipeline has compiled and stayed compiled for a few
    /// frames; returns how many frames that took.
    pub fn settle(&mut self) -> Result<u32, HeadlessError> {
        self.finish_setup();
        let mut settled = 0;
        let mut waited = 0;
        while settled < 5 {
            if waited >= self.max_frames {
                return Err(self.timeout(waited));
            }
            self.app.update();
            waited += 1;
            settled = if self.pending_pipelines()? == 0 && self.awaited_assets_loaded()? {
                settled + 1
            } else {
                0
            };
        }
        Ok(waited)
    }

    /// Whether every asset of [`AwaitedAssets`] has loaded with its dependencies.
    fn awaited_assets_loaded(&self) -> Result<bool, HeadlessError> {
        let world = self.app.world();
        let (Some(awaited), Some(server)) = (
            world.get_resource::<AwaitedAssets>(),
            world.get_resource::<AssetServer>(),
        ) else {
            return Ok(true);
        };
        for handle in &awaited.0 {
            if let Some(bevy::asset::LoadState::Failed(error)) = server.get_load_state(handle.id())
            {
                return Err(HeadlessError::AssetFailed(format!(
                    "{:?}: {error}",
                    handle.path()
                )));
            }
            if !server.is_loaded_with_dependencies(handle.id()) {
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// Settles the pipelines, runs `frames` more frames (animations advance), then
    /// captures without waiting for a stable image: for dynamic scenes.
    pub fn render_after(&mut self, frames: u32) -> Result<Frame, HeadlessError> {
        self.settle()?;
        for _ in 0..frames {
            self.app.update();
        }
        self.capture()
    }
}

/// A pipeline Bevy queued with the default shader handle: it does so for features the
/// device lacks (the compute "sparse buffer update pipeline" under WebGL2 limits), and
/// such a pipeline waits forever without anything ever drawing with it.
fn never_compiles(pipeline: &CachedPipeline) -> bool {
    let unset = Handle::<Shader>::default();
    match &pipeline.descriptor {
        PipelineDescriptor::RenderPipelineDescriptor(d) => d.vertex.shader == unset,
        PipelineDescriptor::ComputePipelineDescriptor(d) => d.shader == unset,
    }
}

fn pipeline_label(pipeline: &CachedPipeline) -> String {
    let label = match &pipeline.descriptor {
        PipelineDescriptor::RenderPipelineDescriptor(d) => d.label.clone(),
        PipelineDescriptor::ComputePipelineDescriptor(d) => d.label.clone(),
    };
    label.unwrap_or_default().into_owned()
}
