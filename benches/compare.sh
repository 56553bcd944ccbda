#!/usr/bin/env bash
# bogieval against the Python peer (mcap + numpy + scipy sosfiltfilt) on synthetic campaigns.
#
#   benches/compare.sh [--full] [--runs N] [--no-build] [--edges E]
#
#   --full      also the 4 h campaign
#   --runs N    repetitions of each single-file run (default 3; the table shows the median)
#   --no-build  use target/release/bogieval as it is
#   --edges E   the peer's filter-edge convention that must agree with bogieval within 1%:
#               odd-short (bogieval's signal module, the default), rest or scipy
#
# Cache (campaign files, the peer's venv, the last run's outputs):
#   ${BOGIEVAL_BENCH_CACHE:-$HOME/.cache/bogieval-bench}
# BOGIEVAL_BIN=PATH runs that binary instead of target/release/bogieval (implies no build).
# Exit: 0 all runs succeeded and the peer and bogieval agree; 1 a run failed or they disagree;
# 2 usage or setup error.
set -euo pipefail

full=0 runs=3 build=1 edges=odd-short
while [ $# -gt 0 ]; do
  case "$1" in
    --full) full=1 ;;
    --runs) runs="${2:?--runs needs a number}"; shift ;;
    --no-build) build=0 ;;
    --edges) edges="${2:?--edges needs scipy, rest or odd-short}"; shift ;;
    -h|--help) sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "compare.sh: unknown argument '$1' (try --help)" >&2; exit 2 ;;
  esac
  shift
done
case "$edges" in scipy|rest|odd-short) ;; *) echo "compare.sh: --edges must be scipy, rest or odd-short, got '$edges'" >&2; exit 2 ;; esac
case "$runs" in ''|*[!0-9]*|0) echo "compare.sh: --runs needs a positive integer, got '$runs'" >&2; exit 2 ;; esac

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
peer_dir="$repo/benches/peer"
cache="${BOGIEVAL_BENCH_CACHE:-$HOME/.cache/bogieval-bench}"
bin="${BOGIEVAL_BIN:-$repo/target/release/bogieval}"
mkdir -p "$cache"
say() { printf '%s\n' "$*" >&2; }

# --- 1. bogieval -------------------------------------------------------------------------------
[ -n "${BOGIEVAL_BIN:-}" ] && build=0
. "$repo/benches/common.sh"
ensure_bin compare.sh "$build" "$bin" "$repo"
has_cmd() { "$bin" "$1" --help >/dev/null 2>&1; }
has_fixture=0; has_sequences=0; has_validate=0
has_cmd fixture && has_fixture=1
has_cmd sequences && has_sequences=1
has_cmd validate && has_validate=1

# --- time -v -------------------------------------------------------------------------------------
ensure_gnu_time

# --- 3. the peer's venv -------------------------------------------------------------------------
venv="$cache/venv"
py_deps="mcap numpy scipy zstandard lz4"
if [ ! -f "$venv/.ready" ]; then
  say "== creating the peer's venv in $venv ($py_deps)"
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check $py_deps >&2
  touch "$venv/.ready"
fi
py="$venv/bin/python"

# --- 2. campaigns --------------------------------------------------------------------------------
if [ "$has_fixture" = 1 ]; then
  generator="bogieval fixture"
  gen_key="$(fixture_key "$bin" "$repo")"
else
  generator="benches/peer/make_mcap.py"
  gen_key="py-$(sha256sum "$peer_dir/make_mcap.py" | cut -c1-10)"
fi
say "== campaigns from $generator (cache $cache)"

# make_campaign SECONDS SEED -> prints the path
make_campaign() {
  local secs="$1" seed="$2" f part
  f="$cache/campaign-${secs}s-seed${seed}-${gen_key}.mcap"
  part="$cache/partial-${secs}s-seed${seed}-${gen_key}.mcap"   # the generators want .mcap
  if [ ! -s "$f" ]; then
    say "   generating $f"
    rm -f "$part" "${part%.mcap}.truth.json"
    if [ "$has_fixture" = 1 ]; then
      # A recording as a logger gives it: sensor noise, drift and rail corrugation outside the
      # band, GPS noise and dropouts, one 2 s hole in the blocks.
      "$bin" fixture --out "$part" --profile "$("$py" "$peer_dir/schedule.py" "$secs")" --seed "$seed" \
        --noise 0.05 --gps-noise-kmh 0.1 --out-of-band --dropouts --gap >&2
      if [ -f "${part%.mcap}.truth.json" ]; then mv "${part%.mcap}.truth.json" "${f%.mcap}.truth.json"; fi
    else
      "$py" "$peer_dir/make_mcap.py" --out "$part" --duration-s "$secs" --seed "$seed" >&2
    fi
    mv "$part" "$f"
  fi
  printf '%s\n' "$f"
}

lengths="600 3600"
[ "$full" = 1 ] && lengths="$lengths 14400"
declare -A file
for s in $lengths; do file[$s]="$(make_campaign "$s" 1)"; done
pair_b="$(make_campaign 3600 2)"

load_start="$(cut -d' ' -f1-3 /proc/loadavg)"
if awk -v l="${load_start%% *}" -v n="$(nproc)" 'BEGIN { exit !(l > 0.5 * n) }'; then
  say "   warning: load average $load_start on $(nproc) cores: other work is running, the times will be slow and noisy"
fi

# --- 4. runs -------------------------------------------------------------------------------------
out="$cache/last-run"
rm -rf "$out"; mkdir -p "$out"
tsv="$out/runs.tsv"
: > "$tsv"
label_of() { if [ "$1" -ge 3600 ]; then echo "$(( $1 / 3600 )) h"; else echo "$(( $1 / 60 )) min"; fi; }
now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.3f", b - a }'; }

