#!/usr/bin/env python3
"""Regenerate every test file of tests/data/formats/ from one recording, with the official
writers at the versions the committed files were made with.

From the repo root:

    cargo build --release
    python3 -m venv /tmp/bv-formats && . /tmp/bv-formats/bin/activate
    pip install -r tests/data/formats/requirements-daq.txt -r tests/data/formats/requirements-mcap.txt
    python3 tests/data/formats/generate.py            # the writers over the committed source.mcap
    python3 tests/data/formats/generate.py --source   # also remake source.mcap with the fixture

Steps, each a script of its own that can also be run alone:

1. (`--source` only) `bogieval fixture --out source.mcap --seed 7 --profile 0-50:117 --force`:
   50 s at 117 km/h made by the model, the one recording every other file holds.
2. `generate_daq.py`: TDMS (npTDMS `TdmsWriter`, plus hand-written segments checked with
   npTDMS's reader) and MDF4 (asammdf), and `manifest.json`.
3. `generate_mcap.py`: MCAP with ROS 2 CDR (`mcap-ros2-support`), protobuf
   (`mcap-protobuf-support`) and JSON-schema messages, and `expected_mcap.json`.
4. `generate_csv.py`: CSV in three exporters' shapes (DIAdem-like, catman-like, ISO
   timestamps), their maps and `expected_csv.json`.

Before it writes anything it checks that the installed packages are the versions pinned in the
requirements files, since another version of a writer makes other bytes (and the point of these
files is to be what those exact writers produce); `--any-version` skips the check. At the end it
lists which files changed (by SHA-256), so a regeneration that should be a no-op can be seen to
be one. The Rust tests (`tests/ingest_tdms.rs`, `ingest_mdf4.rs`, `ingest_mcap_signals.rs`,
`ingest_csv_shapes.rs`) then check every file against the source.
"""
import argparse
import hashlib
import importlib.metadata
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", "..", ".."))
REQUIREMENTS = ["requirements-daq.txt", "requirements-mcap.txt"]
SCRIPTS = ["generate_daq.py", "generate_mcap.py", "generate_csv.py"]
SOURCE_ARGS = ["--seed", "7", "--profile", "0-50:117"]


def pinned():
    """The `name==version` lines of the requirements files, as {name: (version, file)}."""
    pins = {}
    for req in REQUIREMENTS:
        with open(os.path.join(HERE, req)) as f:
            for line in f:
                line = line.split("#", 1)[0].strip()
                if not line:
                    continue
                name, sep, version = line.partition("==")
                if not sep:
                    sys.exit(f"generate.py: {req}: '{line}' is not pinned as name==version")
                name = name.strip().lower()
                old = pins.get(name)
                if old and old[0] != version.strip():
                    sys.exit(f"generate.py: {name} is pinned to {old[0]} in {old[1]} "
                             f"and to {version.strip()} in {req}")
                pins[name] = (version.strip(), req)
    return pins


def check_versions():
    wrong = []
    for name, (want, req) in sorted(pinned().items()):
        try:
            have = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            have = None
        if have != want:
            wrong.append(f"  {name}: {have or 'not installed'}, {req} pins {want}")
    if wrong:
        sys.exit("generate.py: the installed writers are not the pinned versions:\n"
                 + "\n".join(wrong)
                 + "\ninstall them with `pip install -r tests/data/formats/requirements-daq.txt "
                 "-r tests/data/formats/requirements-mcap.txt` (or pass --any-version to "
                 "write with what is installed)")


def digests():
    out = {}
    for name in sorted(os.listdir(HERE)):
        path = os.path.join(HERE, name)
        if os.path.isfile(path):
            with open(path, "rb") as f:
                out[name] = hashlib.sha256(f.read()).hexdigest()
    return out


def run(cmd):
    shown = [os.path.relpath(c, REPO) if c.startswith(REPO + os.sep) else c for c in cmd]
    print("==", " ".join(shown), flush=True)
    done = subprocess.run(cmd, cwd=REPO)
    if done.returncode != 0:
        sys.exit(f"generate.py: {os.path.basename(cmd[1] if cmd[0] == sys.executable else cmd[0])} "
                 f"failed (exit {done.returncode})")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--source", action="store_true",
                    help="remake source.mcap with `bogieval fixture` first")
    ap.add_argument("--bogieval", default=os.path.join(REPO, "target", "release", "bogieval"),
                    help="the bogieval binary for --source (default: target/release/bogieval)")
    ap.add_argument("--any-version", action="store_true",
                    help="write with whatever versions of the writers are installed")
    args = ap.parse_args()

    if not args.any_version:
        check_versions()
    before = digests()
    source = os.path.join(HERE, "source.mcap")
    if args.source:
        if not os.access(args.bogieval, os.X_OK):
            sys.exit(f"generate.py: {args.bogieval} is not an executable (cargo build --release, "
                     "or give --bogieval PATH)")
        run([args.bogieval, "fixture", "--out", source, *SOURCE_ARGS, "--force"])
    elif not os.path.isfile(source):
        sys.exit(f"generate.py: {source} is missing: run with --source to make it")
    for script in SCRIPTS:
        run([sys.executable, os.path.join(HERE, script)])

    after = digests()
    changed = [n for n in after if before.get(n) != after[n]]
    gone = [n for n in before if n not in after]
    print(f"== {len(after)} files, {len(changed)} changed" + (f", {len(gone)} removed" if gone else ""))
    for n in changed:
        print(f"   {'new' if n not in before else 'changed'}: {n}")
    for n in gone:
        print(f"   removed: {n}")


if __name__ == "__main__":
    main()
