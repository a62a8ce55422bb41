// GPU twin of lab.rs: sRGB/linear RGB <-> XYZ (D65) <-> L*a*b*, and L* quantisation that
// keeps a* and b*. Same constants, same clamps; compared pixel by pixel in the tests.
#define_import_path bevy_npr_ssao::lab

const EPSILON: f32 = 216.0 / 24389.0;
const KAPPA: f32 = 24389.0 / 27.0;

// Columns R, G, B of the IEC 61966-2-1 matrix.
const RGB_TO_XYZ: mat3x3<f32> = mat3x3<f32>(
    vec3(0.4124564, 0.2126729, 0.0193339),
    vec3(0.3575761, 0.7151522, 0.1191920),
    vec3(0.1804375, 0.0721750, 0.9503041),
);

// Derived from the same matrix, so white maps to a* = b* = 0.
fn white() -> vec3<f32> {
    return RGB_TO_XYZ * vec3(1.0);
}

// Clamped to [0, 1]; NaN becomes 0 (max/min may return either operand for NaN, so
// test it explicitly).
fn sanitize(c: vec3<f32>) -> vec3<f32> {
    let finite = c == c;
    return select(vec3(0.0), clamp(c, vec3(0.0), vec3(1.0)), finite);
}

// Cube root: `pow` may be a fast approximation (about 1e-3 relative on some drivers,
// enough to move L* across a band edge), so refine it with one Newton step.
fn cube_root(t: vec3<f32>) -> vec3<f32> {
    let x = max(t, vec3(EPSILON));
    let r = pow(x, vec3(1.0 / 3.0));
    return r - (r * r * r - x) / (3.0 * r * r);
}

fn lab_f(t: vec3<f32>) -> vec3<f32> {
    return select((KAPPA * t + 16.0) / 116.0, cube_root(t), t > vec3(EPSILON));
}

fn lab_f_inverse(f: vec3<f32>) -> vec3<f32> {
    let cube = f * f * f;
    return select((116.0 * f - 16.0) / KAPPA, cube, cube > vec3(EPSILON));
}

fn linear_to_lab(rgb: vec3<f32>) -> vec3<f32> {
    let f = lab_f((RGB_TO_XYZ * sanitize(rgb)) / white());
    return vec3(116.0 * f.y - 16.0, 500.0 * (f.x - f.y), 200.0 * (f.y - f.z));
}

fn lab_to_linear(lab: vec3<f32>) -> vec3<f32> {
    let fy = (lab.x + 16.0) / 116.0;
    var xyz = lab_f_inverse(vec3(fy + lab.y / 500.0, fy, fy - lab.z / 200.0));
    // Below L* = kappa * epsilon (8) Y is on the linear segment.
    xyz.y = select(lab.x / KAPPA, fy * fy * fy, lab.x > KAPPA * EPSILON);
    // The inverse of RGB_TO_XYZ, computed by the shader compiler from the same matrix.
    let m = RGB_TO_XYZ;
    let inverse = transpose(mat3x3<f32>(cross(m[1], m[2]), cross(m[2], m[0]), cross(m[0], m[1]))) * (1.0 / determinant(m));
    return sanitize(inverse * (xyz * white()));
}

fn quantize_lightness(lightness: f32, levels: u32) -> f32 {
    if levels == 0u {
        return lightness;
    }
    let n = f32(levels);
    let band = min(floor(clamp(lightness, 0.0, 100.0) / 100.0 * n), n - 1.0);
    return (band + 0.5) * 100.0 / n;
}

fn quantize_linear(rgb: vec3<f32>, levels: u32) -> vec3<f32> {
    let lab = linear_to_lab(rgb);
    return lab_to_linear(vec3(quantize_lightness(lab.x, levels), lab.y, lab.z));
}
