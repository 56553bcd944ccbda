//! Linear convolution of a long signal with a finite kernel by FFT (overlap-add): the cost of
//! a direct sum grows with the kernel length, this one with its logarithm.

/// `y[n] = sum_m h[m] x[n - m]` for `n = 0..x.len()`, with `x` taken as 0 outside its span and
/// the kernel given as `kernel[k] = h[k - center]` (so `center` is the index of `h[0]`; a
/// symmetric kernel of odd length has `center = len / 2`). Empty for an empty `x`.
pub fn convolve_centered(x: &[f64], kernel: &[f64], center: usize) -> Vec<f64> {
    let mut y = vec![0.0; x.len()];
    convolve_centered_add(x, kernel, center, &mut y);
    y
}

/// [`convolve_centered`] added into `y` (as long as `x`), block by block: no full-length
/// temporary, so two inputs can be filtered into one output.
pub fn convolve_centered_add(x: &[f64], kernel: &[f64], center: usize, y: &mut [f64]) {
    let n = x.len();
    let l = kernel.len();
    assert_eq!(y.len(), n, "output as long as the input");
    assert!(l == 0 || center < l, "the kernel's centre lies inside it");
    if n == 0 || l == 0 {
        return;
    }
    // Block length: the FFT holds a block plus the kernel's spread.
    let fft_len = (4 * l).max(1024).next_power_of_two();
    let block = fft_len - l + 1;
    let fwd = super::plans::forward(fft_len);
    let inv = super::plans::inverse(fft_len);
    let mut hbuf = fwd.make_input_vec();
    hbuf[..l].copy_from_slice(kernel);
    let mut hspec = fwd.make_output_vec();
    fwd.process(&mut hbuf, &mut hspec)
        .expect("buffers sized by the planner");
    let scale = 1.0 / fft_len as f64;
    let mut buf = fwd.make_input_vec();
    let mut spec = fwd.make_output_vec();
    let mut start = 0;
    while start < n {
        let len = block.min(n - start);
        buf.iter_mut().for_each(|b| *b = 0.0);
        buf[..len].copy_from_slice(&x[start..start + len]);
        fwd.process(&mut buf, &mut spec)
            .expect("buffers sized by the planner");
        spec.iter_mut().zip(&hspec).for_each(|(a, b)| *a *= b);
        // The imaginary parts of DC and Nyquist are rounding: realfft wants them zero.
        spec[0].im = 0.0;
        if let Some(last) = spec.last_mut() {
            last.im = 0.0;
        }
        inv.process(&mut spec, &mut buf)
            .expect("buffers sized by the planner");
        // Full convolution index start + j is output index start + j - center.
        for (j, v) in buf.iter().take(len + l - 1).enumerate() {
            if let Some(k) = (start + j).checked_sub(center)
                && k < n
            {
                y[k] += v * scale;
            }
        }
        start += len;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equals_the_direct_sum() {
        let x: Vec<f64> = (0..5000)
            .map(|i| ((i * 7919) % 101) as f64 - 50.0)
            .collect();
        let h: Vec<f64> = (0..301)
            .map(|k| ((k as f64) * 0.1).cos() / (1.0 + k as f64))
            .collect();
        let c = 120;
        let y = convolve_centered(&x, &h, c);
        for n in [0usize, 1, 119, 120, 2500, 4999] {
            let direct: f64 = (0..h.len())
                .filter_map(|k| {
                    let j = n as isize + c as isize - k as isize;
                    (j >= 0 && (j as usize) < x.len()).then(|| h[k] * x[j as usize])
                })
                .sum();
            assert!((y[n] - direct).abs() < 1e-9, "n {n}: {} vs {direct}", y[n]);
        }
        assert!(convolve_centered(&[], &h, 3).is_empty());
        let mut twice = y.clone();
        convolve_centered_add(&x, &h, c, &mut twice);
        assert!((twice[777] - 2.0 * y[777]).abs() < 1e-9);
    }
}
