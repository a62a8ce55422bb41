//! Where the NPR passes run in Bevy's `Core3d` schedule: [`NprSystems`] and its order,
//! configured once. Every stage puts its render systems in its set from here.

use bevy::{
    core_pipeline::{
        core_3d::{main_opaque_pass_3d, main_transparent_pass_3d},
        schedule::{Core3d, Core3dSystems},
        upscaling::upscaling,
    },
    prelude::*,
};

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
    /// The AO texels (with their depths and normals) packed for toon materials that
    /// apply the AO themselves (a camera with toon meshes in view: all it sees, or
    /// beside others with `Ssao::apply` not `Multiply`), before Bevy's main pass.
    MaterialAo,
    /// The AO multiplied into the lit opaque colour (after Bevy's opaque pass, before
    /// its transparent pass), on a camera that sees meshes of other materials than toon.
    Composite,
    /// The meshes with an [`EntityOutline`](crate::outline::EntityOutline) drawn into their
    /// mask (every 3D camera that sees one).
    EntityMask,
    /// Lines over the colour (cameras with `Outlines`).
    Outline,
    /// The lines of entities with an `EntityOutline`, over the camera's lines.
    EntityLines,
    /// A buffer drawn instead of the scene, into the output after upscaling.
    DebugView,
}

/// Orders the sets in the render app's `Core3d` schedule.
pub(crate) fn configure(render_app: &mut SubApp) {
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
