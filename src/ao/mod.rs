//! The AO chain, the paper's stages 1, 3, 4 and the AO part of 5: for every camera
//! with [`Ssao`], Bevy's prepass is gathered into a G-buffer (`gbuffer.rs`), sampled
//! into raw AO (`ssao.rs`, on a kernel made on the CPU in `kernel.rs`), optionally
//! accumulated over frames (`temporal.rs`), smoothed (`blur.rs`) and
//! multiplied into the lit colour (`composite.rs`), or drawn for toon materials to
//! apply themselves (`apply.rs`). `resources.rs` holds what the passes share per view,
//! `settings.rs` and `temporal_settings.rs` the public settings, `debug.rs` what the
//! debug view shows of the chain, `warnings.rs` what settings make the AO 1 everywhere.

mod apply;
mod blur;
mod blur_settings;
mod composite;
mod debug;
mod gbuffer;
mod kernel;
mod method;
pub(crate) mod resources;
mod settings;
mod ssao;
mod temporal;
mod temporal_settings;
mod warnings;

pub use settings::{AoApply, AoBlur, AoMethod, AoResolution, Ssao};
pub use temporal_settings::TemporalAo;

use bevy::{prelude::*, render::sync_component::SyncComponent};

/// The one way a view's AO state is cleaned up: everything every pass of the chain
/// keeps on a view goes when `Ssao` does (`TemporalAo` has its own, `temporal.rs`).
impl SyncComponent for Ssao {
    type Target = (
        Ssao,
        resources::AoUniform,
        resources::AoTextures,
        resources::AoBindGroups,
        resources::AoFloatPrecision,
        gbuffer::GBufferPipelineId,
        ssao::SsaoPipelineId,
        blur::BlurPipelineIds,
        composite::CompositePipelineId,
        apply::MaterialAoDraw,
        apply::AoAppliers,
    );
}

/// Every pass of the AO chain and the state they share.
pub(crate) struct AoPlugin;

impl Plugin for AoPlugin {
    fn build(&self, app: &mut App) {
        app.register_type::<Ssao>().add_plugins((
            resources::AoResourcesPlugin,
            gbuffer::GBufferPlugin,
            ssao::SsaoPlugin,
            temporal::TemporalPlugin,
            blur::BlurPlugin,
            composite::CompositePlugin,
            apply::MaterialAoPassPlugin,
            debug::AoDebugPlugin,
            warnings::AoWarningsPlugin,
        ));
    }
}
