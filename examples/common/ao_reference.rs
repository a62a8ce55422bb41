//! Ground-truth ambient occlusion on the CPU, ray-traced; `ao_error.rs` compares an AO
//! buffer with it.
//!
//! For every pixel the primary ray is cast through the pixel's centre (the same ray
//! the GPU rasterises); from the surface it hits, cosine-weighted rays are cast over
//! the hemisphere of the geometric normal, each bounded to the AO radius. The
//! reference AO is the unoccluded fraction of them:
//!
//! `AO(p) = (1/pi) * integral over the hemisphere of V_R(p, w) cos(w, n) dw`,
//!
//! with `V_R = 0` when the ray hits geometry within the radius `R`. Rays are cast until
//! the binomial standard error `sqrt(AO (1 - AO) / (N - 1))` is below
//! [`TARGET_STD_ERROR`] (and at least [`MIN_RAYS`]), up to [`MAX_RAYS`].
//!
//! What the screen-space estimators measure is related but not the same:
//! `bevy_npr_ssao`'s SSAO counts the fraction of points *in the half ball* of radius
//! `R` (denser near its centre) that lie in front of the depth buffer, so it weights
//! occluders by volume, not by cosine-weighted solid angle; Bevy's visibility-bitmask
//! AO integrates cosine-weighted horizon slices with a falloff. All three are 1 on an
//! open plane and fall in creases; the comparison (with `intensity = 1`, no artistic
//! exponent) measures how far each estimator is from this one integral, systematic
//! differences included.

use std::time::Duration;

use bevy::{math::Vec3, prelude::*};
use obvhs::{
    BvhBuildParams,
    cwbvh::{CwBvh, builder::build_cwbvh_from_tris},
    ray::{Ray, RayHit},
    triangle::Triangle,
};
use obvhs_glam::Vec3A;
use rayon::prelude::*;

/// Bevy's SSAO works at a fixed radius: `effect_radius = 0.5 * 1.457` world units in
/// its shader (fading out from 0.385 of it).
pub const BEVY_SSAO_RADIUS: f32 = 0.5 * 1.457;

/// Fewest hemisphere rays per pixel.
pub const MIN_RAYS: u32 = 256;
/// Most hemisphere rays per pixel.
pub const MAX_RAYS: u32 = 8192;
/// Rays are added until a pixel's standard error is below this.
pub const TARGET_STD_ERROR: f32 = 0.0075;

/// World-space triangles with a BVH over them.
pub struct RayScene {
    triangles: Vec<Triangle>,
    bvh: CwBvh,
}

fn to_a(v: Vec3) -> Vec3A {
    Vec3A::new(v.x, v.y, v.z)
}

fn from_a(v: Vec3A) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

impl RayScene {
    /// A scene from triangles given as corner triples, in world space.
    pub fn from_triangles(triangles: impl IntoIterator<Item = [Vec3; 3]>) -> Self {
        let triangles: Vec<Triangle> = triangles
            .into_iter()
            .map(|[a, b, c]| Triangle {
                v0: to_a(a),
                v1: to_a(b),
                v2: to_a(c),
            })
            .collect();
        let bvh = build_cwbvh_from_tris(
            &triangles,
            BvhBuildParams::medium_build(),
            &mut Duration::default(),
        );
        Self { triangles, bvh }
    }

