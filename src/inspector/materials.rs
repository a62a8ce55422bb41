//! The panel's sections for what is not a camera: toon materials, toon scenes and
//! entities with their own lines.

use bevy::prelude::*;
use bevy_egui::egui;

use super::{color_button, optional, optional_with};
use crate::prelude::*;

/// Every `ToonMaterial`'s shading; an asset is written only when the panel changed it
/// (writing marks it modified, which re-prepares it).
pub(super) fn toon_materials(
    ui: &mut egui::Ui,
    materials: &mut Assets<ToonMaterial>,
    ramps: &mut bevy::platform::collections::HashMap<AssetId<ToonMaterial>, Handle<Image>>,
) {
    let ids: Vec<AssetId<ToonMaterial>> = materials.ids().collect();
    if ids.is_empty() {
        ui.label("no toon material");
    }
    for (index, id) in ids.into_iter().enumerate() {
        let Some(material) = materials.get(id) else {
            continue;
        };
        let mut toon = material.extension.clone();
        ui.push_id(id, |ui| {
            ui.collapsing(format!("material {index}"), |ui| {
                ui.add(
                    egui::Slider::new(&mut toon.bands, 1..=ToonShading::MAX_BANDS).text("bands"),
                );
                ui.add(
                    egui::Slider::new(
                        &mut toon.band_smoothness,
                        0.0..=ToonShading::MAX_BAND_SMOOTHNESS,
                    )
                    .text("band smoothness"),
                );
                // Turned on at 8 levels: 0 (`u32`'s default) is out of range.
                optional_with(
                    ui,
                    "texture L* levels",
                    &mut toon.texture_levels,
                    || 8,
                    |ui, levels| {
                        ui.add(egui::Slider::new(
                            levels,
                            1..=ToonShading::MAX_TEXTURE_LEVELS,
                        ));
                    },
                );
                ui.horizontal(|ui| {
                    ui.label("banding");
                    ui.radio_value(&mut toon.banding, ToonBanding::PerLight, "per light");
                    ui.radio_value(&mut toon.banding, ToonBanding::Summed, "summed");
                });
                ui.horizontal(|ui| {
                    ui.label("ambient");
                    ui.radio_value(&mut toon.ambient, ToonAmbient::Fixed, "shadow colour");
                    ui.radio_value(&mut toon.ambient, ToonAmbient::Scene, "scene");
                    ui.radio_value(&mut toon.ambient, ToonAmbient::SceneBanded, "scene, banded");
                });
                ui.horizontal(|ui| {
                    ui.label("shadow filter");
                    ui.radio_value(&mut toon.shadow_filter, ToonShadowFilter::Hard, "hard");
                    ui.radio_value(
                        &mut toon.shadow_filter,
                        ToonShadowFilter::Camera,
                        "camera's",
                    );
                });
                ui.horizontal(|ui| {
                    ui.label("outlines");
                    ui.radio_value(&mut toon.outline, MaterialOutline::Drawn, "drawn");
                    ui.radio_value(&mut toon.outline, MaterialOutline::Hidden, "hidden");
                    ui.radio_value(&mut toon.outline, MaterialOutline::Accent, "accent");
                });
                if let Some(ramp) = toon.ramp.clone().or_else(|| ramps.get(&id).cloned()) {
                    let mut on = toon.ramp.is_some();
                    ui.checkbox(&mut on, "ramp");
                    if on {
                        toon.ramp = Some(ramp);
                        ramps.remove(&id);
                    } else {
                        toon.ramp = None;
                        ramps.insert(id, ramp);
                    }
                }
                ui.horizontal(|ui| {
                    ui.label("shadow");
                    color_button(ui, &mut toon.shadow_color);
                });
                let least = ToonShading::MIN_HIGHLIGHT;
                optional(ui, "specular", &mut toon.specular, |ui, s| {
                    ui.horizontal(|ui| {
                        color_button(ui, &mut s.color);
                        ui.add(egui::Slider::new(&mut s.size, least..=1.0).text("size"));
                    });
                });
                optional(ui, "rim", &mut toon.rim, |ui, r| {
                    ui.horizontal(|ui| {
                        color_button(ui, &mut r.color);
                        ui.add(egui::Slider::new(&mut r.width, least..=1.0).text("width"));
                    });
                });
            });
        });
        if toon != material.extension
            && let Some(mut material) = materials.get_mut(id)
        {
            material.extension = toon;
        }
    }
}

/// Every `ToonScene`'s shading (its bands and ambient; a change converts the scene's
/// meshes again). Written only when the panel changed it.
pub(super) fn toon_scenes(
    ui: &mut egui::Ui,
    scenes: &mut Query<(Entity, Option<&Name>, &mut ToonScene)>,
) {
    if scenes.is_empty() {
        ui.label("no ToonScene");
    }
    for (entity, name, mut scene) in scenes {
        let mut shading = scene.shading.clone();
        ui.push_id(entity, |ui| {
            ui.label(name.map_or_else(|| format!("scene {entity}"), |n| n.to_string()));
            ui.add(egui::Slider::new(&mut shading.bands, 1..=ToonShading::MAX_BANDS).text("bands"));
            ui.horizontal(|ui| {
                ui.label("ambient");
                ui.radio_value(&mut shading.ambient, ToonAmbient::Fixed, "shadow colour");
                ui.radio_value(&mut shading.ambient, ToonAmbient::Scene, "scene");
                ui.radio_value(
                    &mut shading.ambient,
                    ToonAmbient::SceneBanded,
                    "scene, banded",
                );
            });
        });
        if shading != scene.shading {
            scene.shading = shading;
        }
    }
}

/// Every entity's `EntityOutline`: hidden or a line, its colour, width and x-ray. A
/// component is written only when the panel changed it.
pub(super) fn entity_outlines(
    ui: &mut egui::Ui,
    entities: &mut Query<(Entity, Option<&Name>, &mut EntityOutline)>,
) {
    if entities.is_empty() {
        ui.label("no entity with an EntityOutline");
    }
    for (entity, name, mut outline) in entities {
        let mut edited = outline.clone();
        ui.push_id(entity, |ui| {
            ui.label(name.map_or_else(|| format!("entity {entity}"), |n| n.to_string()));
            let mut hidden = edited == EntityOutline::Hidden;
            ui.checkbox(&mut hidden, "hidden (no lines at all)");
            match (&mut edited, hidden) {
                (EntityOutline::Line { .. }, true) => edited = EntityOutline::Hidden,
                (EntityOutline::Hidden, false) => edited = EntityOutline::default(),
                (
                    EntityOutline::Line {
                        color,
                        width,
                        x_ray,
                    },
                    false,
                ) => {
                    ui.horizontal(|ui| {
                        color_button(ui, color);
                        ui.checkbox(x_ray, "x-ray");
                    });
                    ui.add(
                        egui::Slider::new(
                            width,
                            EntityOutline::MIN_WIDTH..=EntityOutline::MAX_WIDTH,
                        )
                        .text("width"),
                    );
                }
                (EntityOutline::Hidden, true) => {}
            }
        });
        if edited != *outline {
            *outline = edited;
        }
    }
}
