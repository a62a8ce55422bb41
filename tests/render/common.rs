//! Shared scenes and helpers of the rendering tests. Every test renders on whatever
//! Vulkan adapter exists (Mesa's lavapipe on CI); with none, `render` panics.

use std::sync::Mutex;

use bevy::{camera::RenderTarget, log::tracing_subscriber::Layer, prelude::*};
use bevy_npr_ssao::{
    headless::{Frame, HeadlessRenderer},
    prelude::*,
};

/// One renderer at a time: the software driver already uses every core, and parallel
/// apps only thrash memory.
static GPU: Mutex<()> = Mutex::new(());

/// A camera drawing only into the `size` pixels at `at` of its target, cleared there to
/// magenta (a colour no test scene has).
pub fn camera_in_viewport(at: UVec2, size: UVec2) -> Camera {
    Camera {
        viewport: Some(bevy::camera::Viewport {
            physical_position: at,
            physical_size: size,
            ..default()
        }),
        clear_color: ClearColorConfig::Custom(Color::srgb(1.0, 0.0, 1.0)),
        ..default()
    }
}

/// Holds the GPU for one render.
pub fn gpu_lock() -> std::sync::MutexGuard<'static, ()> {
    GPU.lock().unwrap_or_else(|e| e.into_inner())
}

/// A headless renderer; the tests link Bevy with winit (for the examples), which must
/// stay off here. Its suns' shadow maps are 512 texels a side rather than Bevy's 2048:
/// the test images are a few hundred pixels wide, and the software driver spent up to
/// half of a sunlit test's time drawing and clearing four 2048x2048 cascades.
pub fn renderer(size: UVec2) -> HeadlessRenderer {
    renderer_with(size, |plugins| plugins)
}

/// [`renderer`] with `adjust` applied to its plugins after [`test_plugins`].
pub fn renderer_with(
    size: UVec2,
    adjust: impl FnOnce(bevy::app::PluginGroupBuilder) -> bevy::app::PluginGroupBuilder,
) -> HeadlessRenderer {
    let mut renderer =
        HeadlessRenderer::with_plugins(size, |plugins| adjust(test_plugins(plugins)));
    renderer
        .app_mut()
        .insert_resource(bevy::light::DirectionalLightShadowMap { size: 512 });
    renderer
}

/// The plugins of every test's renderer: no winit, warnings captured for
/// [`take_warnings`].
pub fn test_plugins(plugins: bevy::app::PluginGroupBuilder) -> bevy::app::PluginGroupBuilder {
    plugins
        .disable::<bevy::winit::WinitPlugin>()
        .set(bevy::log::LogPlugin {
            level: bevy::log::Level::WARN,
            custom_layer: |_| Some(Box::new(WarningCapture)),
            ..default()
        })
}

/// Where tests write the PNGs they render, for people to look at.
pub fn out_path(name: &str) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("render");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(format!("{name}.png"))
}

/// A camera description, so tests can also project world points to pixels.
#[derive(Clone, Copy)]
pub struct View {
    pub eye: Vec3,
    pub look_at: Vec3,
    pub near: f32,
    pub orthographic: Option<f32>,
}

impl View {
    pub fn new(eye: Vec3, look_at: Vec3) -> Self {
        Self {
            eye,
            look_at,
            near: 0.1,
            orthographic: None,
        }
    }

    pub fn transform(&self) -> Transform {
        Transform::from_translation(self.eye).looking_at(self.look_at, Vec3::Y)
    }

    pub fn projection(&self) -> Projection {
        match self.orthographic {
            Some(height) => Projection::Orthographic(OrthographicProjection {
                scaling_mode: bevy::camera::ScalingMode::FixedVertical {
                    viewport_height: height,
                },
                near: 0.0,
                far: 1000.0,
                ..OrthographicProjection::default_3d()
            }),
            None => Projection::Perspective(PerspectiveProjection {
                near: self.near,
                ..default()
            }),
        }
    }

