#!/usr/bin/env python3
"""Summarise a compare.sh run: the Markdown timing table and the peer/bogieval agreement check.

Input: a TSV of runs written by benches/compare.sh, one line per run:
    length_label  length_s  file_bytes  tool  rep  exit_code  wall_s  time_v_files  json_path
`time_v_files` is one or more comma-separated outputs of `/usr/bin/time -v` (several for runs of
processes side by side: their peak RSS add up); `wall_s` is the wall time measured around the
whole run by the script (used when not empty, else /usr/bin/time's elapsed time).
Tools named `peer...` are compared with the matching `bogieval ...` rows of the same length.

Agreement: for each length, every sequence of the peer is matched to bogieval's sequence with the
nearest start time (within --match-tol-s); the relative RMS difference per channel must be at
most --rms-tol. Unmatched sequences on either side are a disagreement.
Exit 0 if every run succeeded and every compared pair agrees, 1 otherwise.
"""

import argparse
import json
import re
import statistics
import sys
from collections import OrderedDict

CHANNELS = ("axle1", "axle2", "frame1", "frame2")


def parse_time_v(path):
    """(elapsed s, peak RSS kB, CPU s = user + system) from a `/usr/bin/time -v` output file."""
    text = open(path).read()
    m = re.search(r"Elapsed \(wall clock\) time.*?: (?:(\d+):)?(\d+):([\d.]+)", text)
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", text)
    user = re.search(r"User time \(seconds\): ([\d.]+)", text)
    system = re.search(r"System time \(seconds\): ([\d.]+)", text)
    if not m or not rss:
        raise ValueError(f"{path}: not a /usr/bin/time -v output")
    h, mnt, s = m.groups()
    elapsed = (int(h) if h else 0) * 3600 + int(mnt) * 60 + float(s)
    cpu = (float(user.group(1)) if user else 0.0) + (float(system.group(1)) if system else 0.0)
    return elapsed, int(rss.group(1)), cpu


def load_runs(tsv):
    rows = []
    for line in open(tsv):
        if not line.strip() or line.startswith("#"):
            continue
        f = line.rstrip("\n").split("\t")
        label, length_s, size, tool, rep, code, wall, tfiles, jpath = (f + [""] * 9)[:9]
        elapsed, rss, cpu = 0.0, 0, 0.0
        ok = code in ("0", "1") if tool.startswith("bogieval validate") else code == "0"
        for tf in filter(None, tfiles.split(",")):
            try:
                e, r, u = parse_time_v(tf)
                elapsed, rss, cpu = max(elapsed, e), rss + r, cpu + u
            except (OSError, ValueError):
                ok = False
        rows.append({
            "label": label, "length_s": float(length_s), "size": int(size), "tool": tool,
            "code": code, "ok": ok, "wall": float(wall) if wall else elapsed,
            "rss_mb": rss / 1024.0, "cpu": cpu, "json": jpath,
        })
    return rows


def compare(peer_json, bv_json, match_tol_s, rms_tol):
    """Agreement of two sequence lists: dict with counts, max differences and a verdict."""
    p = json.load(open(peer_json))["sequences"]
    b = json.load(open(bv_json))["sequences"]
    b_starts = sorted((s["t_start_s"], i) for i, s in enumerate(b))
    used = set()
    matched, max_rel, worst, max_dt, max_dv = 0, 0.0, None, 0.0, 0.0
    for s in p:
        best = min(b_starts, key=lambda x: abs(x[0] - s["t_start_s"]), default=None)
        if best is None or abs(best[0] - s["t_start_s"]) > match_tol_s or best[1] in used:
            continue
        used.add(best[1])
        q = b[best[1]]
        matched += 1
        max_dt = max(max_dt, abs(q["t_start_s"] - s["t_start_s"]))
        max_dv = max(max_dv, abs(q["speed_kmh"] - s["speed_kmh"]))
        for c in CHANNELS:
            ref = s["rms"][c]
            rel = abs(q["rms"][c] - ref) / abs(ref) if ref else abs(q["rms"][c])
            if rel > max_rel:
                max_rel, worst = rel, f"{c} at t={s['t_start_s']:.3f} s"
    return {
        "peer": len(p), "bogieval": len(b), "matched": matched, "max_rel": max_rel, "worst": worst,
        "max_dt": max_dt, "max_dv": max_dv,
        "agree": matched == len(p) == len(b) and max_rel <= rms_tol,
    }


