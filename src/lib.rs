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
pub mod debug_view;
pub mod diagnostics;
mod fullscreen;
#[cfg(feature = "headless")]
pub mod headless;
#[cfg(feature = "inspector")]
pub mod inspector;
mod material_ao;
pub mod outline;
pub mod prepass;
pub mod toon;
pub mod validation;

use bevy::{
    core_pipeline::{
        core_3d::{main_opaque_pass_3d, main_transparent_pass_3d},
        schedule::{Core3d, Core3dSystems},
        upscaling::upscaling,
    },
    prelude::*,
    render::RenderApp,
};

/// Everything a user of the crate needs: the plugin and the components.
pub mod prelude {
    pub use crate::NprPlugin;
    pub use crate::ao::{AoApply, AoBlur, AoMethod, AoResolution, Ssao, TemporalAo};
    pub use crate::debug_view::NprDebugView;
    pub use crate::outline::{
        CreaseStyle, EntityOutline, Outlines, SilhouetteStyle, SuggestiveStyle, WidthFalloff,
    };
    pub use crate::toon::{
        MaterialOutline, ToonAmbient, ToonBanding, ToonChoice, ToonLight, ToonMaterial,
        ToonMaterialExt, ToonScene, ToonShading, ToonShadowFilter,
    };
    pub use crate::validation::Sanitize;
}

/// The NPR passes of a camera, in the order they run in Bevy's `Core3d` schedule.
/// Order your own render systems against them, e.g.
/// `my_pass.after(NprSystems::Composite).before(NprSystems::Outline)`.
///
/// # Against Bevy's post-processing
/// The AO chain runs between Bevy's prepass and main pass, `Composite` inside the main
/// pass (after the opaque phase, before the transparent one). The lines
/// (`EntityMask`, `Outline`, `EntityLines`) run after `Core3dSystems::MainPass` and
/// before `Core3dSystems::EarlyPostProcess`: they are part of the scene's colour, so
/// every effect of Bevy's that reads the colour sees them, as it sees the geometry:
/// TAA (`EarlyPostProcess`) resolves their jitter with the edges they follow; motion
/// blur, bloom and depth of field (`PostProcess`, before tonemapping) blur, bloom and
/// defocus them with the surfaces they belong to; tonemapping maps their colour;
/// FXAA, SMAA and CAS (`PostProcess`, after tonemapping) smooth them. `DebugView`
/// draws after upscaling, over everything.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NprSystems {
    /// Prepass depth and normals gathered into the AO G-buffer (after Bevy's prepass).
    GBuffer,
    /// Raw AO from the G-buffer.
    Ssao,
    /// The raw AO blended with last frame's (cameras with `TemporalAo`).
    Temporal,
    /// The raw AO smoothed.
    Blur,
    /// The AO drawn for toon materials that apply it themselves (`Ssao::apply` not
    /// `Multiply`), before Bevy's main pass.
    MaterialAo,
    /// The AO multiplied into the lit opaque colour (after Bevy's opaque pass, before
    /// its transparent pass).
    Composite,
    /// The meshes with an [`EntityOutline`](outline::EntityOutline) drawn into their
    /// mask (every 3D camera that sees one).
    EntityMask,
    /// Lines over the colour (cameras with `Outlines`).
    Outline,
    /// The lines of entities with an `EntityOutline`, over the camera's lines.
    EntityLines,
    /// A buffer drawn instead of the scene, into the output after upscaling.
    DebugView,
}

/// Adds every NPR stage: the AO chain (G-buffer, SSAO, blur, composite), outlines,
/// toon shading (`ToonMaterial`, `ToonLight`) and the debug view. Stages only run for
/// cameras whose components ask for them. Add it after `DefaultPlugins`.
pub struct NprPlugin;

impl Plugin for NprPlugin {
    fn build(&self, app: &mut App) {
        if !validation::first_npr_plugin(app) {
            return;
        }
        app.add_plugins((
            prepass::PrepassPlugin,
            material_ao::MaterialAoPlugin,
            ao::AoPlugin,
            outline::OutlinePlugin,
            toon::ToonPlugin,
            debug_view::DebugViewPlugin,
        ));
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        use NprSystems::*;
        render_app.configure_sets(
            Core3d,
            (
                (GBuffer, Ssao, Temporal, Blur, MaterialAo)
                    .chain()
                    .after(Core3dSystems::Prepass)
                    .before(Core3dSystems::MainPass),
                Composite
                    .after(main_opaque_pass_3d)
                    .before(main_transparent_pass_3d),
                (EntityMask, Outline, EntityLines)
                    .chain()
                    .after(Core3dSystems::MainPass)
                    .before(Core3dSystems::EarlyPostProcess),
                DebugView.after(upscaling),
            ),
        );
    }

    /// Added twice, the second copy warns and does nothing (instead of Bevy's panic).
    fn is_unique(&self) -> bool {
        false
    }
}

/// The README's code, compiled as a doctest so it stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
