//! Butterworth high-pass and low-pass filters as cascades of `biquad` sections.
//!
//! An order-n Butterworth filter (n even) is n/2 second-order sections sharing the corner
//! frequency, with quality factors Q_k = 1 / (2 cos((2k - 1) pi / (2n))), k = 1..n/2
//! (0.5412 and 1.3066 for n = 4). Each section comes from `biquad`'s bilinear-transform
//! design, pre-warped at the corner, so the digital cascade is exactly -3 dB at the corner.

use super::SignalError;
use biquad::{Biquad, Coefficients, DirectForm2Transposed, ToHertz, Type};
use std::f64::consts::PI;

/// Quality factors of the second-order sections of an order-`order` Butterworth filter.
pub fn section_qs(order: usize) -> Vec<f64> {
    let n = order as f64;
    (1..=order / 2)
        .map(|k| 1.0 / (2.0 * ((2 * k - 1) as f64 * PI / (2.0 * n)).cos()))
        .collect()
}

/// Check that `order` is even and from 2 to 16 (what [`section_qs`] and the config allow).
pub fn check_order(order: usize) -> Result<(), SignalError> {
    if order == 0 || !order.is_multiple_of(2) || order > 16 {
        Err(SignalError::BadOrder { order })
    } else {
        Ok(())
    }
}

/// Design the sections of an order-`order` Butterworth high-pass (`high_pass`) or low-pass
/// at `corner_hz` for `sample_rate_hz`. The caller has checked `0 < corner_hz < fs/2`.
pub fn sections(
    high_pass: bool,
    order: usize,
    corner_hz: f64,
    sample_rate_hz: f64,
) -> Vec<Coefficients<f64>> {
    let ty = if high_pass {
        Type::HighPass
    } else {
        Type::LowPass
    };
    section_qs(order)
        .into_iter()
        .map(|q| {
            Coefficients::<f64>::from_params(ty, sample_rate_hz.hz(), corner_hz.hz(), q)
                .expect("corner checked inside (0, fs/2) and Q > 0")
        })
        .collect()
}

/// |H(e^{jw})|^2 of one pass of the cascade at `f_hz` for `sample_rate_hz`, from the
/// sections' coefficients (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2).
pub fn cascade_gain_sq(sections: &[Coefficients<f64>], f_hz: f64, sample_rate_hz: f64) -> f64 {
    let w = 2.0 * PI * f_hz / sample_rate_hz;
    let (c1, s1) = (w.cos(), -w.sin());
    let (c2, s2) = ((2.0 * w).cos(), -(2.0 * w).sin());
    sections
        .iter()
        .map(|s| {
            let nr = s.b0 + s.b1 * c1 + s.b2 * c2;
            let ni = s.b1 * s1 + s.b2 * s2;
            let dr = 1.0 + s.a1 * c1 + s.a2 * c2;
            let di = s.a1 * s1 + s.a2 * s2;
            (nr * nr + ni * ni) / (dr * dr + di * di)
        })
        .product()
}

/// Run the cascade over `x` forward, then (from a fresh state) backward: zero phase,
/// amplitude response |H|^2. All sections are applied per sample, so `x` is read once per
/// direction.
pub fn filtfilt(sections: &[Coefficients<f64>], x: &mut [f64]) {
    let mut bq: Vec<DirectForm2Transposed<f64>> = sections
        .iter()
        .map(|c| DirectForm2Transposed::<f64>::new(*c))
        .collect();
    let run = |bq: &mut [DirectForm2Transposed<f64>], v: &mut f64| {
        let mut y = *v;
        for s in bq.iter_mut() {
            y = s.run(y);
        }
        *v = y;
    };
    for v in x.iter_mut() {
        run(&mut bq, v);
    }
    bq.iter_mut().for_each(|s| s.reset_state());
    for v in x.iter_mut().rev() {
        run(&mut bq, v);
    }
}

/// [`filtfilt`] on `L` signals at once, interleaved (`x[i][lane]`): the same arithmetic as
/// `biquad`'s Direct Form 2 Transposed, written out so the `L` independent recurrences run
/// side by side (the single-signal recurrence is latency-bound; four lanes fill the pipeline
/// and vectorise). Used by the pipeline for the four channels of a sequence.
pub fn filtfilt_lanes<const L: usize>(sections: &[Coefficients<f64>], x: &mut [[f64; L]]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked just above. Same arithmetic (no FMA
        // contraction), only wider registers: results are bit-identical to the plain path.
        unsafe { filtfilt_lanes_avx2(sections, x) };
        return;
    }
    filtfilt_lanes_plain(sections, x);
}

/// [`filtfilt_lanes_plain`] compiled for AVX2 (four f64 lanes in one register).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn filtfilt_lanes_avx2<const L: usize>(sections: &[Coefficients<f64>], x: &mut [[f64; L]]) {
    filtfilt_lanes_plain(sections, x);
}

#[inline(always)]
fn filtfilt_lanes_plain<const L: usize>(sections: &[Coefficients<f64>], x: &mut [[f64; L]]) {
    // A fixed section count lets the compiler keep the whole state in registers.
    match sections.len() {
        2 => fixed::<L, 2>(sections.try_into().expect("2"), x),
        4 => fixed::<L, 4>(sections.try_into().expect("4"), x),
        6 => fixed::<L, 6>(sections.try_into().expect("6"), x),
        8 => fixed::<L, 8>(sections.try_into().expect("8"), x),
        _ => dynamic(sections, x),
    }
}

