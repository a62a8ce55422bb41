// Temporal accumulation (`TemporalAo`): this frame's raw AO blended into last frame's,
// reprojected with Bevy's motion vectors. Writes the new history (AO, frame count,
// depth and normal, packed into 64 bits) and the accumulated AO the blur reads.
#import bevy_npr_ssao::prepass::{view, is_sky}
#import bevy_npr_ssao::ao::{ao, gbuffer_texel, prepass_texel, ao_view_position}
#import bevy_npr_ssao::surface::{octahedral_encode, octahedral_decode}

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
    @location(0) history: vec2<u32>,
    @location(1) accumulated: vec4<f32>,
}

// The history in 64 bits (`HISTORY_FORMAT`, `Rg32Uint`):
// x: the AO as a 16-bit unorm (65,535 steps: a blend of 1/64 still moves it), the
//    frames averaged (7 bits, up to `TemporalAo::MAX_FRAMES` = 64), and the normal's
//    octahedral u in 9 bits;
// y: the linear depth as f32 bits, its 9 lowest mantissa bits replaced by the normal's
//    octahedral v: 14 mantissa bits kept, a relative error under 2^-14 (6e-5), below
//    the least depth tolerance (1e-4). 9 bits of an octahedral coordinate place a
//    normal within about half a degree; surfaces 25 degrees apart are told apart.
struct History {
    // Not `ao`: naga_oil would take it for the imported `ao` uniform.
    visibility: f32,
    frames: f32,
    depth: f32,
    normal: vec3<f32>,
}

const LOW_9: u32 = 511u;

fn pack_history(visibility: f32, frames: f32, depth: f32, normal: vec3<f32>) -> vec2<u32> {
    let e = vec2<u32>(round((octahedral_encode(normal) * 0.5 + 0.5) * f32(LOW_9)));
    let ao_bits = u32(round(clamp(visibility, 0.0, 1.0) * 65535.0));
    let frame_bits = min(u32(frames), 127u);
    return vec2(
        ao_bits | (frame_bits << 16u) | (e.x << 23u),
        (bitcast<u32>(depth) & ~LOW_9) | e.y,
    );
}

fn unpack_history(bits: vec2<u32>) -> History {
    let e = vec2<f32>(vec2(bits.x >> 23u, bits.y & LOW_9)) / f32(LOW_9) * 2.0 - 1.0;
    return History(
        f32(bits.x & 65535u) / 65535.0,
        f32((bits.x >> 16u) & 127u),
        bitcast<f32>(bits.y & ~LOW_9),
        octahedral_decode(e),
    );
}

fn output(value: f32, texel: vec4<f32>, frames: f32) -> Output {
    var out: Output;
    out.history = pack_history(value, frames, texel.w, texel.xyz);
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
    let previous = unpack_history(textureLoad(history, vec2<i32>(floor(previous_uv * ao.ao_size)), 0).xy);
    let history_ao = previous.visibility;
    let history_depth = previous.depth;
    let history_frames = previous.frames;
    // Where this surface point lay in last frame's view (still geometry; a moving
    // object's point moved with it, which the tolerance covers at walking speeds).
    let here = ao_view_position(pixel, texel.w);
    let world = view.world_from_view * vec4(here, 1.0);
    let expected_depth = -(temporal.previous_view_from_world * world).z;
    let same_depth = abs(history_depth - expected_depth) <= temporal.depth_tolerance * expected_depth;
    let same_normal = dot(previous.normal, texel.xyz) >= MIN_NORMAL_COS;
    let usable = same_depth && same_normal && history_frames >= 1.0;
    if !usable {
        return output(current, texel, 1.0);
    }
    let frames = min(history_frames + 1.0, temporal.max_frames);
    let clamped = clamp(history_ao, low - CLAMP_MARGIN, high + CLAMP_MARGIN);
    return output(mix(clamped, current, 1.0 / frames), texel, frames);
}
