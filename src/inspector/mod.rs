//! A tuning panel (feature `inspector`): edit every NPR setting of a camera, its toon
//! lights and toon materials live, switch stages and presets, and read frame and
//! per-pass GPU time.
//!
//! ```no_run
//! # use bevy::prelude::*;
//! # use bevy_npr_ssao::{inspector::NprInspectorPlugin, prelude::*};
//! App::new().add_plugins((DefaultPlugins, NprPlugin, NprInspectorPlugin));
//! ```

use bevy::{
    diagnostic::{DiagnosticsStore, FrameTimeDiagnosticsPlugin},
    prelude::*,
    render::diagnostic::RenderDiagnosticsPlugin,
};
use bevy_egui::{EguiContexts, EguiPlugin, EguiPrimaryContextPass, egui};

use crate::prelude::*;

mod materials;

use materials::{entity_outlines, toon_materials, toon_scenes};

/// Adds the panel (and `bevy_egui`, frame-time and render diagnostics if missing).
pub struct NprInspectorPlugin;

impl Plugin for NprInspectorPlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<EguiPlugin>() {
            app.add_plugins(EguiPlugin::default());
        }
        if !app.is_plugin_added::<FrameTimeDiagnosticsPlugin>() {
            app.add_plugins(FrameTimeDiagnosticsPlugin::default());
        }
        if !app.is_plugin_added::<RenderDiagnosticsPlugin>() {
            app.add_plugins(RenderDiagnosticsPlugin);
        }
        app.init_resource::<NprInspector>()
            .add_systems(EguiPrimaryContextPass, inspector_panel);
    }

    /// In `finish`, when every plugin has been added, whatever the order.
    fn finish(&self, app: &mut App) {
        if !app.is_plugin_added::<crate::NprPlugin>() {
            warn!(
                "NprInspectorPlugin without NprPlugin: the panel edits settings that \
                 nothing renders; add NprPlugin too"
            );
        }
    }
}

/// State of the panel.
#[derive(Resource, Default, Debug)]
pub struct NprInspector {
    /// The camera being edited; the first 3D camera when `None`.
    pub selected: Option<Entity>,
    /// Ramps the panel turned off, by material, to turn back on.
    pub ramps: bevy::platform::collections::HashMap<AssetId<ToonMaterial>, Handle<Image>>,
}

/// What the panel asked for, applied after drawing (egui borrows the world's data).
enum Change {
    Ssao(Entity, Option<Ssao>),
    Temporal(Entity, Option<TemporalAo>),
    Outlines(Entity, Option<Outlines>),
    DebugView(Entity, NprDebugView),
}

type CameraItem<'a> = (
    Entity,
    Option<&'a Name>,
    Option<&'a mut Ssao>,
    Option<&'a mut TemporalAo>,
    Option<&'a mut Outlines>,
    Option<&'a NprDebugView>,
);

/// What the panel edits besides the cameras: lights, materials, entities and scenes.
#[derive(bevy::ecs::system::SystemParam)]
struct Edited<'w, 's> {
    lights: Query<'w, 's, (Entity, Option<&'static Name>, &'static mut ToonLight)>,
    materials: ResMut<'w, Assets<ToonMaterial>>,
    entity_lines: Query<'w, 's, (Entity, Option<&'static Name>, &'static mut EntityOutline)>,
    scenes: Query<'w, 's, (Entity, Option<&'static Name>, &'static mut ToonScene)>,
}

