//! Rendering tests, one module per stage, in one binary so Bevy is linked once.
//! They run on the machine's Vulkan adapter (Mesa's software driver without a GPU);
//! a machine with no adapter fails them.

mod blur;
mod common;
mod cost;
mod examples;
mod extremes;
#[cfg(feature = "inspector")]
mod inspector;
mod outline;
mod plain;
mod ssao;
mod toon;
