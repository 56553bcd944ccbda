//! Driving the model along a trajectory: the track each axle sees when the vehicle runs over
//! a level profile at a varying speed.
//!
//! Axle 1 is at route position `x(t)` and axle 2 a wheelbase `2 a_b` behind it, so the inputs
//! are `eta1(t) = eta(x(t))` and `eta2(t) = eta(x(t) - 2 a_b)`; the model itself is linear and
//! time-invariant, only its input moves with the speed. Both the fixtures (the route under a
//! speed schedule) and the deterministic route (a measured or estimated profile under the
//! recording's GPS chainage) build their inputs here, at the internal integration rate, and
//! hand them to [`super::exact::simulate_series`].

use rayon::prelude::*;

/// Samples per parallel work item when evaluating the track at the internal rate.
const CHUNK: usize = 1 << 16;

/// The track under the two axles, m, at `t_i = t0_s + i / rate_hz`, `i = 0..n`:
/// `(level_m(position_m(t_i)), level_m(position_m(t_i) - wheelbase_m))`. Evaluated in parallel
/// chunks; the result does not depend on the thread count.
pub fn axle_inputs(
    position_m: &(dyn Fn(f64) -> f64 + Sync),
    level_m: &(dyn Fn(f64) -> f64 + Sync),
    wheelbase_m: f64,
    t0_s: f64,
    rate_hz: f64,
    n: usize,
) -> (Vec<f64>, Vec<f64>) {
    let mut eta1 = vec![0.0; n];
    let mut eta2 = vec![0.0; n];
    eta1.par_chunks_mut(CHUNK)
        .zip(eta2.par_chunks_mut(CHUNK))
        .enumerate()
        .for_each(|(c, (e1, e2))| {
            let i0 = c * CHUNK;
            for (k, (a, b)) in e1.iter_mut().zip(e2.iter_mut()).enumerate() {
                let x = position_m(t0_s + (i0 + k) as f64 / rate_hz);
                *a = level_m(x);
                *b = level_m(x - wheelbase_m);
            }
        });
    (eta1, eta2)
}

/// [`axle_inputs`] for positions already known: the track under axle 1 at each of `x_m` and
/// under axle 2 a wheelbase behind, m.
pub fn axle_inputs_at(
    x_m: &[f64],
    level_m: &(dyn Fn(f64) -> f64 + Sync),
    wheelbase_m: f64,
) -> (Vec<f64>, Vec<f64>) {
    // At a rate of 1 Hz from t = 0 the time of sample i is i itself.
    axle_inputs(
        &|i| x_m[i as usize],
        level_m,
        wheelbase_m,
        0.0,
        1.0,
        x_m.len(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axle_two_sees_the_track_a_wheelbase_later() {
        let pos = |t: f64| 30.0 * t;
        let level = |x: f64| (0.1 * x).sin();
        let (e1, e2) = axle_inputs(&pos, &level, 2.5, 1.0, 100.0, 300_000);
        assert_eq!(e1.len(), 300_000);
        for i in [0usize, 7, 70_000, 299_999] {
            let x = 30.0 * (1.0 + i as f64 / 100.0);
            assert_eq!(e1[i], (0.1 * x).sin());
            assert_eq!(e2[i], (0.1 * (x - 2.5)).sin());
        }
    }
}
