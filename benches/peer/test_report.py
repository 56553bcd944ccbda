#!/usr/bin/env python3
"""Checks of report.py: /usr/bin/time parsing and the agreement verdict."""

import json
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import report  # noqa: E402


def seq(t, speed, base):
    return {"t_start_s": t, "t_end_s": t + 20.0, "speed_kmh": speed,
            "rms": {c: base * (i + 1) for i, c in enumerate(report.CHANNELS)}}


class Agreement(unittest.TestCase):
    def write(self, d, name, seqs):
        p = os.path.join(d, name)
        json.dump({"sequences": seqs}, open(p, "w"))
        return p

    def test_verdicts(self):
        with tempfile.TemporaryDirectory() as d:
            peer = self.write(d, "p.json", [seq(10.0, 60.0, 0.2), seq(30.0, 60.0, 0.3), seq(100.0, 117.0, 0.7)])
            same = self.write(d, "s.json", [seq(10.0, 60.0, 0.2), seq(30.0, 60.0, 0.3), seq(100.0, 117.0, 0.7)])
            c = report.compare(peer, same, 0.5, 0.01)
            self.assertTrue(c["agree"])
            self.assertEqual((c["matched"], c["max_rel"]), (3, 0.0))

            near = [seq(10.001, 60.0, 0.2), seq(30.0, 60.0, 0.3), seq(100.0, 117.0, 0.7)]
            near[2]["rms"]["frame1"] *= 1.009
            c = report.compare(peer, self.write(d, "n.json", near), 0.5, 0.01)
            self.assertTrue(c["agree"])
            self.assertAlmostEqual(c["max_rel"], 0.009)
            self.assertIn("frame1 at t=100.000", c["worst"])

            far = [seq(10.0, 60.0, 0.2), seq(30.0, 60.0, 0.3), seq(100.0, 117.0, 0.7)]
            far[0]["rms"]["axle2"] *= 0.98
            self.assertFalse(report.compare(peer, self.write(d, "f.json", far), 0.5, 0.01)["agree"])

            missing = self.write(d, "m.json", [seq(10.0, 60.0, 0.2), seq(100.0, 117.0, 0.7)])
            c = report.compare(peer, missing, 0.5, 0.01)
            self.assertFalse(c["agree"])
            self.assertEqual(c["matched"], 2)

            shifted = self.write(d, "x.json", [seq(11.0, 60.0, 0.2), seq(30.0, 60.0, 0.3), seq(100.0, 117.0, 0.7)])
            self.assertFalse(report.compare(peer, shifted, 0.5, 0.01)["agree"])


class Truth(unittest.TestCase):
    def test_against_truth(self):
        with tempfile.TemporaryDirectory() as d:
            w = lambda t0, r: {"t_start_s": t0, "t_end_s": t0 + 20, "speed_kmh": 117.0, "band_lo_hz": 0.27,
                               "band_hi_hz": 10.8, "rms_mps2": {c: r for c in report.CHANNELS}}
            truth = os.path.join(d, "t.json")
            json.dump({"stretches": [{"windows": [w(0.0, 1.0), w(20.0, 2.0)]}], "other_windows": [w(50.0, 1.0)]},
                      open(truth, "w"))
            seqs = os.path.join(d, "s.json")
            json.dump({"sequences": [seq(0.0, 117.0, 1.1), seq(20.0, 117.0, 2.0)]}, open(seqs, "w"))
            m, nt, ns, mx, _ = report.against_truth(seqs, truth, 0.5)
            self.assertEqual((m, nt, ns), (2, 3, 2))
            self.assertAlmostEqual(mx, (4 * 1.1 - 1.0) / 1.0)  # frame2 of the first: 4 x 1.1 against 1.0


class TimeV(unittest.TestCase):
    def test_parse(self):
        with tempfile.NamedTemporaryFile("w", suffix=".txt", delete=False) as f:
            f.write("\tUser time (seconds): 3.25\n\tSystem time (seconds): 0.50\n"
                    "\tElapsed (wall clock) time (h:mm:ss or m:ss): 1:02.50\n"
                    "\tMaximum resident set size (kbytes): 204800\n")
        try:
            self.assertEqual(report.parse_time_v(f.name), (62.5, 204800, 3.75))
        finally:
            os.unlink(f.name)


if __name__ == "__main__":
    unittest.main()
