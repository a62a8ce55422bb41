//! Curved bodies resting on a floor (the `pebbles` scene), against the ray-traced
//! reference: where a smooth body touches the floor the reference is darkest, and the
//! floor's darkening ends about a radius from the contact. Two faults a screen-space
//! estimator can have there, measured per [`AoMethod`]: a white rim along the contact
//! (AO near 1 exactly where the reference is darkest), and darkening that reaches too
//! far across the floor (counting what hides behind the body in screen space).

use bevy::prelude::*;
use bevy_npr_ssao::prelude::*;

use crate::ao_reference::BEVY_SSAO_RADIUS;
use crate::common::*;
use crate::reference::ReferenceScene;

const SIZE: UVec2 = UVec2::new(240, 180);

/// Where the reference is this dark, the contact crease of a body.
const DARKEST: f32 = 0.5;
/// An estimate this light counts as white.
const WHITE: f32 = 0.85;
/// Floor pixels below this AO count as darkened.
const DARKENED: f32 = 0.9;
/// Floor pixels above this AO in the reference count as open.
const OPEN: f32 = 0.97;

/// What one estimator does on the pebbles, against the reference.
#[derive(Debug)]
struct ContactMeasure {
    /// Compared pixels where the reference is below [`DARKEST`].
    darkest: usize,
    /// Of those, the fraction the estimate shows above [`WHITE`].
    white_fraction: f32,
    /// Mean estimate minus reference over the darkest pixels.
    darkest_bias: f32,
    /// Floor pixels below [`DARKENED`]: the estimate's over the reference's.
    reach_ratio: f32,
    /// Floor pixels the estimate darkens below [`DARKENED`] where the reference is
    /// open (above [`OPEN`]), as a fraction of the floor pixels the reference darkens:
    /// darkening that reaches farther than the reference's.
    false_reach: f32,
    /// Floor pixels the reference darkens.
    reference_darkened: usize,
}

/// Renders the pebbles with `method` (Bevy's radius, intensity 1, box blur) and
/// measures it against the reference.
fn measure(method: AoMethod, name: &str) -> ContactMeasure {
    let _gpu = gpu_lock();
    let mut pebbles = ReferenceScene::new("pebbles", SIZE);
    let ssao = Ssao {
        radius: BEVY_SSAO_RADIUS,
        intensity: 1.0,
        method,
        // Full resolution: the estimator itself is measured.
        resolution: AoResolution::Full,
        ..Ssao::high()
    };
    let ours = pebbles.render_ao(ssao, false, &format!("pebbles_{name}"));
    let ReferenceScene {
        scene,
        rays,
        reference,
        mask,
        ..
    } = &pebbles;
    assert!(reference.max_std_error() < 0.01);

    // Reference | estimate | where they differ, to look at.
    let mut strip = image::RgbImage::new(SIZE.x * 3, SIZE.y);
    for (i, (r, o)) in reference.ao.iter().zip(&ours).enumerate() {
        let (x, y) = (i as u32 % SIZE.x, i as u32 / SIZE.x);
        let grey = |v: f32| (v.clamp(0.0, 1.0) * 255.0) as u8;
        let r = if r.is_nan() { 1.0 } else { *r };
        strip.put_pixel(x, y, image::Rgb([grey(r); 3]));
        strip.put_pixel(x + SIZE.x, y, image::Rgb([grey(*o); 3]));
        // Red: the white rim; blue: darker than the reference by 0.1, green: lighter.
        let rim = mask[i] && r < DARKEST && *o > WHITE;
        let marked = match (rim, *o - r) {
            (true, _) => [255, 0, 0],
            (_, d) if d < -0.1 => [0, 0, 255],
            (_, d) if d > 0.1 => [0, 200, 0],
            _ => [grey(r); 3],
        };
        strip.put_pixel(x + 2 * SIZE.x, y, image::Rgb(marked));
    }
    strip
        .save(out_path(&format!("pebbles_{name}_vs_reference")))
        .unwrap();

    let darkest: Vec<usize> = (0..ours.len())
        .filter(|&i| mask[i] && reference.ao[i] < DARKEST)
        .collect();
    let white = darkest.iter().filter(|&&i| ours[i] > WHITE).count();
    let darkest_bias = darkest
        .iter()
        .map(|&i| ours[i] - reference.ao[i])
        .sum::<f32>()
        / darkest.len().max(1) as f32;
    // Floor pixels: the primary ray's hit lies on the floor's top (y = 0).
    let floor: Vec<usize> = (0..ours.len())
        .filter(|&i| {
            mask[i]
                && rays[i].is_some_and(|ray| {
                    scene
                        .hit(ray.origin, ray.direction, f32::INFINITY)
                        .is_some_and(|(t, _)| (ray.origin + ray.direction * t).y.abs() < 1e-3)
                })
        })
        .collect();
    let darkened = |values: &[f32]| floor.iter().filter(|&&i| values[i] < DARKENED).count();
    let reference_darkened = darkened(&reference.ao);
    let falsely_darkened = floor
        .iter()
        .filter(|&&i| ours[i] < DARKENED && reference.ao[i] > OPEN)
        .count();
    let measure = ContactMeasure {
        darkest: darkest.len(),
        white_fraction: white as f32 / darkest.len().max(1) as f32,
        darkest_bias,
        reach_ratio: darkened(&ours) as f32 / reference_darkened.max(1) as f32,
        false_reach: falsely_darkened as f32 / reference_darkened.max(1) as f32,
        reference_darkened,
    };
    println!("pebbles, {name}: {measure:?}");
    measure
}