    /// Pixel of a world point in a `size` target, with the projection Bevy builds.
    pub fn project(&self, world: Vec3, size: UVec2) -> UVec2 {
        self.project_exactly(world, size).as_uvec2().min(size - 1)
    }

    /// Where a world point falls in a `size` target, in pixels (not rounded).
    pub fn project_exactly(&self, world: Vec3, size: UVec2) -> Vec2 {
        let mut projection = self.projection();
        projection.update(size.x as f32, size.y as f32);
        let clip_from_view = projection.get_clip_from_view();
        let view_from_world = self.transform().to_matrix().inverse();
        let clip = clip_from_view * view_from_world * world.extend(1.0);
        let ndc = clip.truncate() / clip.w;
        let uv = Vec2::new(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
        uv * size.as_vec2()
    }
}

/// The AO a sensible estimator leaves at most on the floor where the unit box stands on
/// it (3 cm from its face): along the corner line itself the ray-traced reference is
/// 0.5 (the box takes half of the cosine-weighted hemisphere), a little more 3 cm out;
/// the margin above that is the estimators' error there (under 0.15).
pub const CREASE_AO: f32 = 0.7;

/// The AO at least on floor more than three AO radii from anything: the reference is 1
/// there (nothing within the radius); 0.05 less allows the estimators' noise and the
/// blur's reach.
pub const OPEN_AO: f32 = 0.95;

/// A floor of `20 * scale` and, optionally, a unit box (times `scale`) standing on it.
pub fn spawn_box_on_plane(world: &mut World, scale: f32, with_box: bool) {
    let floor = world
        .resource_mut::<Assets<Mesh>>()
        .add(Plane3d::default().mesh().size(20.0 * scale, 20.0 * scale));
    let cube = world
        .resource_mut::<Assets<Mesh>>()
        .add(Cuboid::from_length(scale));
    let material = world
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial {
            base_color: Color::srgb(0.8, 0.8, 0.8),
            perceptual_roughness: 1.0,
            ..default()
        });
    world.spawn((Mesh3d(floor), MeshMaterial3d(material.clone())));
    if with_box {
        world.spawn((
            Mesh3d(cube),
            MeshMaterial3d(material),
            Transform::from_xyz(0.0, 0.5 * scale, 0.0),
        ));
    }
    world.spawn((
        DirectionalLight {
            illuminance: 5_000.0,
            ..default()
        },
        Transform::from_xyz(1.0, 3.0, 2.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
}

/// Renders with one camera. `npr` adds the plugin; `camera_extra` is inserted on the
/// camera (Ssao, debug view, Msaa, Hdr...).
pub fn render_scene(
    size: UVec2,
    view: View,
    npr: bool,
    scene: impl FnOnce(&mut World),
    camera_extra: impl FnOnce(&mut EntityWorldMut),
) -> Frame {
    let _gpu = gpu_lock();
    render_on(renderer(size), npr, view, scene, camera_extra)
}

/// Like [`render_scene`] (with the plugin) into an `Rgba32Float` target: the frame
/// carries the raw floats the debug view wrote.
pub fn render_floats(
    size: UVec2,
    view: View,
    scene: impl FnOnce(&mut World),
    camera_extra: impl FnOnce(&mut EntityWorldMut),
) -> Frame {
    let _gpu = gpu_lock();
    render_on(
        renderer(size).with_float_target(),
        true,
        view,
        scene,
        camera_extra,
    )
}

/// Like [`render_scene`] with the plugin, for a scene whose frames never repeat bit for
/// bit (TAA's jitter, SSR's noise): captured `frames` frames after the pipelines
/// settle rather than once the image is stable.
pub fn render_scene_after(
    size: UVec2,
    view: View,
    frames: u32,
    scene: impl FnOnce(&mut World),
    camera_extra: impl FnOnce(&mut EntityWorldMut),
) -> Frame {
    let _gpu = gpu_lock();
    let mut renderer = renderer(size);
    spawn_view(&mut renderer, true, view, scene, camera_extra);
    renderer
        .render_after(frames)
        .unwrap_or_else(|e| panic!("headless render failed: {e}"))
}

/// The plugin (when `npr`), the scene and a camera on the renderer's target.
pub fn spawn_view(
    renderer: &mut HeadlessRenderer,
    npr: bool,
    view: View,
    scene: impl FnOnce(&mut World),
    camera_extra: impl FnOnce(&mut EntityWorldMut),
) {
    if npr {
        renderer.app_mut().add_plugins(NprPlugin);
    }
    let target = renderer.target();
    let world = renderer.app_mut().world_mut();
    scene(world);
    let mut camera = world.spawn((
        Camera3d::default(),
        RenderTarget::Image(target.into()),
        view.transform(),
        view.projection(),
    ));
    camera_extra(&mut camera);
}

fn render_on(
    mut renderer: HeadlessRenderer,
    npr: bool,
    view: View,
    scene: impl FnOnce(&mut World),
    camera_extra: impl FnOnce(&mut EntityWorldMut),
) -> Frame {
    spawn_view(&mut renderer, npr, view, scene, camera_extra);
    renderer
        .render()
        .unwrap_or_else(|e| panic!("headless render failed: {e}"))
}

/// The AO buffer of a box-on-plane scene, drawn by the debug view.
pub fn render_ao(
    size: UVec2,
    view: View,
    scale: f32,
    with_box: bool,
    ssao: Ssao,
    mode: NprDebugView,
) -> Frame {
    render_scene(
        size,
        view,
        true,
        |world| spawn_box_on_plane(world, scale, with_box),
        |camera| {
            camera.insert((ssao, mode));
        },
    )
}

/// Mean and variance of `values`.
pub fn mean_variance(values: &[f32]) -> (f32, f32) {
    let n = values.len() as f32;
    let mean = values.iter().sum::<f32>() / n;
    let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f32>() / n;
    (mean, variance)
}

/// Values of the `radius`-square window around `center`.
pub fn window(frame: &Frame, center: UVec2, radius: u32) -> Vec<f32> {
    let mut out = Vec::new();
    for y in center.y.saturating_sub(radius)..=(center.y + radius).min(frame.size.y - 1) {
        for x in center.x.saturating_sub(radius)..=(center.x + radius).min(frame.size.x - 1) {
            out.push(frame.value(x, y));
        }
    }
    out
}

/// Spawns a 3D camera with `extra` that draws into `camera`'s target just before it
/// (order -1), so that `camera` draws over what it left.
pub fn spawn_camera_before(camera: &mut EntityWorldMut, extra: impl Bundle) {
    let target = camera.get::<RenderTarget>().unwrap().clone();
    camera.world_scope(|world| {
        world.spawn((
            Camera3d::default(),
            Camera {
                order: -1,
                ..default()
            },
            target,
            extra,
        ));
    });
}

/// The largest difference of any colour channel between two frames of one size, in
/// bytes, over the pixel columns `columns`.
pub fn max_difference_in(a: &Frame, b: &Frame, columns: std::ops::Range<u32>) -> u8 {
    assert_eq!(a.size, b.size);
    let mut largest = 0;
    for y in 0..a.size.y {
        for x in columns.clone() {
            let (p, q) = (a.pixel(x, y), b.pixel(x, y));
            largest = (0..3).map(|c| p[c].abs_diff(q[c])).fold(largest, u8::max);
        }
    }
    largest
}

/// [`max_difference_in`] over the whole frame.
pub fn max_difference(a: &Frame, b: &Frame) -> u8 {
    max_difference_in(a, b, 0..a.size.x)
}

/// Mean linear RGB of the pixels within `radius` of `center`.
pub fn mean_rgb(frame: &Frame, center: UVec2, radius: u32) -> Vec3 {
    let mut sum = Vec3::ZERO;
    let mut count = 0.0;
    for y in center.y.saturating_sub(radius)..=(center.y + radius).min(frame.size.y - 1) {
        for x in center.x.saturating_sub(radius)..=(center.x + radius).min(frame.size.x - 1) {
            let [r, g, b, _] = frame.pixel(x, y);
            sum += Vec3::new(srgb_to_linear(r), srgb_to_linear(g), srgb_to_linear(b));
            count += 1.0;
        }
    }
    sum / count
}

/// Linear value of an sRGB-encoded byte.
pub fn srgb_to_linear(byte: u8) -> f32 {
    bevy_npr_ssao::toon::lab::srgb_to_linear_channel(byte as f32 / 255.0)
}

/// Every warning and error logged while a test held the GPU (see [`gpu_lock`]):
/// renders are serialised by that lock, so what a test finds here is its own.
static WARNINGS: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// Records warnings and errors into [`WARNINGS`], beside the usual output.
struct WarningCapture;

impl<S: bevy::log::tracing::Subscriber> Layer<S> for WarningCapture {
    fn on_event(
        &self,
        event: &bevy::log::tracing::Event<'_>,
        _context: bevy::log::tracing_subscriber::layer::Context<'_, S>,
    ) {
        let metadata = event.metadata();
        // More severe levels compare smaller.
        if *metadata.level() > bevy::log::Level::WARN {
            return;
        }
        struct Message(String);
        impl bevy::log::tracing::field::Visit for Message {
            fn record_debug(
                &mut self,
                field: &bevy::log::tracing::field::Field,
                value: &dyn std::fmt::Debug,
            ) {
                if field.name() == "message" {
                    self.0 = format!("{value:?}");
                }
            }
        }
        let mut message = Message(String::new());
        event.record(&mut message);
        let line = format!("{} {}: {}", metadata.level(), metadata.target(), message.0);
        WARNINGS
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(line);
    }
}

/// The warnings and errors logged since the last call, except the software driver's
/// notice that it is slow.
pub fn take_warnings() -> Vec<String> {
    std::mem::take(&mut *WARNINGS.lock().unwrap_or_else(|e| e.into_inner()))
        .into_iter()
        .filter(|line| !line.contains("only supports software rendering"))
        .collect()
}

/// The wgpu objects the app holds, by kind: a kind whose count grows over the cycles is
/// kept for views, lights or meshes that are gone (as Bevy 0.19.1 kept bind groups of
/// despawned views; see `src/bevy_workarounds.rs`).
pub fn wgpu_objects(renderer: &mut HeadlessRenderer) -> Vec<(&'static str, usize)> {
    let render_world = renderer
        .app_mut()
        .sub_app_mut(bevy::render::RenderApp)
        .world_mut();
    let report = render_world
        .resource::<bevy::render::renderer::RenderInstance>()
        .0
        .generate_report()
        .expect("wgpu-core reports the objects it holds");
    let hub = &report.hub;
    [
        ("bind groups", &hub.bind_groups),
        ("bind group layouts", &hub.bind_group_layouts),
        ("buffers", &hub.buffers),
        ("textures", &hub.textures),
        ("texture views", &hub.texture_views),
        ("samplers", &hub.samplers),
        ("render pipelines", &hub.render_pipelines),
        ("compute pipelines", &hub.compute_pipelines),
    ]
    .into_iter()
    .map(|(kind, registry)| (kind, registry.num_kept_from_user))
    .collect()
}

/// Fails unless every kind of [`wgpu_objects`] counted in `end` is at most as many as
/// in `start`, taken `cycles` identical cycles before.
pub fn assert_no_object_kind_grew(
    start: &[(&'static str, usize)],
    end: &[(&'static str, usize)],
    cycles: u32,
) {
    assert!(
        !start.is_empty() && start.len() == end.len(),
        "the object counts were not both taken: {start:?}, {end:?}"
    );
    for ((kind, start), (_, end)) in start.iter().zip(end) {
        assert!(
            end <= start,
            "{cycles} cycles kept {} {kind} more ({start} before them, {end} after)",
            end - start
        );
    }
}
