//! The ray-traced reference AO (examples/common/ao_reference.rs) and the metrics the
//! `tradeoff` sweep compares with it (examples/common/ao_error.rs); and our SSAO's
//! error against it on the room.

use bevy::prelude::*;
use bevy_npr_ssao::{headless::HeadlessRenderer, prelude::*};

use crate::ao_error::{
    AoError, compare, compare_with_edges, depth_view_ssao, depths_from_debug_view, same_surface,
};
use crate::ao_reference::{BEVY_SSAO_RADIUS, PrimaryRay, RayScene, ReferenceAo, camera_rays};
use crate::ao_scenes;
use crate::common::*;

/// One of the AO scenes rendered for comparison with the reference: its renderer and
/// camera, the traced scene and primary rays, the reference AO at Bevy's radius, and
/// the pixels fit to compare (where the GPU's G-buffer depth saw the reference's
/// surface). Hold [`gpu_lock`] while it lives.
pub struct ReferenceScene {
    pub renderer: HeadlessRenderer,
    pub camera: Entity,
    pub scene: RayScene,
    pub rays: Vec<Option<PrimaryRay>>,
    pub reference: ReferenceAo,
    pub mask: Vec<bool>,
}

impl ReferenceScene {
    /// Spawns the scene `name` at `size`, reads its G-buffer depth back through the
    /// debug view and traces the reference.
    pub fn new(name: &str, size: UVec2) -> Self {
        Self::new_within(name, size, |_| true)
    }

    /// [`ReferenceScene::new`], tracing the reference only at the pixels whose primary
    /// ray hits a point `within` accepts (elsewhere the reference is NaN, as for sky):
    /// for tests that look at a few lines of pixels.
    pub fn new_within(name: &str, size: UVec2, within: impl Fn(Vec3) -> bool + Sync) -> Self {
        let mut renderer = renderer(size);
        renderer.app_mut().add_plugins(NprPlugin);
        let target = renderer.target();
        let world = renderer.app_mut().world_mut();
        let camera = ao_scenes::scene(name)
            .unwrap_or_else(|| panic!("no scene {name}"))
            .spawn_with_camera(world, target);
        world
            .entity_mut(camera)
            .insert((depth_view_ssao(), NprDebugView::Depth));
        let depth = renderer.render().unwrap_or_else(|e| panic!("{e}"));
        let world = renderer.app_mut().world_mut();
        let scene = RayScene::from_world(world);
        let rays = camera_rays(world, camera, size);
        let traced: Vec<Option<PrimaryRay>> = rays
            .iter()
            .map(|ray| ray.filter(|r| hit_point(&scene, r).is_some_and(&within)))
            .collect();
        let reference = ReferenceAo::compute(&scene, size, &traced, BEVY_SSAO_RADIUS);
        let mask = reference.mask(same_surface(&depths_from_debug_view(&depth.rgba)));
        Self {
            renderer,
            camera,
            scene,
            rays,
            reference,
            mask,
        }
    }

    /// Renders the blurred AO with `ssao` (the camera's `TemporalAo` as `temporal`
    /// says; with it, after its history has filled), saves it as `name`, returns it.
    pub fn render_ao(&mut self, ssao: Ssao, temporal: bool, name: &str) -> Vec<f32> {
        let mut entity = self.renderer.app_mut().world_mut().entity_mut(self.camera);
        entity.insert((ssao, NprDebugView::BlurredAo));
        if temporal {
            entity.insert(TemporalAo::default());
        } else {
            entity.remove::<TemporalAo>();
        }
        let frame = self.renderer.render().unwrap_or_else(|e| panic!("{e}"));
        frame.save_png(out_path(name)).unwrap();
        frame.values()
    }

    /// Where the primary ray of every pixel hits the scene (`None`: sky).
    pub fn hit_points(&self) -> Vec<Option<Vec3>> {
        self.rays
            .iter()
            .map(|ray| ray.and_then(|r| hit_point(&self.scene, &r)))
            .collect()
    }

    /// The error of an AO image against the reference, over the mask.
    pub fn error(&self, ao: &[f32]) -> AoError {
        compare(
            &self.reference.ao,
            ao,
            &self.mask,
            self.reference.size.x as usize,
        )
    }
}

/// Where `ray` first hits `scene`.
fn hit_point(scene: &RayScene, ray: &PrimaryRay) -> Option<Vec3> {
    scene
        .hit(ray.origin, ray.direction, f32::INFINITY)
        .map(|(t, _)| ray.origin + ray.direction * t)
}

