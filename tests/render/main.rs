//! Rendering tests, in one binary so Bevy is linked once. A module per stage (`ssao`,
//! `ao_apply` (how the AO meets toon bands), `material_multiply` (toon materials
//! multiplying the AO in as the composite would),
//! `blur`, `outline`, `edge_blocks` (the default outlines' 2x2 flag blocks against flags a
//! pixel) and `material_lines` (per-material lines), `toon` and `banding`
//! (ramps, summed lights), `shadows` (the toon material's hard shadow lookups),
//! `depth` for the shared depth math), and across stages:
//! `msaa` (MSAA kept), `first_contact` (setup mistakes get one clear message),
//! `first_frame` (right from the first frame after a change), `lifecycle` (hundreds
//! of spawn/toggle/despawn cycles leave nothing behind), `sweep` (a table of extreme
//! configurations),
//! `plain` (a camera without our components is plain Bevy), `cost` (which passes run),
//! `extremes` (settings and scenes at their limits), `reference` (our AO against the
//! ray-traced reference), `examples` (the example binaries), `webgl2` (the examples
//! and the main properties under WebGL2-class limits) and `inspector`. They run
//! on the machine's Vulkan adapter (Mesa's software driver without a GPU); a machine
//! with no adapter fails them.

#[cfg(not(feature = "headless"))]
compile_error!(
    "the rendering tests need the `headless` feature: cargo test --features inspector,headless"
);

mod ao_apply;
#[path = "../../examples/common/ao_error.rs"]
mod ao_error;
#[path = "../../examples/common/ao_reference.rs"]
mod ao_reference;
#[path = "../../examples/common/ao_scenes.rs"]
mod ao_scenes;
mod artifacts;
mod banding;
mod blur;
#[path = "../../examples/common/chart.rs"]
mod chart;
mod common;
mod cost;
mod curved;
mod depth;
mod edge_blocks;
mod entity_lines;
mod examples;
mod extremes;
mod first_contact;
mod first_frame;
mod gltf;
#[cfg(feature = "inspector")]
mod inspector;
mod lifecycle;
mod line_width;
mod material_lines;
mod material_multiply;
mod memory;
mod msaa;
mod outline;
mod plain;
mod post_process;
mod reference;
mod scene_light;
mod shadows;
mod ssao;
#[path = "../../examples/common/statue_scene.rs"]
mod statue_scene;
mod suggestive;
mod sweep;
mod temporal;
mod toon;
mod webgl2;
