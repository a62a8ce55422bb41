// Temporal accumulation (`TemporalAo`): this frame's raw AO blended into last frame's,
// reprojected with Bevy's motion vectors. Writes the new history (AO, depth, normal,
// frame count, as bits) and the accumulated AO the blur reads.
#import bevy_npr_ssao::prepass::{view, is_sky}
#import bevy_npr_ssao::ao::{ao, gbuffer_texel, prepass_texel, ao_view_position}

struct TemporalSettings {
    previous_view_from_world: mat4x4<f32>,
    // Most frames a pixel's history averages.
    max_frames: f32,
    // 0 where there is no history yet (first frame, resized).
    history_valid: f32,
    // Relative depth difference that drops the history.
    depth_tolerance: f32,
}

@group(2) @binding(0) var raw_ao: texture_2d<f32>;
@group(2) @binding(1) var history: texture_2d<u32>;
#ifdef MULTISAMPLED
@group(2) @binding(2) var motion_vectors: texture_multisampled_2d<f32>;
#else
@group(2) @binding(2) var motion_vectors: texture_2d<f32>;
#endif
@group(2) @binding(3) var<uniform> temporal: TemporalSettings;

// Normals this far apart (cosine) are different surfaces.
const MIN_NORMAL_COS: f32 = 0.9;
// The history may lie this far outside the range of the current raw AO around the
// pixel: the raw AO is noisy, its 3x3 range is wide where the noise is, narrow where
// the AO is flat; an old value outside it is a ghost.
const CLAMP_MARGIN: f32 = 0.05;

struct Output {
    @location(0) history: vec4<u32>,
    @location(1) accumulated: vec4<f32>,
}

// A unit normal in 30 bits, 10 per component (GLSL ES 3.0 has no packSnorm4x8).
fn pack_normal(n: vec3<f32>) -> u32 {
    let q = vec3<u32>(round(clamp(n * 0.5 + 0.5, vec3(0.0), vec3(1.0)) * 1023.0));
    return q.x | (q.y << 10u) | (q.z << 20u);
}

fn unpack_normal(bits: u32) -> vec3<f32> {
    let q = vec3<u32>(bits & 1023u, (bits >> 10u) & 1023u, (bits >> 20u) & 1023u);
    return vec3<f32>(q) / 1023.0 * 2.0 - 1.0;
}

fn output(value: f32, texel: vec4<f32>, frames: f32) -> Output {
    var out: Output;
    out.history = vec4(bitcast<u32>(value), bitcast<u32>(texel.w), pack_normal(texel.xyz), bitcast<u32>(frames));
    out.accumulated = vec4(value);
    return out;
}

@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> Output {
    let pixel = vec2<i32>(floor(position.xy));
    let size = vec2<i32>(ao.ao_size);
    let current = textureLoad(raw_ao, pixel, 0).x;
    let texel = gbuffer_texel(pixel);
    if is_sky(texel.w) {
        return output(current, texel, 1.0);
    }
    var low = current;
    var high = current;
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let v = textureLoad(raw_ao, clamp(pixel + vec2(dx, dy), vec2(0), size - 1), 0).x;
            low = min(low, v);
            high = max(high, v);
        }
    }
    // Bevy's motion vectors are this frame's uv minus last frame's.
    let motion = textureLoad(motion_vectors, prepass_texel(pixel), 0).xy;
    let previous_uv = (vec2<f32>(pixel) + 0.5) / ao.ao_size - motion;
    if temporal.history_valid < 0.5 || any(previous_uv < vec2(0.0)) || any(previous_uv >= vec2(1.0)) {
        return output(current, texel, 1.0);
    }
    let previous = textureLoad(history, vec2<i32>(floor(previous_uv * ao.ao_size)), 0);
    let history_ao = bitcast<f32>(previous.x);
    let history_depth = bitcast<f32>(previous.y);
    let history_frames = bitcast<f32>(previous.w);
    // Where this surface point lay in last frame's view (still geometry; a moving
    // object's point moved with it, which the tolerance covers at walking speeds).
    let here = ao_view_position(pixel, texel.w);
    let world = view.world_from_view * vec4(here, 1.0);
    let expected_depth = -(temporal.previous_view_from_world * world).z;
    let same_depth = abs(history_depth - expected_depth) <= temporal.depth_tolerance * expected_depth;
    let same_normal = dot(unpack_normal(previous.z), texel.xyz) >= MIN_NORMAL_COS;
    // `history_ao == history_ao` is false for NaN, which never enters the history.
    let usable = same_depth && same_normal && history_ao == history_ao && history_frames >= 1.0;
    if !usable {
        return output(current, texel, 1.0);
    }
    let frames = min(history_frames + 1.0, temporal.max_frames);
    let clamped = clamp(history_ao, low - CLAMP_MARGIN, high + CLAMP_MARGIN);
    return output(mix(clamped, current, 1.0 / frames), texel, frames);
}
