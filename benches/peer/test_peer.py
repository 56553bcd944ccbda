#!/usr/bin/env python3
"""Checks of the benchmark peer against slow obvious references and analytic cases.

Run: python3 -m unittest discover -s benches/peer -p 'test_*.py'
"""

import math
import os
import subprocess
import sys
import tempfile
import unittest
from types import SimpleNamespace

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import pipeline  # noqa: E402


def seg_args(**kw):
    a = dict(sequence_s=20.0, speed_band_kmh=2.0, min_speed_kmh=30.0, max_gps_gap_s=3.0,
             order=4, wavelength_min_m=3.0, wavelength_max_m=120.0, margin_s=5.0, filter_edges="scipy",
             scan_step_s=0.1)
    a.update(kw)
    return SimpleNamespace(**a)


def exact_window_speed(gt, gv, t0, t1):
    """(min, max, mean) of the piecewise-linear speed over [t0, t1], from its vertices."""
    inside = (gt > t0) & (gt < t1)
    ts = np.concatenate([[t0], gt[inside], [t1]])
    vs = np.interp(ts, gt, gv)
    return vs.min(), vs.max(), np.trapezoid(vs, ts) / (t1 - t0)


def brute_segment(fs, n, gps_t, gps_v, bad, args):
    """The scan written out one candidate at a time with the exact window speed."""
    win = int(round(args.sequence_s * fs))
    step = max(1, int(round(args.scan_step_s * fs)))
    bad_ranges = list(zip(*bad))
    seqs, rejected = [], []
    for a, b in pipeline.stretches(gps_t, args.max_gps_gap_s):
        first = min(n, math.ceil(gps_t[a] * fs))
        last = min(n, math.floor(gps_t[b - 1] * fs + 1e-9))
        i = first
        while i + win <= last:
            lo, hi, mean = exact_window_speed(gps_t[a:b], gps_v[a:b], i / fs, (i + win) / fs)
            if hi - lo > args.speed_band_kmh + 1e-9 or mean < args.min_speed_kmh:
                i += step
                continue
            hits = [(s, e) for s, e in bad_ranges if s < i + win and e > i]
            if hits:
                end = max(e for _, e in hits)
                rejected.append((i, max(i + win, end)))
                i = max(end, i + 1)
            else:
                seqs.append((i, i + win, mean))
                i += win
    return seqs, rejected