/// The reference AO of a point on a floor at distance `d` from a perpendicular wall
/// (a 90-degree inner corner), for radius `radius`. Cosine-weighted directions are
/// uniform on the unit disk under the hemisphere; a ray with horizontal component
/// `x` towards the wall reaches it within the radius when `x > d / radius = a`, so the
/// occluded fraction is the area of the disk's segment beyond `a` over pi:
/// `(acos a - a sqrt(1 - a^2)) / pi` (1/2 at the corner itself).
pub fn corner_ao(d: f32, radius: f32) -> f32 {
    let a = (d / radius).clamp(0.0, 1.0);
    1.0 - (a.acos() - a * (1.0 - a * a).sqrt()) / std::f32::consts::PI
}

/// A quad from four corners, as two triangles.
fn quad(a: Vec3, b: Vec3, c: Vec3, d: Vec3) -> [[Vec3; 3]; 2] {
    [[a, b, c], [a, c, d]]
}

/// Rays straight down onto the floor at the given points.
fn rays_down(points: &[Vec3]) -> Vec<Option<PrimaryRay>> {
    points
        .iter()
        .map(|p| {
            Some(PrimaryRay {
                origin: *p + Vec3::Y * 3.0,
                direction: Vec3::NEG_Y,
                forward: Vec3::NEG_Y,
            })
        })
        .collect()
}

#[test]
fn reference_is_open_on_a_flat_plane() {
    let s = 50.0;
    let scene = RayScene::from_triangles(quad(
        Vec3::new(-s, 0.0, -s),
        Vec3::new(-s, 0.0, s),
        Vec3::new(s, 0.0, s),
        Vec3::new(s, 0.0, -s),
    ));
    // A grid of primary rays from a camera above, some at grazing angles.
    let eye = Vec3::new(0.0, 1.0, 0.0);
    let rays: Vec<Option<PrimaryRay>> = (0..32 * 32)
        .map(|i| {
            let target = Vec3::new((i % 32) as f32 - 15.5, 0.0, (i / 32) as f32 - 15.5) * 1.5;
            Some(PrimaryRay {
                origin: eye,
                direction: (target - eye).normalize(),
                forward: Vec3::NEG_Y,
            })
        })
        .collect();
    for radius in [0.01, 1.0, 10.0] {
        let reference = ReferenceAo::compute(&scene, UVec2::new(32, 32), &rays, radius);
        for ao in &reference.ao {
            assert!(
                (ao - 1.0).abs() <= 0.01,
                "open plane AO {ao} at radius {radius}"
            );
        }
        assert!(reference.max_std_error() < 0.01);
    }
}

#[test]
fn reference_matches_the_analytic_inner_corner() {
    // Floor y = 0 for x >= 0, wall x = 0, both far larger than the radius.
    let s = 20.0;
    let mut triangles = Vec::new();
    triangles.extend(quad(
        Vec3::new(0.0, 0.0, -s),
        Vec3::new(0.0, 0.0, s),
        Vec3::new(s, 0.0, s),
        Vec3::new(s, 0.0, -s),
    ));
    triangles.extend(quad(
        Vec3::new(0.0, 0.0, -s),
        Vec3::new(0.0, s, -s),
        Vec3::new(0.0, s, s),
        Vec3::new(0.0, 0.0, s),
    ));
    let scene = RayScene::from_triangles(triangles);
    let radius = 0.8;
    let distances: Vec<f32> = (0..40).map(|i| 0.005 + i as f32 * 0.025).collect();
    let points: Vec<Vec3> = distances.iter().map(|d| Vec3::new(*d, 0.0, 0.0)).collect();
    let reference = ReferenceAo::compute(
        &scene,
        UVec2::new(points.len() as u32, 1),
        &rays_down(&points),
        radius,
    );
    let mut worst: f32 = 0.0;
    for (d, ao) in distances.iter().zip(&reference.ao) {
        let expected = corner_ao(*d, radius);
        worst = worst.max((ao - expected).abs());
        assert!(
            (ao - expected).abs() <= 0.02,
            "{d} from the wall: reference {ao}, analytic {expected}"
        );
    }
    println!(
        "inner corner: worst difference {worst:.4}, max standard error {:.4}",
        reference.max_std_error()
    );
    assert!(reference.max_std_error() < 0.01);
    // Near the corner line, half the cosine-weighted hemisphere is wall.
    assert!((reference.ao[0] - 0.5).abs() < 0.03);
}

