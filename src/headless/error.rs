//! Why a headless render fails, and how wgpu's errors reach the harness.

#[cfg(doc)]
use super::{AwaitedAssets, HeadlessRenderer};
use bevy::{
    prelude::*,
    render::error_handler::{RenderError, RenderErrorPolicy},
};

/// Why a headless render produced no image.
#[derive(Debug)]
pub enum HeadlessError {
    /// No GPU adapter (not even a software one such as Mesa's lavapipe) was found.
    NoAdapter,
    /// A render pipeline failed to compile; the message says which and why.
    PipelineFailed(String),
    /// The pipelines did not finish compiling, or no capture arrived, within the frame
    /// budget ([`HeadlessRenderer::max_frames`]).
    Timeout {
        /// Frames rendered before giving up.
        frames: u32,
        /// The labels of the pipelines still waiting to compile, and why when the
        /// cache knows (a shader or import that never arrived).
        pending: Vec<String>,
    },
    /// wgpu reported an error (a validation error, out of memory, a lost device); the
    /// harness stops rendering at the first one instead of quitting the app.
    RenderError(String),
    /// Every pipeline had compiled, but consecutive captures kept differing: the scene
    /// is animated (use [`HeadlessRenderer::render_after`]) or the output is unstable.
    Unstable {
        /// Captures compared before giving up.
        captures: u32,
    },
    /// An asset of [`AwaitedAssets`] failed to load; the message says which and why.
    AssetFailed(String),
}

impl core::fmt::Display for HeadlessError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            HeadlessError::NoAdapter => write!(
                f,
                "no GPU adapter: install a Vulkan driver (on Debian: mesa-vulkan-drivers libvulkan1)"
            ),
            HeadlessError::PipelineFailed(why) => write!(f, "a render pipeline failed: {why}"),
            HeadlessError::RenderError(why) => write!(f, "wgpu reported an error: {why}"),
            HeadlessError::Timeout { frames, pending } if pending.is_empty() => {
                write!(f, "the frame did not settle in {frames} frames")
            }
            HeadlessError::Timeout { frames, pending } => write!(
                f,
                "the frame did not settle in {frames} frames; still waiting: {}",
                pending.join("; ")
            ),
            HeadlessError::AssetFailed(why) => write!(f, "an awaited asset failed: {why}"),
            HeadlessError::Unstable { captures } => write!(
                f,
                "{captures} consecutive captures all differed: the scene moves or the output \
                 is unstable"
            ),
        }
    }
}

impl std::error::Error for HeadlessError {}

/// The errors wgpu reported, in the main world, for the harness to fail on.
#[derive(Resource, Default)]
pub(super) struct RenderErrors(pub(super) Vec<String>);

/// Bevy's default handler quits the app; a test wants the error itself.
pub(super) fn record_render_error(
    error: &RenderError,
    main_world: &mut World,
    _render_world: &mut World,
) -> RenderErrorPolicy {
    main_world
        .resource_mut::<RenderErrors>()
        .0
        .push(format!("{:?}: {}", error.ty, error.description));
    RenderErrorPolicy::StopRendering
}
