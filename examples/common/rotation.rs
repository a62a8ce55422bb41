//! Timing several headless apps against each other: one frame of each per round, in an
//! order that rotates from round to round, so that drift of the machine's speed falls
//! on all of them. Shared by `entity_lines_cost`, `frame_cost` and `plugin_cost`.

use std::time::Instant;

use bevy_npr_ssao::headless::HeadlessRenderer;

/// Wall-clock milliseconds of `rounds` frames of every app: `times[app][round]`. In
/// round `r` the apps run from index `r % apps.len()` on, so each takes every place in
/// the order in turn (two apps alternate which goes first).
pub fn time_in_rotation(apps: &mut [HeadlessRenderer], rounds: usize) -> Vec<Vec<f64>> {
    let mut times = vec![Vec::with_capacity(rounds); apps.len()];
    for round in 0..rounds {
        for k in 0..apps.len() {
            let index = (round + k) % apps.len();
            times[index].push(time_frame(&mut apps[index]));
        }
    }
    times
}

/// Wall-clock milliseconds of one frame.
fn time_frame(renderer: &mut HeadlessRenderer) -> f64 {
    let start = Instant::now();
    renderer.update().unwrap_or_else(|e| panic!("{e}"));
    start.elapsed().as_secs_f64() * 1e3
}

/// The median of `values` (sorted in place): the middle one, or the mean of the two
/// middle ones.
pub fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}