#[test]
fn comparison_of_an_image_with_itself_and_a_darker_copy() {
    // A smooth synthetic AO image with a masked-out band.
    let (w, h) = (64usize, 48usize);
    let reference: Vec<f32> = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32, (i / w) as f32);
            0.6 + 0.3 * (x * 0.2).sin() * (y * 0.15).cos()
        })
        .collect();
    let mask: Vec<bool> = (0..w * h).map(|i| i % w < 50).collect();
    let same = compare(&reference, &reference, &mask, w);
    assert_eq!(same.rmse, 0.0);
    assert_eq!(same.bias, 0.0);
    assert!((same.ssim - 1.0).abs() < 1e-6, "SSIM {}", same.ssim);
    assert_eq!(same.pixels, 50 * h);

    let darker: Vec<f32> = reference.iter().map(|a| a - 0.1).collect();
    let error = compare(&reference, &darker, &mask, w);
    assert!((error.bias + 0.1).abs() < 1e-5, "bias {}", error.bias);
    assert!((error.rmse - 0.1).abs() < 1e-5, "rmse {}", error.rmse);
    assert!(error.ssim < 1.0 && error.ssim > 0.5, "SSIM {}", error.ssim);
}

/// The edge band is the pixels within its radius of a depth discontinuity, and the
/// edge RMSE is the RMSE over the compared pixels in it: a floor at depth 4 m with a
/// nearer box (2 m) in columns 20..40, and an estimate 0.2 off only in columns 18..22.
#[test]
fn edge_band_lies_along_depth_steps_and_its_rmse_sees_only_them() {
    let (w, h) = (64usize, 16usize);
    let depth: Vec<f32> = (0..w * h)
        .map(|i| {
            if (20..40).contains(&(i % w)) {
                2.0
            } else {
                4.0
            }
        })
        .collect();
    let reference = ReferenceAo {
        size: UVec2::new(w as u32, h as u32),
        ao: vec![0.8; w * h],
        std_error: vec![0.0; w * h],
        depth,
        rays: 0,
    };
    let band = reference.edge_band(3);
    // The steps are at columns 19|20 and 39|40: the pixels on either side are not
    // smooth, and the band reaches 3 columns beyond them.
    let banded: Vec<usize> = (0..w).filter(|&x| band[x]).collect();
    assert_eq!(
        banded,
        [(16..24).collect::<Vec<_>>(), (36..44).collect()].concat()
    );
    assert!((0..h).all(|y| (0..w).all(|x| band[y * w + x] == band[x])));

    let mask: Vec<bool> = (0..w * h).map(|_| true).collect();
    let estimate: Vec<f32> = (0..w * h)
        .map(|i| {
            if (18..22).contains(&(i % w)) {
                0.6
            } else {
                0.8
            }
        })
        .collect();
    let error = compare_with_edges(&reference.ao, &estimate, &mask, &band, w);
    // 4 of the band's 16 columns are 0.2 off; 4 of all 64.
    assert!(
        (error.edge_rmse - 0.2 * 0.5).abs() < 1e-5,
        "edge {}",
        error.edge_rmse
    );
    assert!(
        (error.rmse - 0.2 * 0.25).abs() < 1e-5,
        "whole {}",
        error.rmse
    );
    let plain = compare(&reference.ao, &estimate, &mask, w);
    assert!(plain.edge_rmse.is_nan());
}

/// The bound on our SSAO's error on the room at `Ssao::high()` (intensity 1, Bevy's
/// radius, 320x240): `cargo run --example tradeoff` measured RMSE 0.0702 for the
/// horizon method 4x4 at half resolution with the box blur (docs/tradeoff.csv); the
/// bound leaves a margin of 0.0148 (21 %) for other adapters' rounding, not tuned to
/// the measurement's last digit. (The hemisphere's 32 samples at full resolution, the
/// old `high()`, measured 0.0944; before its kernel change 0.1354.)
const ROOM_HIGH_RMSE_BOUND: f32 = 0.085;

#[test]
fn our_ssao_error_on_the_room_at_high_is_bounded() {
    let size = UVec2::new(320, 240);
    let _gpu = gpu_lock();
    let mut room = ReferenceScene::new("room", size);
    let ao = room.render_ao(
        Ssao {
            radius: BEVY_SSAO_RADIUS,
            intensity: 1.0,
            ..Ssao::high()
        },
        false,
        "reference_room_high",
    );
    let error = room.error(&ao);
    let (scene, reference) = (&room.scene, &room.reference);
    println!(
        "room, Ssao::high(): {error:?}; reference: {} triangles, {} rays, max standard error {:.4}",
        scene.len(),
        reference.rays,
        reference.max_std_error()
    );
    assert!(
        error.pixels as u32 > size.x * size.y / 2,
        "{} pixels compared",
        error.pixels
    );
    assert!(reference.max_std_error() < 0.01);
    assert!(
        error.rmse < ROOM_HIGH_RMSE_BOUND,
        "RMSE {} above the bound {ROOM_HIGH_RMSE_BOUND}",
        error.rmse
    );
}