fn inspector_panel(
    mut contexts: EguiContexts,
    mut state: ResMut<NprInspector>,
    mut cameras: Query<CameraItem, With<Camera3d>>,
    edited: Edited,
    diagnostics: Res<DiagnosticsStore>,
    mut commands: Commands,
) -> Result {
    let Edited {
        mut lights,
        mut materials,
        mut entity_lines,
        mut scenes,
    } = edited;
    let ctx = contexts.ctx_mut()?;
    let mut changes = Vec::new();
    egui::Window::new("NPR")
        .default_width(280.0)
        .show(ctx, |ui| {
            timings(ui, &diagnostics);
            ui.separator();
            let entities: Vec<(Entity, String)> = cameras
                .iter()
                .map(|(e, name, ..)| {
                    (
                        e,
                        name.map_or_else(|| format!("camera {e}"), |n| n.to_string()),
                    )
                })
                .collect();
            let Some(&(first, _)) = entities.first() else {
                ui.label("no 3D camera");
                return;
            };
            let selected = state
                .selected
                .filter(|s| entities.iter().any(|(e, _)| e == s))
                .unwrap_or(first);
            egui::ComboBox::from_label("camera")
                .selected_text(
                    entities
                        .iter()
                        .find(|(e, _)| *e == selected)
                        .map_or("", |(_, n)| n.as_str()),
                )
                .show_ui(ui, |ui| {
                    for (entity, name) in &entities {
                        if ui.selectable_label(*entity == selected, name).clicked() {
                            state.selected = Some(*entity);
                        }
                    }
                });
            if let Ok((entity, _, ssao, temporal, outlines, debug_view)) = cameras.get_mut(selected)
            {
                camera_settings(
                    ui,
                    entity,
                    ssao,
                    temporal,
                    outlines,
                    debug_view.copied().unwrap_or_default(),
                    &mut changes,
                );
            }
            ui.separator();
            ui.collapsing("toon lights", |ui| {
                for (entity, name, mut light) in &mut lights {
                    ui.label(name.map_or_else(|| format!("light {entity}"), |n| n.to_string()));
                    ui.checkbox(&mut light.banded, "banded");
                    let mut overridden = light.bands.is_some();
                    ui.checkbox(&mut overridden, "own band count");
                    let mut bands = light.bands.unwrap_or(3);
                    if overridden {
                        ui.add(
                            egui::Slider::new(&mut bands, 1..=ToonShading::MAX_BANDS).text("bands"),
                        );
                    }
                    light.bands = overridden.then_some(bands);
                    ui.add(
                        egui::Slider::new(&mut light.shadow_strength, 0.0..=1.0)
                            .text("shadow strength"),
                    );
                }
            });
            ui.collapsing("toon materials", |ui| {
                toon_materials(ui, &mut materials, &mut state.ramps);
            });
            ui.collapsing("entity lines", |ui| entity_outlines(ui, &mut entity_lines));
            ui.collapsing("toon scenes", |ui| toon_scenes(ui, &mut scenes));
        });
    for change in changes {
        match change {
            Change::Ssao(e, Some(ssao)) => commands.entity(e).insert(ssao),
            Change::Ssao(e, None) => commands.entity(e).remove::<(Ssao, TemporalAo)>(),
            Change::Temporal(e, Some(temporal)) => commands.entity(e).insert(temporal),
            Change::Temporal(e, None) => commands.entity(e).remove::<TemporalAo>(),
            Change::Outlines(e, Some(outlines)) => commands.entity(e).insert(outlines),
            Change::Outlines(e, None) => commands.entity(e).remove::<Outlines>(),
            Change::DebugView(e, view) => commands.entity(e).insert(view),
        };
    }
    Ok(())
}

/// Frame time and the GPU time of every `npr/*` pass that runs now.
fn timings(ui: &mut egui::Ui, diagnostics: &DiagnosticsStore) {
    let frame = diagnostics
        .get(&FrameTimeDiagnosticsPlugin::FRAME_TIME)
        .and_then(|d| d.smoothed());
    ui.label(frame.map_or("frame: -".into(), |ms| format!("frame: {ms:.2} ms")));
    for (span, ms) in crate::diagnostics::current_npr_spans(diagnostics) {
        let span = span.trim_start_matches("npr/");
        ui.label(format!("{span}: {ms:.3} ms GPU"));
    }
}

fn camera_settings(
    ui: &mut egui::Ui,
    entity: Entity,
    ssao: Option<Mut<Ssao>>,
    temporal: Option<Mut<TemporalAo>>,
    outlines: Option<Mut<Outlines>>,
    debug_view: NprDebugView,
    changes: &mut Vec<Change>,
) {
    let mut ssao_on = ssao.is_some();
    if ui.checkbox(&mut ssao_on, "SSAO").changed() {
        changes.push(Change::Ssao(entity, ssao_on.then(Ssao::default)));
    }
    if let Some(mut ssao) = ssao {
        ssao_settings(ui, &mut ssao);
        let mut temporal_on = temporal.is_some();
        if ui
            .checkbox(&mut temporal_on, "temporal accumulation")
            .changed()
        {
            changes.push(Change::Temporal(
                entity,
                temporal_on.then(TemporalAo::default),
            ));
        }
        if let Some(mut temporal) = temporal {
            ui.add(
                egui::Slider::new(&mut temporal.max_frames, 1..=TemporalAo::MAX_FRAMES)
                    .text("history frames"),
            );
        }
    }
    let mut outlines_on = outlines.is_some();
    if ui.checkbox(&mut outlines_on, "outlines").changed() {
        changes.push(Change::Outlines(
            entity,
            outlines_on.then(Outlines::default),
        ));
    }
    if let Some(mut outlines) = outlines {
        outline_settings(ui, &mut outlines);
    }
    let mut view = debug_view;
    egui::ComboBox::from_label("debug view")
        .selected_text(format!("{view:?}"))
        .show_ui(ui, |ui| {
            for option in NprDebugView::ALL {
                ui.selectable_value(&mut view, option, format!("{option:?}"));
            }
        });
    if view != debug_view {
        changes.push(Change::DebugView(entity, view));
    }
}

