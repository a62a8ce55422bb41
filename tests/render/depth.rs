//! The GPU's depth linearisation (`prepass.wgsl`) against its CPU twin
//! (`prepass::linear_depth`) and the analytic distance: a floor seen at an angle covers
//! every distance from the camera's foot to the horizon, and the sky above it. The
//! G-buffer's raw floats are read back through the debug view on a float target.

use bevy::{
    camera::{RenderTarget, ScalingMode},
    prelude::*,
    render::view::Msaa,
};
use bevy_npr_ssao::{
    prelude::*,
    prepass::{SKY_DEPTH, linear_depth, view_position},
};

use crate::common::*;

const SIZE: UVec2 = UVec2::new(64, 48);

/// The projection Bevy builds for `projection` on a `SIZE` target.
fn clip_from_view(projection: &Projection) -> Mat4 {
    let mut projection = projection.clone();
    projection.update(SIZE.x as f32, SIZE.y as f32);
    projection.get_clip_from_view()
}

/// What the centre of a pixel should see.
enum Expected {
    /// The floor, at this linear depth: (analytic distance, CPU twin of the device
    /// depth the projection gives the hit point).
    Floor(f32, f32),
    /// Nothing: the ray misses the floor by a margin.
    Sky,
    /// Within a margin of the floor's edge, where coverage is ambiguous.
    Edge,
}

/// What each pixel of a camera at `camera` sees of the floor `y = 0`, `floor_size`
/// wide, centred on the origin.
fn expected_depths(camera: Transform, projection: &Projection, floor_size: f32) -> Vec<Expected> {
    let p = clip_from_view(projection);
    let world_from_view = camera.to_matrix();
    let view_from_world = world_from_view.inverse();
    let half = floor_size * 0.5;
    let margin = floor_size * 0.02;
    let mut out = Vec::new();
    for y in 0..SIZE.y {
        for x in 0..SIZE.x {
            let ndc = Vec2::new(
                (x as f32 + 0.5) / SIZE.x as f32 * 2.0 - 1.0,
                1.0 - (y as f32 + 0.5) / SIZE.y as f32 * 2.0,
            );
            // Two points of the pixel's ray, at linear depths 0 and 1 (perspective rays
            // all start at the eye, orthographic ones on the near plane).
            let start = world_from_view.transform_point3(view_position(ndc, 0.0, p));
            let direction = world_from_view.transform_point3(view_position(ndc, 1.0, p)) - start;
            let t = -start.y / direction.y;
            if t.is_nan() || t <= 0.0 {
                out.push(Expected::Sky);
                continue;
            }
            let hit = start + direction * t;
            let outside = hit.x.abs().max(hit.z.abs()) - half;
            if outside > margin {
                out.push(Expected::Sky);
            } else if outside > -margin {
                out.push(Expected::Edge);
            } else {
                let hit = view_from_world.transform_point3(hit);
                let clip = p * hit.extend(1.0);
                out.push(Expected::Floor(-hit.z, linear_depth(clip.z / clip.w, p)));
            }
        }
    }
    out
}

/// What the debug view `view` shows of the G-buffer, read back as raw floats, for
/// one `mesh` (plain material) seen by a full-resolution, MSAA-off camera.
fn gbuffer_floats(
    mesh: Mesh,
    camera: Transform,
    projection: Projection,
    view: NprDebugView,
) -> Vec<Vec4> {
    let _gpu = gpu_lock();
    let mut renderer = renderer(SIZE).with_float_target();
    renderer.app_mut().add_plugins(NprPlugin);
    let target = renderer.target();
    let world = renderer.app_mut().world_mut();
    let mesh = world.resource_mut::<Assets<Mesh>>().add(mesh);
    let material = world
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial::default());
    world.spawn((Mesh3d(mesh), MeshMaterial3d(material)));
    world.spawn((
        Camera3d::default(),
        RenderTarget::Image(target.into()),
        camera,
        projection,
        // Full resolution: one G-buffer texel per pixel.
        Ssao {
            resolution: AoResolution::Full,
            ..default()
        },
        view,
        // With MSAA the G-buffer holds sample 0, a fraction of a pixel off its centre.
        Msaa::Off,
    ));
    let frame = renderer
        .render()
        .unwrap_or_else(|e| panic!("headless render failed: {e}"));
    frame.floats.expect("a float target reads back floats")
}

