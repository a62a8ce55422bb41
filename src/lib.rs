//! Non-photorealistic rendering for Bevy, after *Screen Space Ambient Occlusion for
//! Non-Photorealistic Rendering* (Lajzer, Nottingham, Cutler).
//!
//! Add [`NprPlugin`], then put components on cameras:
//! - [`Ssao`](ssao::Ssao): screen-space ambient occlusion, blurred and multiplied into
//!   the lit colour of opaque geometry (any material, `StandardMaterial` included).
//! - [`Outlines`](outline::Outlines): lines on silhouettes, ridges and valleys.
//!
//! and use [`ToonMaterial`](toon::ToonMaterial) on meshes for banded lighting.
//! - [`NprDebugView`](debug_view::NprDebugView): draw one of the intermediate buffers
//!   instead of the scene.
//!
//! A camera without these components renders exactly as plain Bevy and costs nothing.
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

pub mod blur;
pub mod composite;
pub mod debug_view;
pub mod gbuffer;
pub mod headless;
#[cfg(feature = "inspector")]
pub mod inspector;
pub mod outline;
pub mod ssao;
pub mod toon;
mod view;

use bevy::prelude::*;

/// Everything a user of the crate needs: the plugin and the camera components.
pub mod prelude {
    pub use crate::NprPlugin;
    pub use crate::blur::AoBlur;
    pub use crate::debug_view::NprDebugView;
    pub use crate::outline::{CreaseStyle, Outlines, SilhouetteStyle};
    pub use crate::ssao::{AoResolution, Ssao};
    pub use crate::toon::{ToonLight, ToonMaterial, ToonShading};
}

/// Adds every NPR stage: G-buffer linearisation, SSAO, blur, AO composite and the
/// debug view. Stages only run for cameras whose components ask for them.
pub struct NprPlugin;

impl Plugin for NprPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins((
            view::NprViewPlugin,
            gbuffer::GBufferPlugin,
            ssao::SsaoPlugin,
            blur::BlurPlugin,
            composite::CompositePlugin,
            outline::OutlinePlugin,
            debug_view::DebugViewPlugin,
            toon::ToonPlugin,
        ));
    }
}

/// The README's code, compiled as a doctest so it stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