/// A camera's `Ssao`: presets, the scalars, the look, the method and the blur.
fn ssao_settings(ui: &mut egui::Ui, ssao: &mut Ssao) {
    ui.horizontal(|ui| {
        for (name, preset) in Ssao::PRESETS {
            if ui.button(name).clicked() {
                // A preset sets the quality; the tint and the apply mode are a look,
                // kept.
                *ssao = Ssao {
                    tint: ssao.tint,
                    apply: ssao.apply,
                    ..preset
                };
            }
        }
    });
    ui.add(
        egui::Slider::new(&mut ssao.radius, 0.01..=10.0)
            .logarithmic(true)
            .text("radius"),
    );
    ui.add(egui::Slider::new(&mut ssao.intensity, Ssao::MIN_INTENSITY..=4.0).text("intensity"));
    ui.add(egui::Slider::new(&mut ssao.bias, 0.0..=0.5).text("bias"));
    ui.add(
        egui::Slider::new(&mut ssao.thickness, Ssao::MIN_THICKNESS..=8.0)
            .logarithmic(true)
            .text("thickness (radii)"),
    );
    ui.horizontal(|ui| {
        color_button(ui, &mut ssao.tint);
        ui.label("tint");
    });
    ui.label("on toon materials:");
    ui.horizontal(|ui| {
        ui.radio_value(&mut ssao.apply, AoApply::Multiply, "multiply");
        ui.radio_value(&mut ssao.apply, AoApply::AmbientOnly, "ambient only");
        ui.radio_value(&mut ssao.apply, AoApply::BandShift, "band shift");
    });
    ao_method(ui, &mut ssao.method);
    let mut half = ssao.resolution == AoResolution::Half;
    ui.checkbox(&mut half, "half resolution");
    ssao.resolution = if half {
        AoResolution::Half
    } else {
        AoResolution::Full
    };
    ao_blur(ui, &mut ssao.blur);
}

/// The estimator and its counts.
fn ao_method(ui: &mut egui::Ui, method: &mut AoMethod) {
    let mut horizon = matches!(method, AoMethod::Horizon { .. });
    ui.horizontal(|ui| {
        ui.radio_value(&mut horizon, false, "hemisphere");
        ui.radio_value(&mut horizon, true, "horizon");
    });
    *method = match (horizon, *method) {
        (false, current @ AoMethod::Hemisphere { .. }) => current,
        (false, AoMethod::Horizon { .. }) => Ssao::low().method,
        (true, current @ AoMethod::Horizon { .. }) => current,
        (true, AoMethod::Hemisphere { .. }) => AoMethod::default(),
    };
    match method {
        AoMethod::Hemisphere { samples } => {
            ui.add(
                egui::Slider::new(samples, 1..=AoMethod::MAX_SAMPLES)
                    .logarithmic(true)
                    .text("samples"),
            );
        }
        AoMethod::Horizon { directions, steps } => {
            ui.add(egui::Slider::new(directions, 1..=AoMethod::MAX_DIRECTIONS).text("directions"));
            ui.add(egui::Slider::new(steps, 1..=AoMethod::MAX_STEPS).text("steps"));
        }
    }
}

