#!/usr/bin/env python3
"""The benchmark peer: bogieval's `sequences` job done the way a test engineer does it in Python.

Reads an MCAP recording in bogieval's default layout with the official `mcap` package, decodes
the JSON acceleration blocks with `json.loads`, assembles the four channels as numpy arrays,
segments the run into constant-speed sequences by the rules of DESIGN.md section 3, band-passes
each sequence with scipy (`butter` high-pass + low-pass, `sosfiltfilt`, 5 s margins) and prints
the per-channel RMS as JSON in the shape of `bogieval sequences --format json`.

Conventions (the same as bogieval's): times in s from the first acceleration sample, speeds in
km/h, accelerations in m/s^2, band [V / wavelength_max_m, V / wavelength_min_m] with V in m/s.
Segmentation (the same rules as bogieval's src/segment, so that sequences match one for one):
  * GPS fixes are sorted; non-finite or negative ones and repeated times are dropped, and so is
    a fix implying more than --max-speed-jump-mps2 from the last kept fix (within the gap limit);
  * a gap of more than --max-gps-gap-s between kept fixes breaks the speed track;
  * speed is linearly interpolated between fixes;
  * along each unbroken piece, a --sequence-s window is tried every --scan-step-s (0.1 s); it
    passes when max - min of the speed over it is at most --speed-band-kmh and its
    time-weighted mean is at least --min-speed-kmh. A passing window touching NaN (gaps are
    NaN), clipping or a flat line on any channel goes to "rejected" and the scan resumes after
    the bad data; a clean one is a sequence and the scan resumes at its end;
  * each sequence is filtered with up to --margin-s of clean data on each side.
"""

import argparse
import json
import math
import sys
import time

import numpy as np
from mcap.reader import make_reader
from scipy import ndimage, signal

CHANNELS = ("axle1", "axle2", "frame1", "frame2")


class InputError(Exception):
    """Bad or unusable input: reported on stderr, exit code 2."""


def read_recording(path, topics, speed_topic):
    """Decode the file. Returns (fs_hz, t0_ns, data[4, n] with NaN where no sample, gps_t_s,
    gps_kmh, warnings)."""
    topic_to_index = {t: i for i, t in enumerate(topics)}
    blocks = [[] for _ in topics]  # per channel: (t0_ns, rate_hz, values)
    gps_ns, gps_kmh = [], []
    with open(path, "rb") as f:
        reader = make_reader(f)
        # Blocks are placed by their own t0_ns below, so file order is as good as log-time
        # order and spares the reader's merge queue.
        for _schema, channel, message in reader.iter_messages(
            topics=list(topics) + [speed_topic], log_time_order=False
        ):
            try:
                obj = json.loads(message.data)
            except ValueError as e:
                raise InputError(f"{path}: topic {channel.topic} at log_time {message.log_time} ns: bad JSON: {e}")
            if channel.topic == speed_topic:
                if "speed_kmh" in obj:
                    v = float(obj["speed_kmh"])
                elif "speed_mps" in obj:
                    v = float(obj["speed_mps"]) * 3.6
                else:
                    raise InputError(f"{path}: {speed_topic} at {message.log_time} ns: no speed_kmh or speed_mps")
                gps_ns.append(message.log_time)
                gps_kmh.append(v)
            else:
                try:
                    values = np.asarray(obj["values"], dtype=np.float64)
                    blocks[topic_to_index[channel.topic]].append((obj["t0_ns"], obj["rate_hz"], values))
                except KeyError as e:
                    raise InputError(f"{path}: topic {channel.topic} at {message.log_time} ns: missing field {e}")

    for topic, bl in zip(topics, blocks):
        if not bl:
            raise InputError(f"{path}: no messages on {topic}")
    if not gps_ns:
        raise InputError(f"{path}: no messages on {speed_topic}")
    fs = float(blocks[0][0][1])
    for topic, bl in zip(topics, blocks):
        bad = next((r for _, r, _ in bl if float(r) != fs), None)
        if bad is not None:
            raise InputError(f"{path}: {topic}: sample rate {bad} Hz, expected {fs} Hz")

    warnings = []
    for bl in blocks:
        bl.sort(key=lambda b: b[0])
    t0_ns = min(bl[0][0] for bl in blocks)
    ns_per_sample = 1e9 / fs
    n = max(int(round((bl[-1][0] - t0_ns) / ns_per_sample)) + len(bl[-1][2]) for bl in blocks)
    data = np.full((len(topics), n), np.nan)
    for c, (topic, bl) in enumerate(zip(topics, blocks)):
        expected = None
        for b_t0, _, values in bl:
            i = int(round((b_t0 - t0_ns) / ns_per_sample))
            if expected is not None and i != expected:
                kind = "gap" if i > expected else "overlap"
                warnings.append(f"{topic}: {kind} of {abs(i - expected)} samples from "
                                f"{min(i, expected) / fs:.3f} s to {max(i, expected) / fs:.3f} s")
            data[c, i : i + len(values)] = values
            expected = i + len(values)

    order = np.argsort(gps_ns, kind="stable")
    gps_t = (np.asarray(gps_ns, dtype=np.int64)[order] - t0_ns) / 1e9
    gps_v = np.asarray(gps_kmh)[order]
    return fs, t0_ns, data, gps_t, gps_v, warnings


