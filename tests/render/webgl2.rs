//! Under WebGL2-class limits (`WGPU_SETTINGS_PRIO=webgl2`: no storage buffers or
//! storage textures in shaders, no compute), every stage still renders and the main
//! tests' properties still hold. The setting is read once per process, so this runs
//! the examples, and this very test binary, as child processes with it set.

use std::process::Command;

use crate::common::*;
use crate::examples::{FRAMES, assert_not_blank, check_npr_buffers, run_with};

const WEBGL2: &[(&str, &str)] = &[("WGPU_SETTINGS_PRIO", "webgl2")];

#[test]
fn examples_render_under_webgl2_limits() {
    for name in ["statue", "compare", "forest", "gltf_scene"] {
        let frame = run_with(
            name,
            &["--frames", FRAMES],
            &format!("example_{name}_webgl2"),
            WEBGL2,
        );
        assert_not_blank(name, &frame);
    }
    check_npr_buffers("statue", WEBGL2);
    check_npr_buffers("forest", WEBGL2);
}

/// The tests re-run in a child under WebGL2 limits: AO in creases and not on open
/// floors, band counts, hard shadows as Bevy's, ramps and summed bands, edge classes,
/// per-material lines, MSAA, the depth twin, the horizon method's inner corner,
/// temporal accumulation without a trail.
const PROPERTY_TESTS: &[&str] = &[
    "ssao::crease_is_dark_and_open_floor_is_not",
    "ssao::half_resolution_still_finds_the_crease",
    "blur::blur_lowers_variance_on_the_floor",
    "toon::lit_sphere_shows_one_level_per_band",
    "toon::box_casts_a_shadow_on_a_toon_floor_per_light",
    "shadows::hard_shadows_are_bevys_hardware_filter",
    "outline::cube_on_floor_edges_are_classified",
    "edge_blocks::blocked_edges_draw_the_lines_of_the_per_pixel_passes",
    "material_lines::a_hidden_material_gets_no_silhouette",
    "banding::a_three_colour_ramp_gives_those_three_colours_on_a_lit_sphere",
    "banding::summed_banding_gives_bands_levels_under_two_lights",
    "msaa::silhouettes_keep_their_msaa_coverage_with_ssao",
    "depth::gpu_depth_matches_the_cpu_twin_at_near_plane_extremes",
    "curved::horizon_method_matches_the_inner_corner_integral",
    "temporal::a_moving_box_leaves_no_trail",
    "ao_apply::ambient_only_keeps_a_sunlit_crease_and_darkens_a_shadowed_one",
    "ao_apply::band_shift_gives_only_band_colours",
    "ao_apply::material_ao_reallocation_rebinds_toon_materials_without_asset_events",
    "material_multiply::toon_materials_multiply_the_ao_as_the_composite_does",
    "suggestive::a_torus_gets_suggestive_contours_and_a_plane_none",
    "entity_lines::only_the_marked_sphere_gets_its_line",
    "entity_lines::an_x_ray_line_shows_through_a_wall",
    "entity_lines::a_hidden_entity_gets_none_of_the_cameras_lines",
    "scene_light::ambient_light_lights_the_shade_in_scene_mode_only",
];

#[test]
fn main_properties_hold_under_webgl2_limits() {
    let output = {
        // The child renders; nothing else may meanwhile.
        let _gpu = gpu_lock();
        Command::new(std::env::current_exe().unwrap())
            .args(["--exact", "--test-threads", "1"])
            .args(PROPERTY_TESTS)
            .envs(WEBGL2.iter().copied())
            .output()
            .expect("the test binary runs itself")
    };
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "under WebGL2 limits:\n{stdout}\n{stderr}"
    );
    let passed = format!("{} passed; 0 failed", PROPERTY_TESTS.len());
    assert!(stdout.contains(&passed), "not every test ran: {stdout}");
    // Bevy says which of its plugins the limits switched off: proof they applied.
    assert!(
        stderr.contains("max_storage_buffers_per_shader_stage"),
        "the child did not run under WebGL2 limits: {stderr}"
    );
}