class Segmentation(unittest.TestCase):
    def test_matches_brute_force_on_random_profiles(self):
        rng = np.random.default_rng(7)
        fs = 16.0
        for trial in range(30):
            # Fixes on the sample grid, so the sampled speed has every vertex.
            t = np.cumsum(rng.integers(8, 32, 200)) / fs
            t[rng.integers(0, 200, 3)] += 5.0  # some gaps over 3 s
            t = np.sort(t)
            v = 60.0 + np.cumsum(rng.normal(0.0, 0.3, 200)) + rng.choice([0.0, 3.0], 200, p=[0.97, 0.03])
            t, v, _ = pipeline.clean_speed(t, v, 2.0, 3.0)
            n = int(t[-1] * fs) + 10
            data = rng.standard_normal((4, n))
            for _ in range(4):
                s0 = int(rng.integers(0, n - 20))
                data[int(rng.integers(0, 4)), s0 : s0 + int(rng.integers(1, 20))] = np.nan
            bad = pipeline.bad_stretches(data, 490.0, 8)
            args = seg_args(sequence_s=10.0, scan_step_s=0.5)
            fast, fast_rej = pipeline.segment(fs, n, t, v, bad, args)
            slow, slow_rej = brute_segment(fs, n, t, v, bad, args)
            self.assertEqual([(s, e) for s, e, *_ in fast], [(s, e) for s, e, _ in slow], trial)
            self.assertEqual([(s, e) for s, e, _ in fast_rej], slow_rej, trial)
            for (_, _, a, *_), (_, _, b) in zip(fast, slow):
                self.assertAlmostEqual(a, b, places=9)
            for s, e, _, _, ca, cb in fast:
                self.assertTrue(np.isfinite(data[:, ca:cb]).all())
                self.assertTrue(0 <= ca <= s and e <= cb <= n and s - ca <= 5 * fs and cb - e <= 5 * fs)

    def test_constant_speed_gives_back_to_back_windows(self):
        fs = 32.0
        t = np.arange(0.0, 101.0)
        v = np.full_like(t, 100.0)
        n = int(100 * fs)
        got, rej = pipeline.segment(fs, n, t, v, pipeline.bad_stretches(np.zeros((4, 1)) + np.sin(np.arange(n)), 490, 16),
                                    seg_args())
        self.assertEqual([(s / fs, e / fs) for s, e, *_ in got], [(0, 20), (20, 40), (40, 60), (60, 80), (80, 100)])
        self.assertEqual(rej, [])
        self.assertTrue(all(abs(sp - 100.0) < 1e-12 for _, _, sp, *_ in got))
        # Contexts: 5 s each side where the recording has it.
        self.assertEqual([(a / fs, b / fs) for *_, a, b in got], [(0, 25), (15, 45), (35, 65), (55, 85), (75, 100)])

    def test_slow_run_gives_nothing(self):
        t = np.arange(0.0, 101.0)
        nobad = (np.zeros(0, int), np.zeros(0, int))
        got, _ = pipeline.segment(32.0, 3200, t, np.full_like(t, 29.0), nobad, seg_args())
        self.assertEqual(got, [])

    def test_gap_breaks_the_track(self):
        t = np.concatenate([np.arange(0.0, 30.0), np.arange(34.0, 60.0)])
        self.assertEqual(pipeline.stretches(t, 3.0), [(0, 30), (30, 56)])
        nobad = (np.zeros(0, int), np.zeros(0, int))
        got, _ = pipeline.segment(8.0, 480, t, np.full_like(t, 80.0), nobad, seg_args())
        # 0..29 s holds one 20 s window; 34..59 s holds one.
        self.assertEqual([(s / 8.0, e / 8.0) for s, e, *_ in got], [(0.0, 20.0), (34.0, 54.0)])

    def test_bad_data_is_skipped_and_bounds_the_context(self):
        fs = 10.0
        t = np.arange(0.0, 101.0)
        n = 1000
        data = np.random.default_rng(3).standard_normal((4, n))
        data[2, 300:310] = np.nan  # 30-31 s
        got, rej = pipeline.segment(fs, n, t, np.full_like(t, 100.0), pipeline.bad_stretches(data, 490, 5), seg_args())
        self.assertEqual([(s / fs, e / fs) for s, e, *_ in got], [(0, 20), (31, 51), (51, 71), (71, 91)])
        self.assertEqual([(s / fs, e / fs) for s, e, _ in rej], [(20, 40)])
        self.assertEqual((got[0][4], got[0][5]), (0, 250))
        self.assertEqual((got[1][4], got[1][5]), (310, 560))  # the context stops at the NaN

    def test_speed_cleaning(self):
        t = np.array([0, 1, 2, 3, 4, 5, 5, 6, 7, 20, 21.0])
        v = np.array([100, 100, 100, 100, 130, 100, 101, 100, np.nan, 150, 150.0])
        # 4 s: 8.3 m/s^2 from its neighbours; 5 s twice; 7 s NaN; 20 s after a 14 s gap: kept.
        tt, vv, dropped = pipeline.clean_speed(t, v, 2.0, 3.0)
        self.assertEqual(list(tt), [0, 1, 2, 3, 5, 6, 20, 21])
        self.assertEqual(dropped, 3)
        self.assertEqual(list(vv), [100, 100, 100, 100, 100, 100, 150, 150])


