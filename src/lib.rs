//! Non-photorealistic rendering for Bevy, after *Screen Space Ambient Occlusion for
//! Non-Photorealistic Rendering* (Lajzer, Nottingham, Cutler).
//!
//! Add [`NprPlugin`], then put components on cameras:
//! - [`Ssao`](ao::Ssao): screen-space ambient occlusion, blurred and multiplied into
//!   the lit colour of opaque geometry (any material, `StandardMaterial` included).
//! - [`Outlines`](outline::Outlines): lines on silhouettes, ridges and valleys.
//! - [`NprDebugView`](debug_view::NprDebugView): draw one of the intermediate buffers
//!   instead of the scene.
//!
//! Use [`ToonMaterial`](toon::ToonMaterial) on meshes for banded lighting, and
//! [`ToonLight`](toon::ToonLight) on lights to band each light its own way.
//!
//! A camera without these components renders exactly as plain Bevy and costs nothing,
//! but for two things other entities ask of it: while another camera's toon materials
//! apply its AO (`Ssao::apply`), a clear of the shared material-AO texture before its
//! main pass, and the lines of the meshes it sees that have an
//! [`EntityOutline`](outline::EntityOutline).
//! The passes run in the order of [`NprSystems`].
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_npr_ssao::prelude::*;
//!
//! App::new()
//!     .add_plugins((DefaultPlugins, NprPlugin))
//!     .add_systems(Startup, |mut commands: Commands| {
//!         commands.spawn((Camera3d::default(), Ssao::high()));
//!     })
//!     .run();
//! ```

#![warn(missing_docs)]

pub mod ao;
mod bevy_workarounds;
pub mod debug_view;
pub mod diagnostics;
mod fullscreen;
#[cfg(feature = "headless")]
pub mod headless;
#[cfg(feature = "inspector")]
pub mod inspector;
mod material_ao;
pub mod memory;
pub mod outline;
pub mod prepass;
mod schedule;
#[cfg(test)]
mod shader_checks;
pub mod toon;
pub mod validation;

use bevy::{prelude::*, render::RenderApp};

/// The crate's source files under `src` whose names end in `.{extension}`, each with
/// its text: for the tests that read the sources.
#[cfg(test)]
fn crate_sources(extension: &str) -> Vec<(std::path::PathBuf, String)> {
    fn walk(dir: &std::path::Path, extension: &str, out: &mut Vec<(std::path::PathBuf, String)>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(&path, extension, out);
            } else if path.extension().is_some_and(|e| e == extension) {
                let text = std::fs::read_to_string(&path).unwrap();
                out.push((path, text));
            }
        }
    }
    let mut files = Vec::new();
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    walk(&src, extension, &mut files);
    files
}

pub use schedule::NprSystems;

/// Everything a user of the crate needs: the plugin and the components.
pub mod prelude {
    pub use crate::NprPlugin;
    pub use crate::ao::{AoApply, AoBlur, AoMethod, AoResolution, Ssao, TemporalAo};
    pub use crate::debug_view::NprDebugView;
    pub use crate::outline::{
        CreaseStyle, EntityOutline, Outlines, SilhouetteStyle, SuggestiveStyle, WidthFalloff,
    };
    pub use crate::toon::{
        MaterialOutline, ToonAmbient, ToonBanding, ToonChoice, ToonHighlight, ToonLight,
        ToonMaterial, ToonMaterialExt, ToonRim, ToonScene, ToonShading, ToonShadowFilter,
    };
}

/// Adds every NPR stage: the AO chain (G-buffer, SSAO, blur, composite), outlines,
/// toon shading (`ToonMaterial`, `ToonLight`) and the debug view. Stages only run for
/// cameras whose components ask for them. Add it after `DefaultPlugins`.
pub struct NprPlugin;

impl Plugin for NprPlugin {
    fn build(&self, app: &mut App) {
        if !first_npr_plugin(app) {
            return;
        }
        app.add_plugins((
            memory::MemoryPlugin,
            prepass::PrepassPlugin,
            material_ao::MaterialAoPlugin,
            ao::AoPlugin,
            outline::OutlinePlugin,
            toon::ToonPlugin,
            debug_view::DebugViewPlugin,
            bevy_workarounds::BevyWorkaroundsPlugin,
        ));
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        schedule::configure(render_app);
    }

    /// Added twice, the second copy warns and does nothing (instead of Bevy's panic).
    fn is_unique(&self) -> bool {
        false
    }
}

/// Checks the app `NprPlugin` is being added to; `false` when this copy must do
/// nothing. Panics, naming the fix, where nothing sane can be done.
fn first_npr_plugin(app: &App) -> bool {
    if app.is_plugin_added::<NprPlugin>() {
        warn!("NprPlugin was added twice; the second one is ignored");
        return false;
    }
    assert!(
        app.is_plugin_added::<bevy::asset::AssetPlugin>(),
        "NprPlugin needs Bevy's AssetPlugin and RenderPlugin: add NprPlugin after \
         DefaultPlugins, e.g. `app.add_plugins((DefaultPlugins, NprPlugin))`"
    );
    if app.get_sub_app(RenderApp).is_none() {
        warn!(
            "NprPlugin was added to an app without Bevy's RenderPlugin: nothing will be \
             rendered (add NprPlugin after DefaultPlugins)"
        );
    }
    true
}

/// The README's code, compiled as a doctest so it stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
