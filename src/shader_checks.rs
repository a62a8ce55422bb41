//! Checks of the crate's WGSL sources that no rendering test can make. WebGL2 runs
//! shaders as GLSL ES 3.00, and the rendering tests' WebGL2 re-runs
//! (`WGPU_SETTINGS_PRIO=webgl2`) keep WebGL2's limits on Vulkan: they never compile
//! GLSL.

/// WGSL built-ins that naga 29's GLSL backend writes as GLSL ES 3.1 functions
/// (`packUnorm4x8`, `findLSB`, `bitCount`, `bitfieldExtract`, ...) or refuses below
/// ES 3.1: a WebGL2 shader that calls one does not compile. (`unpack4x8unorm` and the
/// 2x16 packs are ES 3.00 or written out by naga there.)
const GLSL_ES_3_1_BUILTINS: &[&str] = &[
    "pack4x8snorm",
    "pack4x8unorm",
    "firstTrailingBit",
    "firstLeadingBit",
    "countLeadingZeros",
    "countTrailingZeros",
    "countOneBits",
    "reverseBits",
    "extractBits",
    "insertBits",
];

/// No shader of the crate calls a built-in that WebGL2 lacks (comments aside).
#[test]
fn shaders_call_no_glsl_es_3_1_builtin() {
    let shaders = crate::crate_sources("wgsl");
    assert!(shaders.len() >= 20, "found {} shaders", shaders.len());
    let mut calls = Vec::new();
    for (path, text) in &shaders {
        for (number, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or_default();
            let words = code.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'));
            for word in words.filter(|word| GLSL_ES_3_1_BUILTINS.contains(word)) {
                calls.push(format!("{}:{}: {word}", path.display(), number + 1));
            }
        }
    }
    assert!(calls.is_empty(), "GLSL ES 3.1 built-ins: {calls:#?}");
}