def truth_windows(path):
    """The windows of a `bogieval fixture` truth file, as sequences with `rms`."""
    t = json.load(open(path))
    ws = [w for st in t.get("stretches", []) for w in st.get("windows", [])] + t.get("other_windows", [])
    return [{"t_start_s": w["t_start_s"], "speed_kmh": w["speed_kmh"], "rms": w["rms_mps2"]} for w in ws]


def against_truth(json_path, truth_path, match_tol_s):
    """(matched, truth windows, tool sequences, max and median relative RMS difference)."""
    truth = truth_windows(truth_path)
    seqs = json.load(open(json_path))["sequences"]
    rels, matched = [], 0
    for w in truth:
        q = min(seqs, key=lambda s: abs(s["t_start_s"] - w["t_start_s"]), default=None)
        if q is None or abs(q["t_start_s"] - w["t_start_s"]) > match_tol_s:
            continue
        matched += 1
        rels += [abs(q["rms"][c] - w["rms"][c]) / abs(w["rms"][c]) for c in CHANNELS if w["rms"][c]]
    return matched, len(truth), len(seqs), max(rels, default=0.0), statistics.median(rels) if rels else 0.0


def fmt_len(s):
    return f"{s / 3600:g} h" if s >= 3600 else f"{s / 60:g} min"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs_tsv")
    ap.add_argument("--match-tol-s", type=float, default=0.5, help="start times this close match (0.5 s)")
    ap.add_argument("--rms-tol", type=float, default=0.01, help="allowed relative RMS difference (0.01)")
    ap.add_argument("--truth", action="append", default=[], metavar="LABEL=PATH",
                    help="fixture truth file of a campaign, e.g. '1 h=/c/run.truth.json' (informative)")
    ap.add_argument("--gate-tool", default="check: peer odd-short",
                    help="the peer run whose agreement with bogieval decides the exit code")
    args = ap.parse_args()
    rows = load_runs(args.runs_tsv)

    # Median over repetitions of each (length, tool).
    table = OrderedDict()
    for r in rows:
        table.setdefault((r["label"], r["tool"]), []).append(r)
    summary = []
    for (label, tool), rs in table.items():
        summary.append({
            "label": label, "tool": tool, "length_s": rs[0]["length_s"], "size": rs[0]["size"],
            "wall": statistics.median(x["wall"] for x in rs),
            "rss_mb": statistics.median(x["rss_mb"] for x in rs),
            "cpu": statistics.median(x["cpu"] for x in rs),
            "ok": all(x["ok"] for x in rs), "codes": sorted({x["code"] for x in rs}), "n": len(rs),
            "json": rs[0]["json"],
        })

    def peer_of(s):
        # The peer row that does the same work: same label, single or parallel alike.
        want = "peer x2 parallel" if "x2" in s["tool"] or "a b" in s["tool"] else "peer"
        return next((p for p in summary if p["label"] == s["label"] and p["tool"] == want), None)

    print("| recording | file size | tool | wall s | CPU s | peak RSS MB | peer/bogieval wall | peer/bogieval CPU "
          "| peer/bogieval RSS |")
    print("|---|---:|---|---:|---:|---:|---:|---:|---:|")
    failed = False
    for s in summary:
        if s["tool"].startswith("check: "):
            continue
        peer = peer_of(s)
        if s["tool"].startswith("peer") or peer is None or not s["ok"] or not peer["ok"]:
            ratio_w = ratio_c = ratio_m = "-"
        else:
            ratio_w = f"{peer['wall'] / s['wall']:.1f}x"
            ratio_c = f"{peer['cpu'] / s['cpu']:.1f}x" if s["cpu"] > 0 else "-"
            ratio_m = f"{peer['rss_mb'] / s['rss_mb']:.1f}x"
        status = "" if s["ok"] else f" **FAILED (exit {','.join(s['codes'])})**"
        failed |= not s["ok"]
        print(f"| {s['label']} | {s['size'] / 1e6:.1f} MB | {s['tool']}{status} | {s['wall']:.2f} | {s['cpu']:.2f} | "
              f"{s['rss_mb']:.0f} | {ratio_w} | {ratio_c} | {ratio_m} |")
    reps = sorted({s["n"] for s in summary})
    print(f"\nwall, CPU (user + system) and RSS: median of {'/'.join(map(str, reps))} run(s) each; parallel rows: "
          f"wall of the pair, CPU and RSS summed over the processes. On a busy machine CPU time is the steadier "
          f"figure.\n")

    # Agreement: bogieval against each peer variant, and everyone against the long-margin reference.
    print("Agreement of per-channel sequence RMS (`bogieval sequences` vs the peer; the line marked "
          "[gate] decides the exit code):")
    any_pair = False
    labels = list(OrderedDict((s["label"], None) for s in summary if s["tool"] == "peer"))
    for label in labels:
        by_tool = {s["tool"]: s for s in summary if s["label"] == label}
        bv = by_tool.get("bogieval sequences")
        variants = [("peer", "peer (scipy sosfiltfilt edges)")] + [
            (t, t[len("check: "):]) for t in by_tool if t.startswith("check: peer")]
        if bv is None or not bv["ok"] or not bv["json"]:
            print(f"- {label}: bogieval sequences not run; no comparison with bogieval")
            variants = []
        for tool, name in variants:
            p = by_tool[tool]
            if not p["ok"]:
                continue
            any_pair = True
            c = compare(p["json"], bv["json"], args.match_tol_s, args.rms_tol)
            gate = tool == args.gate_tool
            verdict = "agree" if c["agree"] else "**DISAGREE**"
            print(f"- {label}, bogieval vs {name}{' [gate]' if gate else ''}: {verdict}: {c['matched']} matched of "
                  f"{c['peer']} (peer) / {c['bogieval']} (bogieval); max relative RMS difference "
                  f"{100 * c['max_rel']:.4f}%" + (f" ({c['worst']})" if c["worst"] else "")
                  + f"; max |start difference| {c['max_dt']:.4f} s; max |speed difference| {c['max_dv']:.4f} km/h")
            if gate:
                failed |= not c["agree"]
        ref = by_tool.get("check: reference")
        if ref is not None and ref["ok"]:
            parts = []
            for tool, name in [("bogieval sequences", "bogieval")] + [
                    (t, t[len("check: "):]) for t in ["peer"] + [x for x in by_tool if x.startswith("check: peer")]]:
                if tool in by_tool and by_tool[tool]["ok"] and by_tool[tool]["json"]:
                    # Relative to the reference's value.
                    c = compare(ref["json"], by_tool[tool]["json"], args.match_tol_s, args.rms_tol)
                    parts.append(f"{name if tool != 'peer' else 'peer (scipy)'} {100 * c['max_rel']:.3f}%"
                                 + (f" ({c['worst']})" if c["max_rel"] > args.rms_tol else ""))
            print(f"- {label}, accuracy: max relative RMS error against 120 s margins (filter start-up gone): "
                  + "; ".join(parts))
        truth = dict(t.split("=", 1) for t in args.truth).get(label)
        if truth:
            parts = []
            for tool in ["bogieval sequences", "peer"] + [x for x in by_tool if x.startswith("check: ")]:
                r = by_tool.get(tool)
                if r is not None and r["ok"] and r["json"]:
                    m, nt, ns, mx, med = against_truth(r["json"], truth, args.match_tol_s)
                    name = tool[len("check: "):] if tool.startswith("check: ") else tool
                    parts.append(f"{name}: {m} of {nt} truth windows found ({ns} sequences), "
                                 f"RMS off by max {100 * mx:.2f}%, median {100 * med:.2f}%")
            print(f"- {label}, against the fixture's truth (clean signal; informative): " + "; ".join(parts))
    if not any_pair:
        print("- bogieval and the peer not compared")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