def clean_speed(gps_t, gps_v, max_jump_mps2, max_gap_s):
    """Usable GPS fixes in time order: non-finite or negative ones dropped, repeated times
    dropped, and a fix implying more than max_jump_mps2 from the last kept one within
    max_gap_s dropped (across a longer gap any change is believable). Returns (t, v, dropped)."""
    ok = np.isfinite(gps_t) & np.isfinite(gps_v) & (gps_v >= 0.0)
    order = np.argsort(gps_t[ok], kind="stable")
    t, v = gps_t[ok][order], gps_v[ok][order]
    keep = np.zeros(len(t), dtype=bool)
    max_kmh_per_s = max_jump_mps2 * 3.6
    last = None
    for i in range(len(t)):  # a sequential rule: each fix is judged against the last kept one
        if last is not None:
            dt = t[i] - t[last]
            if dt <= 0.0 or (dt <= max_gap_s and abs(v[i] - v[last]) > max_kmh_per_s * dt):
                continue
        keep[i] = True
        last = i
    return t[keep], v[keep], int(len(gps_t) - keep.sum())


def stretches(gps_t, max_gap_s):
    """Index ranges [a, b) of fixes not separated by more than max_gap_s."""
    breaks = np.flatnonzero(np.diff(gps_t) > max_gap_s) + 1
    edges = np.concatenate([[0], breaks, [len(gps_t)]])
    return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:]) if b > a]


def flat_runs(x, min_len):
    """Start and end (exclusive) sample indices of runs of at least min_len identical values
    (NaN never equals itself, so NaN runs are not flat lines)."""
    same = np.concatenate([[False], x[1:] == x[:-1], [False]])
    d = np.diff(same.astype(np.int8))
    starts = np.flatnonzero(d == 1)  # the run includes the sample before its first repeat
    ends = np.flatnonzero(d == -1) + 1
    long = ends - starts >= min_len
    return starts[long], ends[long]


def runs_of(mask):
    """Start and end (exclusive) indices of the runs of True in a boolean array."""
    d = np.diff(np.concatenate([[0], mask.view(np.int8), [0]]))
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1)


def bad_stretches(data, clip_level, flat_len):
    """Sorted, disjoint sample ranges (starts, ends) no sequence may touch: NaN (a gap in the
    blocks is NaN too), clipping or a flat line on any channel."""
    n = data.shape[1]
    bad = np.zeros(n, dtype=bool)
    for x in data:
        bad |= ~np.isfinite(x)
        with np.errstate(invalid="ignore"):
            bad |= np.abs(x) >= clip_level
        fs_, fe = flat_runs(x, flat_len)
        if len(fs_):
            mark = np.zeros(n + 1, dtype=np.int32)
            np.add.at(mark, fs_, 1)
            np.add.at(mark, fe, -1)
            bad |= np.cumsum(mark[:n]) > 0
    return runs_of(bad)


