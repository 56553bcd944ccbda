#!/usr/bin/env python3
"""Write the external-model test files of tests/simulated_deterministic.rs.

Regenerate (from the repo root, after `cargo build --release`):

    python3 -m venv /tmp/venv-sim
    /tmp/venv-sim/bin/pip install -r tests/data/simulated/requirements.txt
    /tmp/venv-sim/bin/python tests/data/simulated/generate.py

What it writes, all in tests/data/simulated/:

- `recording.mcap` (+ `recording.truth.json`): `bogieval fixture` with `rate256.toml`, 70 s at
  117 km/h, QN2, seed 7, 256 Hz (the band's top at 117 km/h is 10.8 Hz, so 256 Hz keeps the
  committed files small and loses nothing of it).
- `track.csv`: the track under it every 1 m (`--track-out`), for the built-in model's
  deterministic route on the same run.
- `sim_simpack.csv`, `sim_matlab.mat`, `sim_gensys.mf4`: the same 6-DOF model, implemented here
  a second time and independently of the Rust code: in the frequency domain, the response to
  the axles' inputs from rest by a zero-padded FFT (a linear convolution, not the Rust route's
  exact discretisation in the time domain). The track is the fixture's own (`--track-out`
  every 0.05 m, a cubic spline between the points). The run is at the constant 117 km/h and
  starts with axle 1 at chainage -8 m, so its time is not the recording's: its position is
  given by a chainage signal (axle 1's chainage, the frame of `--track-out`).
  Shapes of real exports: a SIMPACK-like CSV (`Time [s]`, `Distance [m]`, `$Y_...` columns in
  g), a MATLAB v5 MAT file (compressed, struct `sim` with `sim.t`, `sim.s`, and
  `sim.acc.{ab1,ab2,fr1,fr2}` in m/s^2), and an MDF4 file (asammdf, channels in m/s^2).
  Each has its map: `sim_simpack.toml`, `sim_matlab.toml`, `sim_gensys.toml`.
"""
import os
import subprocess
import sys
import tempfile

import numpy as np
import scipy.interpolate
import scipy.io

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", "..", ".."))
BIN = os.path.join(ROOT, "target", "release", "bogieval")
G = 9.80665
RATE = 256.0  # output rate, Hz
INTERNAL = 2048.0  # rate the axle inputs are sampled at before the FFT, Hz
SPEED_KMH = 117.0
DURATION_S = 70.0
X_START_M = -8.0  # axle 1's chainage at the simulation's t = 0

# Minden-Deutz (DESIGN section 5, the paper's Table 1).
M_B, M_W, M_R = 2700.0, 1400.0, 175.0
A_B = 1.25
J_B = 1730.0
K_B, C_B = 0.616e6, 9.05e3
K_R, C_R = 70e6, 20e3
K_H = 1500e6


def run(*args):
    subprocess.run([BIN, *args], check=True)


def matrices():
    """M, C, K (6 x 6) and G (6 x 2) for p = [z_b, theta_b, z_w1, z_w2, z_r1, z_r2]."""
    M = np.diag([M_B, J_B, M_W, M_W, M_R, M_R])
    K = np.zeros((6, 6))
    C = np.zeros((6, 6))
    # Suspension of axle k between wheelset k and the frame point z_b + s a theta (s = +1, -1).
    for w, s in ((2, 1.0), (3, -1.0)):
        d = np.zeros(6)  # the spring's extension z_w - z_b - s a theta as a row vector
        d[w], d[0], d[1] = 1.0, -1.0, -s * A_B
        K += 2 * K_B * np.outer(d, d)
        C += 2 * C_B * np.outer(d, d)
    # Contact of wheelset k on rail mass k, deflection z_w - z_r - eta.
    for w, r in ((2, 4), (3, 5)):
        d = np.zeros(6)
        d[w], d[r] = 1.0, -1.0
        K += 2 * K_H * np.outer(d, d)
        K[r, r] += 2 * K_R
        C[r, r] += 2 * C_R
    Gm = np.zeros((6, 2))
    Gm[2, 0], Gm[4, 0] = 2 * K_H, -2 * K_H
    Gm[3, 1], Gm[5, 1] = 2 * K_H, -2 * K_H
    return M, C, K, Gm


def respond(eta1, eta2, fs):
    """The four outputs (m/s^2) from rest for the axle inputs (m) sampled at fs."""
    M, C, K, Gm = matrices()
    n = len(eta1)
    nfft = 1 << int(np.ceil(np.log2(n + int(20 * fs))))  # 20 s of zeros: the response decays
    e1 = np.fft.rfft(eta1, nfft)
    e2 = np.fft.rfft(eta2, nfft)
    w = 2 * np.pi * np.fft.rfftfreq(nfft, 1 / fs)
    # One 6 x 6 complex system per frequency bin: (K - w^2 M + i w C) P = G [E1, E2].
    Z = K[None] - (w * w)[:, None, None] * M[None] + 1j * w[:, None, None] * C[None]
    rhs = np.einsum("ij,kj->ki", Gm, np.stack([e1, e2], axis=1))
    P = np.linalg.solve(Z, rhs[:, :, None])[:, :, 0]
    acc = (-(w * w)[:, None] * P).T
    p = np.fft.irfft(acc, nfft, axis=1)[:, :n]
    return {
        "ab1": p[2],
        "ab2": p[3],
        "fr1": p[0] + A_B * p[1],
        "fr2": p[0] - A_B * p[1],
    }


