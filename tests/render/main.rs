//! Rendering tests, one module per stage, in one binary so Bevy is linked once.
//! They run on the machine's Vulkan adapter (Mesa's software driver without a GPU);
//! a machine with no adapter fails them.

#[path = "../../examples/common/ao_reference.rs"]
mod ao_reference;
#[path = "../../examples/common/ao_scenes.rs"]
mod ao_scenes;
mod blur;
mod common;
mod cost;
mod examples;
mod extremes;
#[cfg(feature = "inspector")]
mod inspector;
mod outline;
mod plain;
mod reference;
mod ssao;
#[path = "../../examples/common/statue_scene.rs"]
mod statue_scene;
mod toon;