class Quality(unittest.TestCase):
    def test_flat_runs(self):
        x = np.arange(100.0)
        x[10:40] = 5.0
        x[60:65] = 1.0
        s, e = pipeline.flat_runs(x, 20)
        self.assertEqual(list(zip(s, e)), [(10, 40)])

    def test_bad_stretches(self):
        data = np.random.default_rng(1).standard_normal((4, 1000))
        data[2, 100:105] = np.nan
        data[1, 104:108] = 500.0   # clipping touching the NaN: one stretch
        data[3, 200:260] = 0.25    # flat for 60 samples
        data[0, 400:430] = 0.25    # flat for 30: fine
        s, e = pipeline.bad_stretches(data, 490.0, 50)
        self.assertEqual(list(zip(s.tolist(), e.tolist())), [(100, 108), (200, 260)])
        self.assertIn("frame1: NaN", pipeline.fault_reason(data, 90, 120, 490.0))
        self.assertIn("axle2: clipping", pipeline.fault_reason(data, 90, 120, 490.0))


class Filter(unittest.TestCase):
    def test_sine_in_band_keeps_its_rms_and_out_of_band_is_removed(self):
        fs = 2048.0
        speed = 117.0
        v = speed / 3.6
        f_lo, f_hi = v / 120.0, v / 3.0
        t = np.arange(int(60 * fs)) / fs
        f_mid = math.sqrt(f_lo * f_hi)
        data = np.vstack([
            2.0 * np.sin(2 * np.pi * f_mid * t),
            2.0 * np.sin(2 * np.pi * 10 * f_hi * t),   # far above the band
            2.0 * np.sin(2 * np.pi * f_lo / 10 * t),   # far below the band
            np.full_like(t, 3.0),                      # DC
        ])
        s, e = int(20 * fs), int(40 * fs)
        rms, band = pipeline.band_rms(data, fs, s, e, s - int(5 * fs), e + int(5 * fs), speed, seg_args())
        self.assertAlmostEqual(band[0], f_lo)
        self.assertAlmostEqual(band[1], f_hi)
        self.assertLess(abs(rms[0] - 2.0 / math.sqrt(2)) / (2.0 / math.sqrt(2)), 0.005)
        self.assertLess(rms[1], 2e-3)  # the high-pass start-up, not the sine: 5 s margins do not absorb it all
        self.assertLess(rms[2], 2e-3)
        self.assertLess(rms[3], 1e-3)

    def test_edge_treatments_against_long_margins(self):
        # Broadband noise with a bias, like an axle-box: the in-band RMS is a small part of the
        # whole, so a start-up transient shows. Reference: margins of 120 s (transients gone).
        from scipy import signal
        fs = 2048.0
        rng = np.random.default_rng(5)
        n = int(300 * fs)
        sos = signal.butter(2, [0.2, 200.0], "bandpass", output="sos", fs=fs)
        data = 0.02 + np.vstack([signal.sosfilt(sos, rng.standard_normal(n)) for _ in range(4)])
        s, e = int(140 * fs), int(160 * fs)
        worst = {}
        for speed in (40.0, 117.0):
            ref, _ = pipeline.band_rms(data, fs, s, e, s - int(120 * fs), e + int(120 * fs), speed, seg_args())
            for edges in ("scipy", "rest", "odd-short", "odd-period"):
                rms, _ = pipeline.band_rms(data, fs, s, e, s - int(5 * fs), e + int(5 * fs), speed,
                                           seg_args(filter_edges=edges))
                worst[(edges, speed)] = float(np.max(np.abs(rms - ref) / ref))
        # From rest, 5 s margins are enough at both speeds.
        self.assertLess(worst[("rest", 40.0)], 0.01)
        self.assertLess(worst[("rest", 117.0)], 0.01)
        self.assertLess(worst[("odd-short", 40.0)], 0.01)
        self.assertLess(worst[("odd-short", 117.0)], 0.01)
        self.assertLess(worst[("scipy", 117.0)], 0.01)
        print(f"\n  relative RMS error of 5 s margins against 120 s: {worst}", file=sys.stderr)


