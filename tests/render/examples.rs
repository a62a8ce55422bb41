//! Every example runs headless with `--screenshot` and `--frames`, exits 0 and draws
//! something: a varied image, outline pixels and AO-darkened pixels where it has them.

use std::{path::PathBuf, process::Command};

use bevy_npr_ssao::headless::Frame;

use crate::common::*;

/// Frames an example runs before its capture (1/30 s of animation each): enough for the
/// temporal AO's eight-frame history and the scenes' first movements. The forest's
/// shadow maps make each of its frames cost about 0.2 s at any size.
pub const FRAMES: &str = "10";
/// The forest's frames between which the tests look for movement, as `--frames` and
/// `--also-at`: the 25 frames between (0.83 s) change 48 % of the pixels, and with a
/// still camera the sun's shadows move on 0.65 % of them where nothing else moved (0.86 %
/// in the 50 frames the test waited before; it asks for 0.2 %).
const MOTION_FRAMES: &str = "30";
const EARLY_FRAME: u32 = 5;

/// The examples cargo built beside this test binary (`cargo test` builds them; `cargo
/// test --test render` does not, so a binary older than the code it is built from fails
/// here instead of testing that older code).
fn example(name: &str) -> PathBuf {
    let deps = std::env::current_exe()
        .unwrap()
        .parent()
        .unwrap()
        .to_path_buf();
    let binary = deps.parent().unwrap().join("examples").join(name);
    if let Ok(built) = std::fs::metadata(&binary).and_then(|m| m.modified()) {
        let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
        let sources = [manifest.join("src"), manifest.join("examples")];
        if let Some((changed, path)) = newest_file(&sources)
            && changed > built
        {
            panic!(
                "{name} was built before {path:?} last changed: `cargo test --test render` \
                 does not build the examples; run the README's `cargo test --features \
                 inspector,headless`, or `cargo build --features inspector,headless \
                 --examples` first"
            );
        }
    }
    binary
}

/// The most recently modified file under `roots`, with its time.
fn newest_file(roots: &[PathBuf]) -> Option<(std::time::SystemTime, PathBuf)> {
    let mut stack = roots.to_vec();
    let mut newest = None;
    while let Some(path) = stack.pop() {
        let Ok(metadata) = std::fs::metadata(&path) else {
            continue;
        };
        if metadata.is_dir() {
            if let Ok(entries) = std::fs::read_dir(&path) {
                stack.extend(entries.flatten().map(|entry| entry.path()));
            }
        } else if let Ok(modified) = metadata.modified()
            && newest.as_ref().is_none_or(|(time, _)| modified > *time)
        {
            newest = Some((modified, path));
        }
    }
    newest
}

/// Runs `name` headless and reads back its PNG.
pub fn run(name: &str, args: &[&str], png: &str) -> Frame {
    run_with(name, args, png, &[])
}

/// Runs `name` headless with environment variables `env`, checks that it exited 0 and
/// logged no error (wgpu validation errors included), and reads back its PNG.
pub fn run_with(name: &str, args: &[&str], png: &str, env: &[(&str, &str)]) -> Frame {
    run_also_at(name, args, png, env, None).0
}

/// Like [`run_with`], also capturing after `also_at` frames of the same run (the
/// examples' `--also-at`): (the last frame, the earlier one if asked for).
fn run_also_at(
    name: &str,
    args: &[&str],
    png: &str,
    env: &[(&str, &str)],
    also_at: Option<u32>,
) -> (Frame, Option<Frame>) {
    let _gpu = gpu_lock();
    let path = out_path(png);
    let also_at_arg = also_at.map(|n| n.to_string());
    let early_path = also_at.map(|n| path.with_file_name(format!("{png}_at_{n}.png")));
    // No earlier run's image may stand in for one this run failed to write.
    for stale in std::iter::once(&path).chain(&early_path) {
        let _ = std::fs::remove_file(stale);
    }
    let output = Command::new(example(name))
        .args(["--screenshot", path.to_str().unwrap(), "--size", "192x144"])
        .args(args)
        .args(also_at_arg.iter().flat_map(|n| ["--also-at", n.as_str()]))
        .envs(env.iter().copied())
        .output()
        .unwrap_or_else(|e| panic!("{name} did not start: {e} (built at {:?}?)", example(name)));
    let log = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "{name} {args:?} {env:?} exited with {}: {log}",
        output.status
    );
    let errors: Vec<&str> = log.lines().filter(|l| l.contains("ERROR")).collect();
    assert!(
        errors.is_empty(),
        "{name} {args:?} {env:?} logged errors: {errors:#?}"
    );
    let read = |path: &std::path::Path| {
        let image = image::open(path)
            .unwrap_or_else(|e| panic!("{name}: {path:?}: {e}"))
            .to_rgba8();
        Frame {
            size: bevy::math::UVec2::new(image.width(), image.height()),
            rgba: image.into_raw(),
            floats: None,
        }
    };
    (read(&path), early_path.as_deref().map(read))
}