def fault_reason(data, s, e, clip_level):
    """What is wrong in data[:, s:e], in words."""
    w = data[:, s:e]
    causes = []
    for c, x in enumerate(w):
        if not np.isfinite(x).all():
            causes.append(f"{CHANNELS[c]}: NaN or gap")
        elif (np.abs(x) >= clip_level).any():
            causes.append(f"{CHANNELS[c]}: clipping")
    return "; ".join(causes) if causes else "flat line"


def segment(fs, n, gps_t, gps_v, bad, args):
    """Greedy scan for sequences along each unbroken piece of the speed track.

    A candidate window [i, i + N) is tried every scan step; it passes the speed test when
    max - min of the interpolated speed over [i / fs, (i + N) / fs] is at most the band and the
    time-weighted (trapezoid) mean at least the minimum. A passing window that touches a bad
    stretch is rejected and the scan resumes at the end of the bad data; a clean one is a
    sequence and the scan resumes at its end. Returns (sequences, rejected) with sequences as
    (start, end, mean speed km/h, spread km/h, context start, context end)."""
    win = max(1, int(round(args.sequence_s * fs)))
    step = max(1, int(round(args.scan_step_s * fs)))
    margin = int(round(args.margin_s * fs))
    bad_s, bad_e = bad
    seqs, rejected = [], []
    for a, b in stretches(gps_t, args.max_gps_gap_s):
        first = min(n, math.ceil(max(gps_t[a], 0.0) * fs))
        last = min(n, max(0, math.floor(gps_t[b - 1] * fs + 1e-9)))
        if last - first < win:
            continue
        # Speed at every sample time first..last; a window from sample j covers j..j + win.
        v = np.interp(np.arange(first, last + 1) / fs, gps_t[a:b], gps_v[a:b])
        m = len(v) - win  # possible starts
        size = win + 1
        vmax = ndimage.maximum_filter1d(v, size, mode="nearest")[size // 2 : size // 2 + m]
        vmin = ndimage.minimum_filter1d(v, size, mode="nearest")[size // 2 : size // 2 + m]
        csum = np.concatenate([[0.0], np.cumsum(v)])
        mean = (csum[win + 1 : win + 1 + m] - csum[:m] - 0.5 * (v[:m] + v[win : win + m])) / win
        spread = vmax - vmin
        ok = (spread <= args.speed_band_kmh + 1e-9) & (mean >= args.min_speed_kmh)
        j = 0
        while j < m:
            hits = np.flatnonzero(ok[j::step])
            if not len(hits):
                break
            j += int(hits[0]) * step
            s = first + j
            k = int(np.searchsorted(bad_e, s, side="right"))  # first bad stretch ending after s
            if k < len(bad_s) and bad_s[k] < s + win:
                k2 = int(np.searchsorted(bad_s, s + win, side="left"))
                bad_end = int(bad_e[k2 - 1])
                rejected.append((s, max(s + win, bad_end), float(mean[j])))
                j = max(bad_end - first, j + 1)
                continue
            left = int(bad_e[k - 1]) if k > 0 else 0
            right = min(int(bad_s[k]), n) if k < len(bad_s) else n
            seqs.append((s, s + win, float(mean[j]), float(spread[j]),
                         max(s - margin, left), min(s + win + margin, right)))
            j += win
    return seqs, rejected


def filtfilt_from_rest(sos, x):
    """Forward then backward, each from a zero state: a biquad cascade after reset_state()."""
    y = signal.sosfilt(sos, x, axis=1)
    return signal.sosfilt(sos, y[:, ::-1], axis=1)[:, ::-1]


def filter_zero_phase(sos, x, fs, f_lo, edges):
    """Zero-phase filtering of the rows of x with one of three treatments of the ends.

    scipy:      sosfiltfilt as it comes (odd extension of a few samples, start in the steady
                state of the first value): what a scipy user writes.
    rest:       mean removed, then forward-backward from rest.
    odd-short:  mean removed, odd reflection (2 x[0] - x[k]) over 3 (2 S + 1) samples for S
                sections at each end (at most len - 1; sosfiltfilt's pad length), then
                forward-backward from rest: the convention of bogieval's src/signal/filter.rs.
    odd-period: as odd-short with the reflection over one period of the low band edge (an
                earlier convention of bogieval's signal module).
    """
    if edges == "scipy":
        return signal.sosfiltfilt(sos, x, axis=1)
    x = x - x.mean(axis=1, keepdims=True)
    if edges == "rest":
        return filtfilt_from_rest(sos, x)
    n = x.shape[1]
    if edges == "odd-short":
        pad = min(3 * (2 * len(sos) + 1), n - 1)
    else:
        pad = min(math.ceil(fs / f_lo), n - 1)
    if pad <= 0:
        return filtfilt_from_rest(sos, x)
    head = 2.0 * x[:, :1] - x[:, pad:0:-1]
    tail = 2.0 * x[:, -1:] - x[:, -2 : -pad - 2 : -1]
    return filtfilt_from_rest(sos, np.concatenate([head, x, tail], axis=1))[:, pad : pad + n]


def band_rms(data, fs, s, e, ctx_a, ctx_b, speed_kmh, args):
    """Zero-phase Butterworth band-pass of the context [ctx_a, ctx_b) cut to the window
    [s, e); RMS per channel (m/s^2) and the band (Hz)."""
    v = speed_kmh / 3.6
    f_lo, f_hi = v / args.wavelength_max_m, v / args.wavelength_min_m
    sos = np.vstack([
        signal.butter(args.order, f_lo, "highpass", output="sos", fs=fs),
        signal.butter(args.order, f_hi, "lowpass", output="sos", fs=fs),
    ])
    y = filter_zero_phase(sos, data[:, ctx_a:ctx_b], fs, f_lo, args.filter_edges)[:, s - ctx_a : e - ctx_a]
    return np.sqrt(np.mean(y * y, axis=1)), (f_lo, f_hi)


def groups_of(sequences, width_kmh):
    """Sequences within width_kmh of the slowest member of their group, by ascending speed."""
    order = sorted(range(len(sequences)), key=lambda i: sequences[i]["speed_kmh"])
    groups, cur = [], []
    for i in order:
        if cur and sequences[i]["speed_kmh"] - sequences[cur[0]]["speed_kmh"] > width_kmh:
            groups.append(cur)
            cur = []
        cur.append(i)
    if cur:
        groups.append(cur)
    return [{"speed_kmh": float(np.mean([sequences[i]["speed_kmh"] for i in g])), "sequences": g} for g in groups]


def run(args):
    timing = {}
    t = time.perf_counter()
    topics = [args.axle1_topic, args.axle2_topic, args.frame1_topic, args.frame2_topic]
    fs, _t0_ns, data, gps_t, gps_v, warnings = read_recording(args.recording, topics, args.speed_topic)
    n = data.shape[1]
    timing["read_decode_s"] = time.perf_counter() - t

    t = time.perf_counter()
    gps_t, gps_v, dropped = clean_speed(gps_t, gps_v, args.max_speed_jump_mps2, args.max_gps_gap_s)
    if dropped:
        warnings.append(f"{dropped} GPS fixes dropped (impossible jumps, repeated times, non-finite)")
    flat_len = max(2, int(round(args.flat_line_s * fs)))
    bad = bad_stretches(data, args.clip_level_mps2, flat_len)
    candidates, bad_windows = segment(fs, n, gps_t, gps_v, bad, args)
    rejected = [{"t_start_s": s / fs, "t_end_s": e / fs, "speed_kmh": sp,
                 "reason": fault_reason(data, s, e, args.clip_level_mps2)} for s, e, sp in bad_windows]
    timing["segment_s"] = time.perf_counter() - t

    t = time.perf_counter()
    sequences = []
    for s, e, speed, spread, ca, cb in candidates:
        rms, band = band_rms(data, fs, s, e, ca, cb, speed, args)
        sequences.append({
            "index": len(sequences) + 1,
            "t_start_s": s / fs,
            "t_end_s": e / fs,
            "speed_kmh": speed,
            "speed_spread_kmh": spread,
            "band_hz": [band[0], band[1]],
            "rms": {c: float(r) for c, r in zip(CHANNELS, rms)},
        })
    timing["filter_rms_s"] = time.perf_counter() - t

    out = {
        "recording": args.recording,
        "sample_rate_hz": fs,
        "duration_s": n / fs,
        "sequences": sequences,
        "rejected": rejected,
        "groups": groups_of(sequences, args.group_width_kmh),
        "warnings": warnings,
    }
    return out, timing


def main(argv=None):
    p = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog="Prints JSON on stdout; exit 0 on success, 2 on bad input.",
    )
    p.add_argument("recording", help="MCAP file (default layout: JSON blocks on /accel/*, /gps/speed)")
    p.add_argument("--sequence-s", type=float, default=20.0, help="sequence length, s (20)")
    p.add_argument("--speed-band-kmh", type=float, default=2.0, help="max - min speed over a sequence (2)")
    p.add_argument("--min-speed-kmh", type=float, default=30.0, help="minimum mean speed (30)")
    p.add_argument("--max-gps-gap-s", type=float, default=3.0, help="a longer GPS gap breaks the track (3)")
    p.add_argument("--max-speed-jump-mps2", type=float, default=2.0, help="GPS steps steeper than this are dropped (2)")
    p.add_argument("--scan-step-s", type=float, default=0.1,
                   help="candidate windows are tried this often, s (0.1, bogieval's SCAN_STEP_S)")
    p.add_argument("--group-width-kmh", type=float, default=4.0, help="speed width of a group (4)")
    p.add_argument("--clip-level-mps2", type=float, default=490.0, help="|a| at or above this is clipping (490)")
    p.add_argument("--flat-line-s", type=float, default=0.5, help="a channel unchanged this long is dead (0.5)")
    p.add_argument("--order", type=int, default=4, help="Butterworth order of the high-pass and the low-pass (4)")
    p.add_argument("--wavelength-min-m", type=float, default=3.0, help="band top = V / this (3)")
    p.add_argument("--wavelength-max-m", type=float, default=120.0, help="band bottom = V / this (120)")
    p.add_argument("--margin-s", type=float, default=5.0, help="data filtered on each side, then cut (5)")
    p.add_argument(
        "--filter-edges", choices=("scipy", "rest", "odd-short", "odd-period"), default="scipy",
        help="ends of each filtered stretch: scipy = sosfiltfilt as it comes (the default); rest = "
             "mean removed, forward-backward sosfilt from a zero state; odd-short = mean removed, "
             "odd reflection over 3(2S+1) samples, then as rest (bogieval's signal module); "
             "odd-period = the same with one period of the low band edge")
    p.add_argument("--axle1-topic", default="/accel/axle1")
    p.add_argument("--axle2-topic", default="/accel/axle2")
    p.add_argument("--frame1-topic", default="/accel/frame1")
    p.add_argument("--frame2-topic", default="/accel/frame2")
    p.add_argument("--speed-topic", default="/gps/speed")
    p.add_argument("--timing", action="store_true", help="print the time of each phase on stderr")
    args = p.parse_args(argv)
    try:
        out, timing = run(args)
    except (InputError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except Exception as e:  # the mcap package's own errors (bad magic, bad chunk, ...)
        print(f"error: {args.recording}: {type(e).__name__}: {e}", file=sys.stderr)
        return 2
    json.dump(out, sys.stdout, indent=1)
    sys.stdout.write("\n")
    if args.timing:
        print(" ".join(f"{k}={v:.3f}" for k, v in timing.items()), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