def main():
    rate_cfg = os.path.join(HERE, "rate256.toml")
    with open(rate_cfg, "w") as f:
        f.write(
            "# The output rate of the external-model test files (tests/data/simulated/generate.py).\n"
            "[simulation]\noutput_rate_hz = 256.0\ninternal_rate_hz = 16384.0\n"
        )
    rec = os.path.join(HERE, "recording.mcap")
    run("fixture", "--config", rate_cfg, "--out", rec, "--profile", f"0-{DURATION_S:g}:{SPEED_KMH:g}",
        "--seed", "7", "--track-out", os.path.join(HERE, "track.csv"), "--track-dx", "1", "--force")
    with tempfile.TemporaryDirectory() as tmp:
        fine = os.path.join(tmp, "track.csv")
        run("fixture", "--config", rate_cfg, "--out", os.path.join(tmp, "r.mcap"), "--profile",
            f"0-{DURATION_S:g}:{SPEED_KMH:g}", "--seed", "7", "--track-out", fine, "--track-dx", "0.05")
        x, level_mm = np.loadtxt(fine, delimiter=",", comments="#", skiprows=5, unpack=True)
    spline = scipy.interpolate.CubicSpline(x, level_mm / 1000.0)

    v = SPEED_KMH / 3.6
    # The simulation covers the recording's run and a little more at each end.
    n_int = int(round((DURATION_S + 1.0) * INTERNAL))
    t_int = np.arange(n_int) / INTERNAL
    x1 = X_START_M + v * t_int

    def level(x):
        return np.where(x <= 0.0, 0.0, spline(np.clip(x, x[0], None)))

    out = respond(level(x1), level(x1 - 2 * A_B), INTERNAL)
    step = int(INTERNAL / RATE)
    t = t_int[::step]
    s = x1[::step]
    acc = {k: vals[::step] for k, vals in out.items()}
    for k, vals in acc.items():
        print(f"{k}: RMS {np.sqrt(np.mean(vals ** 2)):.4f} m/s^2", file=sys.stderr)

    # SIMPACK-like CSV: y-outputs `$Y_...`, accelerations in g.
    names = {"ab1": "$Y_WS1_acc_z", "ab2": "$Y_WS2_acc_z", "fr1": "$Y_BF1_acc_z", "fr2": "$Y_BF2_acc_z"}
    with open(os.path.join(HERE, "sim_simpack.csv"), "w") as f:
        f.write("Time [s],Distance [m]," + ",".join(f"{names[k]} [g]" for k in names) + "\n")
        cols = [t, s] + [acc[k] / G for k in names]
        for row in zip(*cols):
            f.write(f"{row[0]:.6f},{row[1]:.4f}," + ",".join(f"{c:.6g}" for c in row[2:]) + "\n")
    with open(os.path.join(HERE, "sim_simpack.toml"), "w") as f:
        f.write("# The map that reads sim_simpack.csv as the external model's output.\n"
                "[simulated]\nchainage = \"Distance [m]\"\n[simulated.channels]\ntime_column = \"Time [s]\"\n")
        for q, k in (("axle1", "ab1"), ("axle2", "ab2"), ("frame1", "fr1"), ("frame2", "fr2")):
            f.write(f"[simulated.channels.{q}]\nsource = \"{names[k]} [g]\"\nunit = \"g\"\n")

    # MATLAB v5, compressed, one struct.
    sim = {"t": t, "s": s, "acc": {k: acc[k] for k in ("ab1", "ab2", "fr1", "fr2")},
           "info": "6-DOF bogie, frequency domain, 117 km/h"}
    scipy.io.savemat(os.path.join(HERE, "sim_matlab.mat"), {"sim": sim}, do_compression=True,
                     format="5", oned_as="column")
    with open(os.path.join(HERE, "sim_matlab.toml"), "w") as f:
        f.write("# The map that reads sim_matlab.mat (a struct `sim`) as the external model's output.\n"
                "[simulated]\nchainage = \"sim.s\"\n[simulated.channels]\ntime_column = \"sim.t\"\n")
        for q, k in (("axle1", "ab1"), ("axle2", "ab2"), ("frame1", "fr1"), ("frame2", "fr2")):
            f.write(f"[simulated.channels.{q}]\nsource = \"sim.acc.{k}\"\nunit = \"m/s2\"\n")

    # MDF4 as asammdf writes it (a GENSYS-like export: one group, time master, m/s^2).
    import asammdf

    mdf = asammdf.MDF(version="4.10")
    mnames = {"ab1": "Axlebox1_AccZ", "ab2": "Axlebox2_AccZ", "fr1": "Frame1_AccZ", "fr2": "Frame2_AccZ"}
    sigs = [asammdf.Signal(samples=s.astype(np.float64), timestamps=t, name="Chainage", unit="m")]
    sigs += [asammdf.Signal(samples=acc[k].astype(np.float32), timestamps=t, name=mnames[k], unit="m/s^2")
             for k in mnames]
    mdf.append(sigs, comment="6-DOF bogie, frequency domain")
    mdf.save(os.path.join(HERE, "sim_gensys.mf4"), overwrite=True)
    with open(os.path.join(HERE, "sim_gensys.toml"), "w") as f:
        f.write("# The map that reads sim_gensys.mf4 as the external model's output.\n"
                "[simulated]\nchainage = \"Chainage\"\n[simulated.channels]\n")
        for q, k in (("axle1", "ab1"), ("axle2", "ab2"), ("frame1", "fr1"), ("frame2", "fr2")):
            f.write(f"[simulated.channels.{q}]\nsource = \"{mnames[k]}\"\n")


if __name__ == "__main__":
    main()