    /// Every triangle-list mesh drawn in `world` (`Mesh3d` with a `GlobalTransform`),
    /// in world space. Run a frame first so transforms are propagated.
    pub fn from_world(world: &mut World) -> Self {
        let mut query = world.query::<(&Mesh3d, &GlobalTransform, Option<&Visibility>)>();
        let meshes = world.resource::<Assets<Mesh>>();
        let mut corners = Vec::new();
        for (mesh, transform, visibility) in query.iter(world) {
            if visibility == Some(&Visibility::Hidden) {
                continue;
            }
            let Some(mesh) = meshes.get(&mesh.0) else {
                continue;
            };
            if mesh.primitive_topology() != bevy::mesh::PrimitiveTopology::TriangleList {
                continue;
            }
            // Meshes kept only in the render world cannot be traced: every mesh of a
            // measured scene must keep `RenderAssetUsages::MAIN_WORLD`.
            let Some(positions) = mesh
                .try_attribute(Mesh::ATTRIBUTE_POSITION)
                .unwrap_or_else(|e| panic!("a mesh of the scene cannot be read back: {e}"))
                .as_float3()
            else {
                continue;
            };
            let world_positions: Vec<Vec3> = positions
                .iter()
                .map(|p| transform.transform_point(Vec3::from_array(*p)))
                .collect();
            let indices: Vec<usize> = match mesh.indices() {
                Some(indices) => indices.iter().collect(),
                None => (0..world_positions.len()).collect(),
            };
            corners.extend(indices.chunks_exact(3).map(|t| {
                [
                    world_positions[t[0]],
                    world_positions[t[1]],
                    world_positions[t[2]],
                ]
            }));
        }
        Self::from_triangles(corners)
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    /// Nearest hit along the ray within `(0, max)`: distance and geometric normal.
    pub fn hit(&self, origin: Vec3, direction: Vec3, max: f32) -> Option<(f32, Vec3)> {
        let ray = Ray::new(to_a(origin), to_a(direction), 0.0, max);
        let mut hit = RayHit::none();
        let found = self.bvh.ray_traverse(ray, &mut hit, |ray, id| {
            self.triangles[self.bvh.primitive_indices[id] as usize].intersect(ray)
        });
        found.then(|| {
            let triangle =
                &self.triangles[self.bvh.primitive_indices[hit.primitive_id as usize] as usize];
            (hit.t, from_a(triangle.compute_normal()))
        })
    }
}

/// A primary ray: where it starts, where it goes, and the camera's forward axis (to
/// turn the hit distance into view depth, as the G-buffer stores it).
#[derive(Clone, Copy, Debug)]
pub struct PrimaryRay {
    /// Start of the ray.
    pub origin: Vec3,
    /// Unit direction.
    pub direction: Vec3,
    /// The camera's unit forward axis.
    pub forward: Vec3,
}

/// The primary ray through the centre of every pixel of a `size` image seen by the
/// camera entity `camera` of `world` (from `Camera::viewport_to_world`, the camera's own
/// projection). Run a frame first so its projection and transform are up to date.
pub fn camera_rays(world: &mut World, camera: Entity, size: UVec2) -> Vec<Option<PrimaryRay>> {
    let (camera, transform) = world
        .query::<(&Camera, &GlobalTransform)>()
        .get(world, camera)
        .expect("a camera entity");
    let forward = transform.forward().as_vec3();
    (0..size.x * size.y)
        .map(|i| {
            let pixel = Vec2::new((i % size.x) as f32 + 0.5, (i / size.x) as f32 + 0.5);
            camera
                .viewport_to_world(transform, pixel)
                .ok()
                .map(|ray| PrimaryRay {
                    origin: ray.origin,
                    direction: ray.direction.as_vec3(),
                    forward,
                })
        })
        .collect()
}

/// The reference AO of an image.
#[derive(Clone, Debug)]
pub struct ReferenceAo {
    /// Image size.
    pub size: UVec2,
    /// AO per pixel, row-major; NaN where the primary ray hits nothing (sky).
    pub ao: Vec<f32>,
    /// Standard error of each pixel's AO (0 for sky).
    pub std_error: Vec<f32>,
    /// View depth of the primary hit (infinite for sky).
    pub depth: Vec<f32>,
    /// Hemisphere rays cast in all.
    pub rays: u64,
}

/// Small deterministic generator (PCG-style hash), so the reference is reproducible.
fn random(state: &mut u64) -> f32 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let x = ((*state >> 18) ^ *state) >> 27;
    let rot = (*state >> 59) as u32;
    ((x as u32).rotate_right(rot) >> 8) as f32 / (1u32 << 24) as f32
}

/// Unoccluded fraction of cosine-weighted rays from `point` (normal `normal`) within
/// `radius`, and its standard error and ray count.
fn hemisphere_visibility(
    scene: &RayScene,
    point: Vec3,
    normal: Vec3,
    radius: f32,
    seed: u64,
) -> (f32, f32, u32) {
    let (tangent, bitangent) = normal.any_orthonormal_pair();
    let mut state = seed.wrapping_mul(0x9E3779B97F4A7C15) ^ 0xD1B54A32D192ED03;
    let (mut open, mut cast) = (0u32, 0u32);
    loop {
        for _ in 0..64 {
            let (u1, u2) = (random(&mut state), random(&mut state));
            let r = u1.sqrt();
            let phi = std::f32::consts::TAU * u2;
            let direction = (tangent * (r * phi.cos())
                + bitangent * (r * phi.sin())
                + normal * (1.0 - u1).max(0.0).sqrt())
            .normalize();
            if scene.hit(point, direction, radius).is_none() {
                open += 1;
            }
            cast += 1;
        }
        let ao = open as f32 / cast as f32;
        let std_error = (ao * (1.0 - ao) / (cast - 1) as f32).sqrt();
        if cast >= MAX_RAYS || (cast >= MIN_RAYS && std_error < TARGET_STD_ERROR) {
            return (ao, std_error, cast);
        }
    }
}