/// The G-buffer's linear depth of every pixel, read back as floats.
fn gpu_depths(camera: Transform, projection: Projection, floor_size: f32) -> Vec<f32> {
    let floor = Mesh::from(Plane3d::default().mesh().size(floor_size, floor_size));
    gbuffer_floats(floor, camera, projection, NprDebugView::Depth)
        .iter()
        .map(|p| p.x)
        .collect()
}

fn check(name: &str, camera: Transform, projection: Projection, floor_size: f32) {
    let expected = expected_depths(camera, &projection, floor_size);
    let gpu = gpu_depths(camera, projection, floor_size);
    let (mut floor, mut sky, mut worst) = (0, 0, 0.0f32);
    let (mut nearest, mut farthest) = (f32::INFINITY, 0.0f32);
    let twin_at = |i: usize| match expected.get(i) {
        Some(Expected::Floor(_, twin)) => Some(*twin),
        _ => None,
    };
    for (i, (expected, gpu)) in expected.iter().zip(&gpu).enumerate() {
        let (x, y) = (i as u32 % SIZE.x, i as u32 / SIZE.x);
        assert!(!gpu.is_nan(), "{name}: NaN depth at ({x}, {y})");
        match *expected {
            Expected::Floor(analytic, twin) => {
                // Rasterisers snap vertices to a fraction of a pixel (1/256 on
                // llvmpipe); near the horizon one pixel spans a large part of the
                // distance, so allow 0.5 % of the depth change to the next row.
                let row = SIZE.x as usize;
                let step = [i.checked_sub(row), Some(i + row)]
                    .into_iter()
                    .flatten()
                    .filter_map(twin_at)
                    .map(|other| (other - twin).abs())
                    .fold(0.0, f32::max);
                let error = (gpu - twin).abs() / (1e-5 * twin + 0.005 * step);
                assert!(
                    error <= 1.0,
                    "{name}: ({x}, {y}) GPU {gpu} vs CPU twin {twin} (analytic {analytic}, \
                     next row {step} away)"
                );
                assert!(
                    (twin - analytic).abs() <= 1e-3 * analytic,
                    "{name}: twin {twin} vs analytic {analytic}"
                );
                worst = worst.max(error);
                nearest = nearest.min(analytic);
                farthest = farthest.max(analytic);
                floor += 1;
            }
            Expected::Sky => {
                assert_eq!(*gpu, SKY_DEPTH, "{name}: sky at ({x}, {y}) reads {gpu}");
                sky += 1;
            }
            Expected::Edge => {}
        }
    }
    println!(
        "{name}: {floor} floor pixels ({nearest:.4e}..{farthest:.4e}), {sky} sky, \
         worst GPU-vs-CPU error {worst:.3} of the tolerance"
    );
    assert!(
        floor > (SIZE.x * SIZE.y / 4) as usize,
        "{name}: too little floor"
    );
    assert!(sky > (SIZE.x * 4) as usize, "{name}: too little sky");
}

fn perspective(near: f32) -> Projection {
    Projection::Perspective(PerspectiveProjection { near, ..default() })
}

/// A camera at `height` looking at the floor `distance` ahead: the horizon crosses the
/// image, so floor and sky both show.
fn looking_at_floor(height: f32, distance: f32) -> Transform {
    Transform::from_xyz(0.0, height, 0.0).looking_at(Vec3::new(0.0, 0.0, -distance), Vec3::Y)
}