fn luminance(p: &[u8]) -> f32 {
    (0.2126 * p[0] as f32 + 0.7152 * p[1] as f32 + 0.0722 * p[2] as f32) / 255.0
}

pub fn assert_not_blank(name: &str, frame: &Frame) {
    let values: Vec<f32> = frame.rgba.chunks_exact(4).map(luminance).collect();
    let (mean, variance) = mean_variance(&values);
    assert!(
        variance > 1e-3 && mean > 0.05,
        "{name}: blank image (mean {mean}, variance {variance})"
    );
}

/// Pixels of the `Edges` debug view that are edges, and pixels of the `BlurredAo`
/// view darker than `CREASE_AO` (creases) and brighter than `OPEN_AO` (open ground).
/// The counts are small parts of the 192 x 144 (27,648) pixels: every example shows
/// several objects whose outlines run to hundreds of pixels (100 edge pixels), stands
/// them on ground they crease (50 darkened pixels) and shows open ground or sky (1,000
/// unoccluded pixels); an example without edges, AO or open space fails.
pub fn check_npr_buffers(name: &str, env: &[(&str, &str)]) {
    let tag = env.first().map_or(String::new(), |(_, v)| format!("_{v}"));
    let edges = run_with(
        name,
        &["--frames", FRAMES, "--debug-view", "edges"],
        &format!("example_{name}_edges{tag}"),
        env,
    );
    let edge_pixels = edges
        .rgba
        .chunks_exact(4)
        .filter(|p| p[..3] != [0, 0, 0])
        .count();
    assert!(edge_pixels > 100, "{name}: only {edge_pixels} edge pixels");
    let ao = run_with(
        name,
        &["--frames", FRAMES, "--debug-view", "blurred-ao"],
        &format!("example_{name}_ao{tag}"),
        env,
    );
    let dark = ao.values().iter().filter(|&&v| v < CREASE_AO).count();
    assert!(dark > 50, "{name}: only {dark} AO-darkened pixels");
    let open = ao.values().iter().filter(|&&v| v > OPEN_AO).count();
    println!("{name}{tag}: {edge_pixels} edge pixels, {dark} AO-darkened, {open} unoccluded");
    assert!(open > 1000, "{name}: only {open} unoccluded pixels");
}

#[test]
fn statue_runs_and_draws() {
    assert_not_blank(
        "statue",
        &run("statue", &["--frames", FRAMES], "example_statue"),
    );
    assert_not_blank(
        "statue figure",
        &run(
            "statue",
            &["--frames", FRAMES, "--figure"],
            "example_statue_figure",
        ),
    );
    check_npr_buffers("statue", &[]);
}

#[test]
fn compare_runs_and_draws() {
    let frame = run("compare", &["--frames", FRAMES], "example_compare");
    assert_not_blank("compare", &frame);
    // With the SSAO cameras (right column) applying their AO as ambient only and band
    // shift, the cameras without AO (left column), which draw before and between them,
    // are unchanged, and the right column differs.
    let mixed = run(
        "compare",
        &["--frames", FRAMES, "--mixed-ao"],
        "example_compare_mixed_ao",
    );
    let half = frame.size.x / 2;
    let (left, right) = (
        max_difference_in(&frame, &mixed, 0..half),
        max_difference_in(&frame, &mixed, half..frame.size.x),
    );
    println!("compare --mixed-ao: left column differs by {left}/255, right by {right}/255");
    assert!(left <= 1, "the cameras without AO changed by {left}/255");
    assert!(
        right > 8,
        "the mixed AO modes changed the SSAO cameras by {right}/255"
    );
}

#[test]
fn texture_bands_runs_and_draws() {
    assert_not_blank(
        "texture_bands",
        &run(
            "texture_bands",
            &["--frames", FRAMES],
            "example_texture_bands",
        ),
    );
}