/// The blur and the bilateral blur's settings.
fn ao_blur(ui: &mut egui::Ui, blur: &mut AoBlur) {
    let mut kind = match blur {
        AoBlur::None => 0,
        AoBlur::Box => 1,
        AoBlur::Bilateral { .. } => 2,
    };
    ui.horizontal(|ui| {
        ui.radio_value(&mut kind, 0, "no blur");
        ui.radio_value(&mut kind, 1, "box");
        ui.radio_value(&mut kind, 2, "bilateral");
    });
    *blur = match (kind, *blur) {
        (0, _) => AoBlur::None,
        (1, _) => AoBlur::Box,
        (_, current @ AoBlur::Bilateral { .. }) => current,
        _ => AoBlur::bilateral(),
    };
    if let AoBlur::Bilateral {
        radius,
        depth_sigma,
        normal_sigma,
    } = blur
    {
        ui.add(egui::Slider::new(radius, 1..=AoBlur::MAX_RADIUS).text("blur radius"));
        ui.add(
            egui::Slider::new(depth_sigma, 0.001..=1.0)
                .logarithmic(true)
                .text("depth sigma"),
        );
        ui.add(egui::Slider::new(normal_sigma, 0.01..=2.0).text("normal sigma"));
    }
}

/// A camera's `Outlines`: each class (or none), the accent colour, the falloff.
fn outline_settings(ui: &mut egui::Ui, o: &mut Outlines) {
    optional(ui, "silhouette", &mut o.silhouette, |ui, s| {
        line_style(ui, &mut s.color, &mut s.width, Outlines::MAX_WIDTH);
        ui.add(
            egui::Slider::new(&mut s.depth_threshold, 0.0..=Outlines::MAX_DEPTH_THRESHOLD)
                .logarithmic(true)
                .text("depth jump"),
        );
    });
    for (name, crease) in [("ridge", &mut o.ridge), ("valley", &mut o.valley)] {
        optional(ui, name, crease, |ui, c| {
            line_style(ui, &mut c.color, &mut c.width, Outlines::MAX_WIDTH);
            ui.add(egui::Slider::new(&mut c.angle_degrees, 0.0..=180.0).text("angle"));
        });
    }
    optional(ui, "suggestive contours", &mut o.suggestive, |ui, g| {
        line_style(ui, &mut g.color, &mut g.width, SuggestiveStyle::MAX_WIDTH);
        ui.add(egui::Slider::new(&mut g.min_dip, 0.0..=1.0).text("least dip of n.v"));
        ui.add(egui::Slider::new(&mut g.reach, 1..=SuggestiveStyle::MAX_REACH).text("reach (px)"));
    });
    ui.horizontal(|ui| {
        ui.label("accent materials' lines");
        color_button(ui, &mut o.accent_color);
    });
    optional(
        ui,
        "thinner with distance",
        &mut o.width_falloff,
        |ui, f| {
            ui.add(
                egui::Slider::new(&mut f.full_width_distance, 0.1..=500.0)
                    .logarithmic(true)
                    .text("full width to (m)"),
            );
            ui.add(egui::Slider::new(&mut f.min_width, 0.0..=8.0).text("least width"));
        },
    );
}

/// A colour button editing `color` (sRGB with alpha).
pub(super) fn color_button(ui: &mut egui::Ui, color: &mut Color) {
    let mut rgba = color.to_srgba().to_f32_array();
    if ui.color_edit_button_rgba_unmultiplied(&mut rgba).changed() {
        *color = Color::srgba(rgba[0], rgba[1], rgba[2], rgba[3]);
    }
}

/// A checkbox turning an optional setting on (at its default) or off, and `edit`
/// for it while it is on.
pub(super) fn optional<T: Default>(
    ui: &mut egui::Ui,
    label: &str,
    setting: &mut Option<T>,
    edit: impl FnOnce(&mut egui::Ui, &mut T),
) {
    optional_with(ui, label, setting, T::default, edit);
}

/// [`optional`] for a setting whose type's default is not a valid value of it (a count
/// of 0): turned on at `make()`.
pub(super) fn optional_with<T>(
    ui: &mut egui::Ui,
    label: &str,
    setting: &mut Option<T>,
    make: impl FnOnce() -> T,
    edit: impl FnOnce(&mut egui::Ui, &mut T),
) {
    let mut on = setting.is_some();
    ui.checkbox(&mut on, label);
    match (on, setting.as_mut()) {
        (true, Some(value)) => edit(ui, value),
        (true, None) => *setting = Some(make()),
        (false, _) => *setting = None,
    }
}

fn line_style(ui: &mut egui::Ui, color: &mut Color, width: &mut f32, widest: f32) {
    ui.horizontal(|ui| {
        color_button(ui, color);
        ui.add(egui::Slider::new(width, Outlines::MIN_WIDTH..=widest).text("width"));
    });
}