#[test]
fn gpu_depth_matches_the_cpu_twin_at_near_plane_extremes() {
    for near in [1e-4f32, 0.1, 10.0] {
        // The camera stands high enough that the nearest floor is past the near plane.
        let height = (near * 20.0).max(1.0);
        check(
            &format!("near {near}"),
            looking_at_floor(height, height * 4.0),
            perspective(near),
            height * 400.0,
        );
    }
}

#[test]
fn gpu_depth_matches_the_cpu_twin_at_centimetre_and_kilometre_scale() {
    check(
        "centimetres",
        looking_at_floor(0.02, 0.08),
        perspective(1e-3),
        8.0,
    );
    check(
        "kilometres",
        looking_at_floor(1000.0, 4000.0),
        perspective(0.1),
        4.0e5,
    );
}

#[test]
fn gpu_depth_matches_the_cpu_twin_orthographic() {
    let projection = Projection::Orthographic(OrthographicProjection {
        scaling_mode: ScalingMode::FixedVertical {
            viewport_height: 20.0,
        },
        near: 0.0,
        far: 1000.0,
        ..OrthographicProjection::default_3d()
    });
    // Looking almost level: the upper rays meet the plane beyond the floor's edge.
    check(
        "orthographic",
        Transform::from_xyz(0.0, 10.0, 30.0).looking_at(Vec3::new(0.0, 6.0, 0.0), Vec3::Y),
        projection,
        100.0,
    );
}

/// The G-buffer's normals (octahedral, two 16-bit numbers) against the sphere's
/// analytic normals, on a sphere seen from behind and to the side, so that normals of
/// both halves of the octahedron (world z < 0 folds over the diagonals, z > 0 does not)
/// are on screen.
#[test]
fn gbuffer_normals_match_the_analytic_sphere() {
    const RADIUS: f32 = 1.0;
    let camera = Transform::from_xyz(-3.0, 1.2, -0.9).looking_at(Vec3::ZERO, Vec3::Y);
    let projection = perspective(0.1);
    let sphere = Sphere::new(RADIUS)
        .mesh()
        .ico(40)
        .expect("ico(40) is valid");
    let floats = gbuffer_floats(sphere, camera, projection.clone(), NprDebugView::Normals);

    let p = clip_from_view(&projection);
    let world_from_view = camera.to_matrix();
    let (mut worst, mut compared, mut folded, mut unfolded) = (0.0f32, 0, 0, 0);
    for y in 0..SIZE.y {
        for x in 0..SIZE.x {
            let ndc = Vec2::new(
                (x as f32 + 0.5) / SIZE.x as f32 * 2.0 - 1.0,
                1.0 - (y as f32 + 0.5) / SIZE.y as f32 * 2.0,
            );
            let start = world_from_view.transform_point3(view_position(ndc, 0.0, p));
            let direction =
                (world_from_view.transform_point3(view_position(ndc, 1.0, p)) - start).normalize();
            // Ray-sphere hit; skip pixels within a few percent of the outline, where
            // the mesh's facets and the analytic sphere cover different pixels.
            let b = start.dot(direction);
            let discriminant = b * b - (start.length_squared() - RADIUS * RADIUS);
            if discriminant < 0.1 * RADIUS * RADIUS {
                continue;
            }
            let hit = start + direction * (-b - discriminant.sqrt());
            let expected = hit / RADIUS;
            let gpu = floats[(y * SIZE.x + x) as usize].truncate();
            worst = worst.max(gpu.distance(expected));
            compared += 1;
            folded += usize::from(expected.z < -0.2);
            unfolded += usize::from(expected.z > 0.1);
        }
    }
    println!(
        "normals: {compared} pixels, {folded} with z < -0.2, {unfolded} with z > 0.1, worst distance {worst:.5}"
    );
    assert!(
        compared > 400 && folded > 100 && unfolded > 100,
        "too little sphere: {compared}, {folded}, {unfolded}"
    );
    // Bevy's prepass stores normals in 10 bits a component (about 0.002) and the mesh
    // is facetted; the packing must add nothing visible on top.
    assert!(worst < 0.01, "G-buffer normals off by {worst}");
}