class OddReflection(unittest.TestCase):
    def test_matches_a_plain_loop_reference(self):
        # The reflection written out sample by sample, as in bogieval's filter.rs.
        from scipy import signal
        fs, f_lo = 100.0, 2.0
        rng = np.random.default_rng(2)
        x = rng.standard_normal((2, 300)) + 0.5
        sos = signal.butter(2, f_lo, "highpass", output="sos", fs=fs)
        for edges, pad in (("odd-period", math.ceil(fs / f_lo)), ("odd-short", 3 * (2 * len(sos) + 1))):
            self.check_reflection(sos, x, fs, f_lo, edges, pad)

    def check_reflection(self, sos, x, fs, f_lo, edges, pad):
        from scipy import signal
        got = pipeline.filter_zero_phase(sos, x, fs, f_lo, edges)
        for r in range(2):
            m = x[r].mean()
            xr = x[r] - m
            ext = [2 * xr[0] - xr[k] for k in range(pad, 0, -1)] + list(xr) + \
                  [2 * xr[-1] - xr[len(xr) - 1 - k] for k in range(1, pad + 1)]
            y = signal.sosfilt(sos, np.array(ext))
            y = signal.sosfilt(sos, y[::-1])[::-1]
            np.testing.assert_allclose(got[r], y[pad : pad + len(xr)], rtol=0, atol=1e-12)


class RoundTrip(unittest.TestCase):
    def test_make_mcap_then_pipeline(self):
        here = os.path.dirname(os.path.abspath(__file__))
        with tempfile.TemporaryDirectory() as d:
            f = os.path.join(d, "r.mcap")
            subprocess.run([sys.executable, os.path.join(here, "make_mcap.py"), "--out", f,
                            "--duration-s", "240", "--block", "1000", "--seed", "3"], check=True,
                           stderr=subprocess.DEVNULL)
            fs, _t0, data, gps_t, gps_v, warnings = pipeline.read_recording(
                f, ["/accel/axle1", "/accel/axle2", "/accel/frame1", "/accel/frame2"], "/gps/speed")
            self.assertEqual(fs, 2048.0)
            self.assertEqual(data.shape, (4, 240 * 2048))
            self.assertFalse(np.isnan(data).any())
            self.assertEqual(warnings, [])  # blocks of 1000 samples at 2048 Hz: contiguous, no rounding slip
            self.assertEqual(len(gps_t), 241)
            out = subprocess.run([sys.executable, os.path.join(here, "pipeline.py"), f],
                                 check=True, capture_output=True, text=True).stdout
            import json
            seqs = json.loads(out)["sequences"]
            self.assertGreater(len(seqs), 0)
            for s in seqs:
                self.assertAlmostEqual(s["t_end_s"] - s["t_start_s"], 20.0)
                self.assertGreaterEqual(s["speed_kmh"], 30.0)
                self.assertTrue(all(r > 0 for r in s["rms"].values()))

    def test_bad_file_is_exit_2(self):
        here = os.path.dirname(os.path.abspath(__file__))
        with tempfile.NamedTemporaryFile(suffix=".mcap") as f:
            f.write(b"not an mcap file")
            f.flush()
            r = subprocess.run([sys.executable, os.path.join(here, "pipeline.py"), f.name],
                               capture_output=True, text=True)
            self.assertEqual(r.returncode, 2)
            self.assertIn(f.name, r.stderr)


class Schedule(unittest.TestCase):
    def test_tiles_the_run_continuously(self):
        import schedule
        for d in (1, 100, 600, 3600, 14400, 3571):
            segs = []
            for part in schedule.schedule(d).split(","):
                span, sp = part.split(":")
                t0, t1 = map(float, span.split("-"))
                v0, v1 = (map(float, sp.split(">")) if ">" in sp else (float(sp), float(sp)))
                segs.append((t0, t1, v0, v1))
            self.assertEqual(segs[0][0], 0.0)
            self.assertEqual(segs[-1][1], float(d))
            for a, b in zip(segs, segs[1:]):
                self.assertEqual(a[1], b[0])
                self.assertAlmostEqual(a[3], b[2], places=3)
            for t0, t1, v0, v1 in segs:
                self.assertGreater(t1, t0)
                self.assertLessEqual(abs(v1 - v0) / 3.6 / (t1 - t0), 0.4 + 1e-9)


if __name__ == "__main__":
    unittest.main()