# run_one LABEL SECS BYTES TOOL REP JSON_OUT -- CMD...   (stdout of CMD goes to JSON_OUT or /dev/null)
run_one() {
  local label="$1" secs="$2" bytes="$3" tool="$4" rep="$5" json="$6"; shift 7
  local tv="$out/time-$(echo "$tool-$secs-$rep" | tr -c 'a-zA-Z0-9-' _).txt" code=0 t0 t1
  t0=$(now)
  /usr/bin/time -v -o "$tv" "$@" > "${json:-/dev/null}" 2> "$tv.stderr" || code=$?
  t1=$(now)
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$label" "$secs" "$bytes" "$tool" "$rep" "$code" \
    "$(elapsed "$t0" "$t1")" "$tv" "$json" >> "$tsv"
  if [ "$code" = 1 ] && [ "${tool#bogieval validate}" != "$tool" ]; then
    say "   $tool on $label: exit 1, validation failed (a finished run)"
  elif [ "$code" != 0 ]; then
    say "   $tool on $label: exit $code ($(tail -n 3 "$tv.stderr" | tr '\n' ' '))"
  fi
}

for s in $lengths; do
  f="${file[$s]}"; label="$(label_of "$s")"; bytes="$(stat -c %s "$f")"
  say "== $label ($f)"
  for rep in $(seq 1 "$runs"); do
    if [ "$has_sequences" = 1 ]; then
      run_one "$label" "$s" "$bytes" "bogieval sequences" "$rep" "$out/bogieval-$s.json" -- "$bin" sequences "$f" --format json
      run_one "$label" "$s" "$bytes" "bogieval sequences, 1 thread" "$rep" "" -- env RAYON_NUM_THREADS=1 "$bin" sequences "$f" --format json
    fi
    if [ "$has_validate" = 1 ]; then
      rm -rf "$out/validate-$s"
      run_one "$label" "$s" "$bytes" "bogieval validate" "$rep" "" -- "$bin" validate "$f" --out "$out/validate-$s"
    fi
    run_one "$label" "$s" "$bytes" "peer" "$rep" "$out/peer-$s.json" -- "$py" "$peer_dir/pipeline.py" "$f"
  done
  # Untimed checks: the peer with other filter-edge conventions, and a reference whose 120 s
  # margins leave no filter start-up in the window.
  for e in rest odd-short; do
    run_one "$label" "$s" "$bytes" "check: peer $e" 1 "$out/peer-$e-$s.json" -- \
      "$py" "$peer_dir/pipeline.py" "$f" --filter-edges "$e"
  done
  run_one "$label" "$s" "$bytes" "check: reference" 1 "$out/reference-$s.json" -- \
    "$py" "$peer_dir/pipeline.py" "$f" --filter-edges rest --margin-s 120
done

# Two 1 h files side by side: bogieval in one process, the peer as two processes.
a="${file[3600]}" b="$pair_b"
both=$(( $(stat -c %s "$a") + $(stat -c %s "$b") ))
say "== two 1 h files in parallel"
if [ "$has_validate" = 1 ]; then
  rm -rf "$out/validate-pair"
  run_one "2 x 1 h" 7200 "$both" "bogieval validate a b" 1 "" -- "$bin" validate "$a" "$b" --out "$out/validate-pair"
fi
t0=$(now)
/usr/bin/time -v -o "$out/time-peer-pair-a.txt" "$py" "$peer_dir/pipeline.py" "$a" > /dev/null 2> "$out/peer-pair-a.stderr" & pa=$!
/usr/bin/time -v -o "$out/time-peer-pair-b.txt" "$py" "$peer_dir/pipeline.py" "$b" > /dev/null 2> "$out/peer-pair-b.stderr" & pb=$!
ca=0; cb=0
wait "$pa" || ca=$?
wait "$pb" || cb=$?
t1=$(now)
printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "2 x 1 h" 7200 "$both" "peer x2 parallel" 1 "$(( ca > cb ? ca : cb ))" \
  "$(elapsed "$t0" "$t1")" "$out/time-peer-pair-a.txt,$out/time-peer-pair-b.txt" "" >> "$tsv"

# --- 5. and 6. the table, the agreement, the machine ----------------------------------------------
echo "## bogieval vs Python peer"
echo
echo "campaigns: $generator (default MCAP layout, zstd chunks); runs: $tsv"
echo
status=0
gate="check: peer $edges"; [ "$edges" = scipy ] && gate="peer"
truth_args=()
for s in $lengths; do
  t="${file[$s]%.mcap}.truth.json"
  [ -f "$t" ] && truth_args+=(--truth "$(label_of "$s")=$t")
done
"$py" "$peer_dir/report.py" "$tsv" --gate-tool "$gate" "${truth_args[@]}" || status=$?
echo
for c in fixture sequences validate; do
  v="has_$c"
  if [ "${!v}" = 1 ]; then echo "- \`bogieval $c\`: available"; else echo "- \`bogieval $c\`: not in this build, not run"; fi
done
echo
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//'), \
$(free -g | awk '/^Mem:/ {print $2}') GiB RAM, load average $load_start at the start, $(cut -d' ' -f1-3 /proc/loadavg) at the end"
py_versions="$("$py" -c 'import sys, numpy, scipy, importlib.metadata as m; print("Python", sys.version.split()[0] + ", numpy", numpy.__version__ + ", scipy", scipy.__version__ + ", mcap", m.version("mcap"))')"
echo "software: $("$bin" --version 2>/dev/null || echo 'bogieval ?') at $bin (repo at $(cd "$repo" && git rev-parse --short HEAD 2>/dev/null || echo '?')); $py_versions"
exit "$status"
