//! `--size WIDTHxHEIGHT`, parsed the same way by every example.

use bevy::math::UVec2;

// Every example includes this file; each renders through the headless harness.
#[cfg(not(feature = "headless"))]
compile_error!(
    "the examples need the `headless` feature: cargo run --features inspector,headless --example ..."
);

/// Parses `WIDTHxHEIGHT` (spaces around either number allowed) for clap's
/// `value_parser`. A zero becomes 1: a window or image needs a pixel each way.
pub fn parse_size(text: &str) -> Result<UVec2, String> {
    let (w, h) = text
        .split_once('x')
        .ok_or_else(|| format!("expected WIDTHxHEIGHT, got {text:?}"))?;
    let parse = |s: &str| s.trim().parse::<u32>().map_err(|e| format!("{s:?}: {e}"));
    Ok(UVec2::new(parse(w)?, parse(h)?).max(UVec2::ONE))
}