/// Enough of each pixel class for the measure to mean something.
fn assert_measurable(m: &ContactMeasure) {
    assert!(m.darkest > 100, "{} contact pixels", m.darkest);
    assert!(
        m.reference_darkened > 300,
        "{} darkened floor pixels",
        m.reference_darkened
    );
}

/// The paper's hemisphere estimator shows both faults on this scene (measured at
/// 240x180: 7.5 % of the contact white, the floor behind the big sphere darkened where
/// the reference is open, 2.5 % of the reference's darkened floor); the horizon
/// method must not: under 4 % white (measured 3.0 %; what remains is mostly the big
/// sphere's contact hidden behind the small one, which no screen-space method sees,
/// and the thickness heuristic's share: without it 2.2 %, but thin branches then
/// shadow the floor too much) and no false reach.
#[test]
fn horizon_method_darkens_the_contact_and_no_farther_than_the_reference() {
    let hemisphere = measure(AoMethod::hemisphere(32), "hemisphere");
    let horizon = measure(AoMethod::horizon(4, 8), "horizon");
    assert_measurable(&horizon);
    assert!(
        horizon.white_fraction < 0.04,
        "{:.1} % of the contact white",
        horizon.white_fraction * 100.0
    );
    assert!(
        horizon.darkest_bias < 0.1,
        "contact bias {:+.3}",
        horizon.darkest_bias
    );
    assert!(
        (0.7..=1.3).contains(&horizon.reach_ratio),
        "floor darkened {:.2}x as far as the reference",
        horizon.reach_ratio
    );
    assert!(
        horizon.false_reach < 0.005,
        "floor darkened where the reference is open: {:.2} % of its darkened floor",
        horizon.false_reach * 100.0
    );
    // The faults the horizon method exists for, in the same run.
    assert!(horizon.white_fraction < hemisphere.white_fraction / 2.0);
    assert!(horizon.false_reach < hemisphere.false_reach / 2.0);
}

/// The horizon method against the closed form of an inner corner: a floor point at
/// distance `d` from a wall much larger than the radius (the reference's own test
/// checks the same formula by ray tracing, in `reference.rs`).
#[test]
fn horizon_method_matches_the_inner_corner_integral() {
    let size = UVec2::new(256, 192);
    let radius = 0.5;
    // A 4 m cube's front face (z = 2) is the wall; the camera looks at its foot.
    let view = View::new(Vec3::new(0.6, 2.2, 5.0), Vec3::new(0.0, 0.0, 2.2));
    let ao = render_ao(
        size,
        view,
        4.0,
        true,
        Ssao {
            radius,
            intensity: 1.0,
            bias: 0.0,
            method: AoMethod::horizon(8, 16),
            resolution: AoResolution::Full,
            ..Ssao::high()
        },
        NprDebugView::BlurredAo,
    );
    ao.save_png(out_path("corner_horizon")).unwrap();
    let mut worst: f32 = 0.0;
    for d in [0.05, 0.1, 0.2, 0.3, 0.4, 0.6] {
        let pixel = view.project(Vec3::new(0.0, 0.0, 2.0 + d), size);
        let (measured, _) = mean_variance(&window(&ao, pixel, 1));
        let expected = super::reference::corner_ao(d, radius);
        println!("corner, {d} from the wall: horizon {measured:.3}, closed form {expected:.3}");
        worst = worst.max((measured - expected).abs());
    }
    assert!(worst < 0.04, "worst difference {worst:.3}");
}