impl ReferenceAo {
    /// Casts the reference for every primary ray (row-major, `size.x * size.y` of
    /// them; `None` = sky), with AO radius `radius`, in parallel.
    pub fn compute(
        scene: &RayScene,
        size: UVec2,
        rays: &[Option<PrimaryRay>],
        radius: f32,
    ) -> Self {
        assert_eq!(rays.len(), (size.x * size.y) as usize);
        let results: Vec<(f32, f32, f32, u32)> = rays
            .par_iter()
            .enumerate()
            .map(|(i, primary)| {
                let hit = primary.and_then(|ray| {
                    scene
                        .hit(ray.origin, ray.direction, f32::INFINITY)
                        .map(|(t, normal)| (ray, t, normal))
                });
                let Some((ray, t, normal)) = hit else {
                    return (f32::NAN, 0.0, f32::INFINITY, 0);
                };
                let normal = if normal.dot(ray.direction) > 0.0 {
                    -normal
                } else {
                    normal
                };
                let point = ray.origin + ray.direction * t;
                // Off the surface by a little relative to distance and radius, so the
                // rays do not hit the triangle they start on.
                let point = point + normal * (1e-5 * t + 1e-4 * radius);
                let (ao, std_error, cast) =
                    hemisphere_visibility(scene, point, normal, radius, i as u64);
                (ao, std_error, t * ray.direction.dot(ray.forward), cast)
            })
            .collect();
        Self {
            size,
            ao: results.iter().map(|r| r.0).collect(),
            std_error: results.iter().map(|r| r.1).collect(),
            depth: results.iter().map(|r| r.2).collect(),
            rays: results.iter().map(|r| r.3 as u64).sum(),
        }
    }

    /// Largest standard error over the image.
    pub fn max_std_error(&self) -> f32 {
        self.std_error.iter().copied().fold(0.0, f32::max)
    }

    /// Pixels fit for comparison: the primary ray hits a surface, the surface is not on
    /// a depth discontinuity (relative second difference of depth below 2% towards each
    /// neighbour: there screen-space AO mixes two surfaces), and `same_surface(pixel,
    /// reference_depth)` says the GPU saw the same surface there (compare its depth).
    pub fn mask(&self, same_surface: impl Fn(usize, f32) -> bool) -> Vec<bool> {
        let w = self.size.x as i32;
        (0..self.depth.len() as i32)
            .map(|i| {
                let d = self.depth[i as usize];
                d.is_finite() && self.smooth_at(i % w, i / w) && same_surface(i as usize, d)
            })
            .collect()
    }

    /// Whether the surface at pixel `(x, y)` is smooth in depth: its two neighbours
    /// along each axis have depths on a line through it within 2 % of its depth (a
    /// silhouette, a contact or a crease fails; so does a pixel beside the sky).
    fn smooth_at(&self, x: i32, y: i32) -> bool {
        let (w, h) = (self.size.x as i32, self.size.y as i32);
        let depth =
            |x: i32, y: i32| self.depth[(y.clamp(0, h - 1) * w + x.clamp(0, w - 1)) as usize];
        let d = depth(x, y);
        [(1, 0), (0, 1)].iter().all(|&(dx, dy)| {
            let (a, b) = (depth(x - dx, y - dy), depth(x + dx, y + dy));
            a.is_finite() && b.is_finite() && (a + b - 2.0 * d).abs() < 0.02 * d
        })
    }

    /// The pixels within `radius` pixels (along both axes) of a depth discontinuity:
    /// a surface pixel that is not [smooth](Self::smooth_at), where silhouettes,
    /// contacts and creases are, and the AO's artifacts with them.
    pub fn edge_band(&self, radius: i32) -> Vec<bool> {
        let (w, h) = (self.size.x as i32, self.size.y as i32);
        let edge: Vec<bool> = (0..w * h)
            .map(|i| self.depth[i as usize].is_finite() && !self.smooth_at(i % w, i / w))
            .collect();
        (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                (y - radius..=y + radius).any(|qy| {
                    (x - radius..=x + radius).any(|qx| {
                        (0..w).contains(&qx) && (0..h).contains(&qy) && edge[(qy * w + qx) as usize]
                    })
                })
            })
            .collect()
    }
}