/// As [`fixed`] for any number of sections (state in a vector: slower, same arithmetic).
fn dynamic<const L: usize>(sections: &[Coefficients<f64>], x: &mut [[f64; L]]) {
    fn pass<'a, const L: usize>(
        sections: &[Coefficients<f64>],
        it: impl Iterator<Item = &'a mut [f64; L]>,
    ) {
        let mut state = vec![([0.0f64; L], [0.0f64; L]); sections.len()];
        for v in it {
            let mut y = *v;
            for (c, (s1, s2)) in sections.iter().zip(state.iter_mut()) {
                let input = y;
                for l in 0..L {
                    let out = s1[l] + c.b0 * input[l];
                    s1[l] = s2[l] + c.b1 * input[l] - c.a1 * out;
                    s2[l] = c.b2 * input[l] - c.a2 * out;
                    y[l] = out;
                }
            }
            *v = y;
        }
    }
    pass(sections, x.iter_mut());
    pass(sections, x.iter_mut().rev());
}

/// Forward and backward passes of `S` sections over `L` interleaved lanes.
#[inline(always)]
fn fixed<const L: usize, const S: usize>(c: &[Coefficients<f64>; S], x: &mut [[f64; L]]) {
    #[inline(always)]
    fn pass<'a, const L: usize, const S: usize>(
        c: &[Coefficients<f64>; S],
        it: impl Iterator<Item = &'a mut [f64; L]>,
    ) {
        let mut s1 = [[0.0f64; L]; S];
        let mut s2 = [[0.0f64; L]; S];
        for v in it {
            let mut y = *v;
            for k in 0..S {
                let input = y;
                for l in 0..L {
                    let out = s1[k][l] + c[k].b0 * input[l];
                    s1[k][l] = s2[k][l] + c[k].b1 * input[l] - c[k].a1 * out;
                    s2[k][l] = c[k].b2 * input[l] - c[k].a2 * out;
                    y[l] = out;
                }
            }
            *v = y;
        }
    }
    pass(c, x.iter_mut());
    pass(c, x.iter_mut().rev());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fourth_order_qs() {
        let q = section_qs(4);
        assert!(
            (q[0] - 0.5412).abs() < 1e-4 && (q[1] - 1.3066).abs() < 1e-4,
            "{q:?}"
        );
        // Order 2 is the single section with Q = 1/sqrt(2).
        assert!((section_qs(2)[0] - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
    }

    #[test]
    fn lanes_match_the_biquad_crate() {
        for order in [2, 4, 6, 8, 12, 16] {
            lanes_match_at_order(order);
        }
    }

    #[test]
    fn wide_registers_change_no_bit() {
        let mut s = sections(true, 4, 0.3, 2048.0);
        s.extend(sections(false, 4, 11.0, 2048.0));
        let x: Vec<[f64; 4]> = (0..3000)
            .map(|i| std::array::from_fn(|l| (((i * (l + 5) * 104729) % 2003) as f64).sin()))
            .collect();
        let (mut a, mut b) = (x.clone(), x);
        filtfilt_lanes(&s, &mut a);
        filtfilt_lanes_plain(&s, &mut b);
        assert!(
            a.iter()
                .zip(&b)
                .all(|(p, q)| p.map(f64::to_bits) == q.map(f64::to_bits))
        );
    }

    fn lanes_match_at_order(order: usize) {
        let mut s = sections(true, order, 0.3, 2048.0);
        s.extend(sections(false, order, 11.0, 2048.0));
        let n = 5000;
        let sig = |lane: usize, i: usize| ((i * (lane + 3) * 7919) % 1009) as f64 / 1009.0 - 0.5;
        let mut lanes: Vec<[f64; 4]> = (0..n).map(|i| std::array::from_fn(|l| sig(l, i))).collect();
        filtfilt_lanes(&s, &mut lanes);
        for l in 0..4 {
            let mut one: Vec<f64> = (0..n).map(|i| sig(l, i)).collect();
            filtfilt(&s, &mut one);
            for (i, (a, b)) in one.iter().zip(&lanes).enumerate() {
                assert!(
                    (a - b[l]).abs() < 1e-12,
                    "order {order} lane {l} sample {i}"
                );
            }
        }
    }

    #[test]
    fn orders_checked() {
        assert!(check_order(4).is_ok() && check_order(16).is_ok());
        for bad in [0, 3, 18] {
            assert_eq!(check_order(bad), Err(SignalError::BadOrder { order: bad }));
        }
    }

    #[test]
    fn matches_analog_butterworth_in_band() {
        // The bilinear design tracks the analog |H|^2 = 1/(1 + (f/fc)^(2n)) closely well
        // below Nyquist (CRATES.md: 4-5 digits at fs 2048 Hz).
        let s = sections(false, 4, 10.0, 2048.0);
        for f in [1.0, 5.0, 10.0, 15.0, 20.0] {
            let analog = 1.0 / (1.0 + (f / 10.0_f64).powi(8));
            let digital = cascade_gain_sq(&s, f, 2048.0);
            assert!(
                (digital / analog - 1.0).abs() < 2e-3,
                "f {f}: {digital} vs {analog}"
            );
        }
    }
}