#[test]
fn forest_runs_draws_and_moves() {
    let (late, early) = run_also_at(
        "forest",
        &["--frames", MOTION_FRAMES],
        "example_forest",
        &[],
        Some(EARLY_FRAME),
    );
    let early = early.expect("the early capture");
    assert_not_blank("forest", &late);
    let changed = early
        .rgba
        .chunks_exact(4)
        .zip(late.rgba.chunks_exact(4))
        .filter(|(a, b)| a.iter().zip(b.iter()).any(|(x, y)| x.abs_diff(*y) > 8))
        .count();
    let fraction = changed as f32 / (early.rgba.len() / 4) as f32;
    assert!(
        fraction > 0.02,
        "forest: only {:.1} % of pixels changed between frames {EARLY_FRAME} and \
         {MOTION_FRAMES}",
        100.0 * fraction
    );
    check_npr_buffers("forest", &[]);
}

/// Pixels darker with shadow maps than without, at the same moment.
fn shadow_mask(lit: &Frame, unlit: &Frame) -> Vec<bool> {
    lit.rgba
        .chunks_exact(4)
        .zip(unlit.rgba.chunks_exact(4))
        .map(|(a, b)| luminance(a) < luminance(b) - 0.04)
        .collect()
}

/// The forest with a still camera at frames `EARLY_FRAME` and `MOTION_FRAMES` of one
/// run, with shadow maps or without: (the early frame, the late one).
fn still_forest(shadows: bool) -> (Frame, Frame) {
    let mut args = vec!["--frames", MOTION_FRAMES, "--still-camera"];
    if !shadows {
        args.push("--no-shadows");
    }
    let png = format!("example_forest_still_shadows_{shadows}");
    let (late, early) = run_also_at("forest", &args, &png, &[], Some(EARLY_FRAME));
    (early.expect("the early capture"), late)
}

#[test]
fn forest_sun_shadows_move() {
    let (early_lit, late_lit) = still_forest(true);
    let (early_unlit, late_unlit) = still_forest(false);
    let early = shadow_mask(&early_lit, &early_unlit);
    let late = shadow_mask(&late_lit, &late_unlit);
    let count = |mask: &[bool]| mask.iter().filter(|&&s| s).count();
    let pixels = early.len() as f32;
    assert!(
        count(&early) as f32 > 0.05 * pixels && count(&late) as f32 > 0.05 * pixels,
        "the forest casts shadows: {} and {} of {pixels} pixels",
        count(&early),
        count(&late)
    );
    // Where no object moved (the shadowless images agree), only the sun can have moved
    // a shadow.
    let still: Vec<bool> = early_unlit
        .rgba
        .chunks_exact(4)
        .zip(late_unlit.rgba.chunks_exact(4))
        .map(|(a, b)| a.iter().zip(b).all(|(x, y)| x.abs_diff(*y) <= 2))
        .collect();
    let moved = (0..early.len())
        .filter(|&i| still[i] && early[i] != late[i])
        .count();
    println!(
        "shadow pixels {} -> {}, moved where nothing else did: {moved} of {} still pixels",
        count(&early),
        count(&late),
        count(&still)
    );
    assert!(
        moved as f32 > 0.002 * pixels,
        "the sun's shadows moved on only {moved} still pixels"
    );
}

/// The glTF example: the camp drawn (the conversion itself is `gltf.rs`'s), and with
/// `--select` an orange line round the character that the plain run does not have.
#[test]
fn gltf_scene_runs_and_draws() {
    let toon = run("gltf_scene", &["--frames", FRAMES], "example_gltf_scene");
    assert_not_blank("gltf_scene", &toon);
    let selected = run(
        "gltf_scene",
        &["--frames", FRAMES, "--select"],
        "example_gltf_scene_select",
    );
    let orange = |frame: &Frame| {
        frame
            .rgba
            .chunks_exact(4)
            .filter(|p| p[0] > 200 && (90..190).contains(&p[1]) && p[2] < 80)
            .count()
    };
    let (plain, marked) = (orange(&toon), orange(&selected));
    println!("gltf_scene: orange pixels {plain} plain, {marked} selected");
    assert!(
        marked > plain + 60,
        "the selection line: {marked} vs {plain} orange pixels"
    );
}
