#!/usr/bin/env bash
# Time and peak memory of `bogieval sequences` on recordings of every format, and of the
# assembler (the path every format of named signals takes) against the MCAP fast path.
#
#   benches/formats.sh [--runs N] [--no-build] [--csv] [--shapes] [--no-double] [FILE[=CONFIG] ...]
#
#   FILE[=CONFIG]  recordings of any format bogieval reads, each with its own config (a
#                  [channels] map) if it needs one; several files of the same recording in
#                  different formats should give the same sequences, and the table says
#                  whether they do. Without FILE: the 1 h campaign of benches/compare.sh
#                  (`bogieval fixture`, zstd MCAP, the same cache).
#   --csv          also that campaign written as CSV with a DAQ's column names and read
#                  through the [channels] map `bogieval inspect` suggests for it (CSV columns
#                  streamed as named signals, through the assembler)
#   --shapes       also that campaign as CSV in the shapes of three exporters, each with its
#                  map (tests/data/formats/generate_csv.py: DIAdem-like units row and decimal
#                  commas, catman-like metadata block without a time column, ISO timestamps)
#   --no-double    skip `cargo bench --bench assemble` (the in-memory format test double
#                  against the MCAP fast path, on the MCAP campaign)
#   --runs N       repetitions (default 3; the table shows the median)
#   --no-build     use target/release/bogieval as it is
#
# Cache: ${BOGIEVAL_BENCH_CACHE:-$HOME/.cache/bogieval-bench}; BOGIEVAL_BIN=PATH runs that
# binary. Exit: 0 every run finished; 1 a run failed or the files disagree; 2 usage error.
set -euo pipefail

runs=3 build=1 csv=0 shapes=0 double=1
files=()
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs="${2:?--runs needs a number}"; shift ;;
    --no-build) build=0 ;;
    --csv) csv=1 ;;
    --shapes) shapes=1 ;;
    --no-double) double=0 ;;
    -h|--help) sed -n '2,25p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "formats.sh: unknown option '$1' (try --help)" >&2; exit 2 ;;
    *) files+=("$1") ;;
  esac
  shift
done
case "$runs" in ''|*[!0-9]*|0) echo "formats.sh: --runs needs a positive integer, got '$runs'" >&2; exit 2 ;; esac

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cache="${BOGIEVAL_BENCH_CACHE:-$HOME/.cache/bogieval-bench}"
bin="${BOGIEVAL_BIN:-$repo/target/release/bogieval}"
mkdir -p "$cache"
say() { printf '%s\n' "$*" >&2; }

[ -n "${BOGIEVAL_BIN:-}" ] && build=0
. "$repo/benches/common.sh"
ensure_bin formats.sh "$build" "$bin" "$repo"
ensure_gnu_time

# The 1 h campaign, made and named as benches/compare.sh does (so the two share it).
if [ "${#files[@]}" = 0 ] || [ "$csv" = 1 ] || [ "$shapes" = 1 ]; then
  gen_key="$(fixture_key "$bin" "$repo")"
  mcap="$cache/campaign-3600s-seed1-${gen_key}.mcap"
  profile="$(python3 "$repo/benches/peer/schedule.py" 3600)"
  effects=(--noise 0.05 --gps-noise-kmh 0.1 --out-of-band --dropouts --gap)
  if [ ! -s "$mcap" ]; then
    say "   generating $mcap"
    part="$cache/partial-3600s-seed1-${gen_key}.mcap"
    rm -f "$part" "${part%.mcap}.truth.json"
    "$bin" fixture --out "$part" --profile "$profile" --seed 1 "${effects[@]}" >&2
    mv "${part%.mcap}.truth.json" "${mcap%.mcap}.truth.json"
    mv "$part" "$mcap"
  fi
  [ "${#files[@]}" = 0 ] && files+=("$mcap")
  daq="$cache/campaign-3600s-seed1-${gen_key}-daq.csv"
  if [ "$csv" = 1 ] || [ "$shapes" = 1 ]; then
    if [ ! -s "$daq" ]; then
      say "   generating $daq (the same campaign as a CSV export with its own column names)"
      names="$cache/daq-names.toml"
      printf '[channels]\naxle1_column = "AB1_Z"\naxle2_column = "AB2_Z"\nframe1_column = "BF1_Z"\nframe2_column = "BF2_Z"\nspeed_column = "GPS_Speed"\n' > "$names"
      part="$cache/partial-daq.csv"
      rm -f "$part" "${part%.csv}.truth.json"
      "$bin" --config "$names" fixture --out "$part" --profile "$profile" --seed 1 "${effects[@]}" >&2
      rm -f "${part%.csv}.truth.json"
      mv "$part" "$daq"
    fi
  fi
  if [ "$csv" = 1 ]; then
    map="$cache/daq-map.toml"
    "$bin" inspect "$daq" --format json | python3 -c 'import json,sys; print(json.load(sys.stdin)["suggested_toml"])' > "$map"
    files+=("$daq=$map")
  fi
  if [ "$shapes" = 1 ]; then
    gen_csv="$repo/tests/data/formats/generate_csv.py"
    shape_dir="$cache/shapes-${gen_key}-$(sha256sum "$gen_csv" | cut -c1-8)"
    if [ ! -s "$shape_dir/csv_iso.toml" ]; then
      say "   generating the three exporter shapes of $daq in $shape_dir"
      rm -rf "$shape_dir.part"; mkdir -p "$shape_dir.part"
      python3 "$gen_csv" "$daq" "$shape_dir.part" >&2
      rm -rf "$shape_dir"; mv "$shape_dir.part" "$shape_dir"
    fi
    for shape in diadem catman iso; do
      files+=("$shape_dir/csv_$shape.csv=$shape_dir/csv_$shape.toml")
    done
  fi
fi

load_start="$(cut -d' ' -f1-3 /proc/loadavg)"
out="$cache/formats-last-run"
rm -rf "$out"; mkdir -p "$out"

# One row per file: the median wall and CPU time and peak RSS over the runs.
rows=()
first_json=""
status=0
for spec in "${files[@]}"; do
  f="${spec%%=*}"; conf=""
  [ "$spec" != "$f" ] && conf="${spec#*=}"
  [ -f "$f" ] || { say "formats.sh: no file $f"; exit 2; }
  format="$("$bin" inspect "$f" --format json 2>/dev/null | python3 -c 'import json,sys; print(json.load(sys.stdin)["format"].split(" (")[0])' || echo '?')"
  args=(); [ -n "$conf" ] && args=(--config "$conf")
  walls=(); cpus=(); rss=()
  tag="$(basename "$f" | tr -c 'a-zA-Z0-9.-' _)"
  say "== $f ($format)"
  for rep in $(seq 1 "$runs"); do
    tv="$out/time-$tag-$rep.txt"
    code=0
    /usr/bin/time -v -o "$tv" "$bin" "${args[@]}" sequences "$f" --format json > "$out/$tag.json" 2> "$out/$tag.stderr" || code=$?
    if [ "$code" != 0 ]; then
      say "   exit $code: $(tail -n 3 "$out/$tag.stderr" | tr '\n' ' ')"; status=1; continue
    fi
    walls+=("$(awk -F': ' '/Elapsed \(wall clock\)/ { n = split($2, p, ":"); s = 0; for (i = 1; i <= n; i++) s = s * 60 + p[i]; print s }' "$tv")")
    cpus+=("$(awk -F': ' '/User time/ { u = $2 } /System time/ { s = $2 } END { print u + s }' "$tv")")
    rss+=("$(awk -F': ' '/Maximum resident set size/ { print $2 / 1024 }' "$tv")")
  done
  [ "${#walls[@]}" = 0 ] && continue
  med() { printf '%s\n' "$@" | sort -g | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'; }
  seqs="$(python3 -c 'import json,sys; print(len(json.load(open(sys.argv[1]))["sequences"]))' "$out/$tag.json")"
  agree="-"
  if [ -z "$first_json" ]; then first_json="$out/$tag.json"; else
    agree="$(python3 - "$first_json" "$out/$tag.json" <<'PY'
import json, sys
a, b = (json.load(open(p))["sequences"] for p in sys.argv[1:3])
if len(a) != len(b):
    print(f"no: {len(a)} vs {len(b)} sequences"); sys.exit()
worst = max((abs(x["rms"][c] - y["rms"][c]) / y["rms"][c] for x, y in zip(a, b) for c in x["rms"]), default=0.0)
dt = max((abs(x["t_start_s"] - y["t_start_s"]) for x, y in zip(a, b)), default=0.0)
print(f"RMS within {worst:.1e}, starts within {dt:.4f} s")
PY
)"
    case "$agree" in no:*) status=1 ;; esac
  fi
  rows+=("| $(basename "$f") | $format | $(awk -v b="$(stat -c %s "$f")" 'BEGIN { printf "%.1f", b / 1e6 }') | $(med "${walls[@]}") | $(med "${cpus[@]}") | $(med "${rss[@]}" | awk '{ printf "%.0f", $1 }') | $seqs | $agree |")
done

echo "## bogieval sequences by format"
echo
echo "| file | format | MB | wall s | CPU s | peak RSS MB | sequences | same as the first file |"
echo "|---|---|---:|---:|---:|---:|---:|---|"
for r in "${rows[@]}"; do echo "$r"; done
echo
echo "median of $runs runs; outputs and time -v records in $out"

if [ "$double" = 1 ] && [ -n "${mcap:-}" ]; then
  echo
  echo "## the assembler against the MCAP fast path (cargo bench --bench assemble)"
  echo
  (cd "$repo" && cargo bench --quiet --bench assemble -- "$mcap" --runs "$runs" 2>/dev/null) || status=1
fi
echo
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//'), \
load average $load_start at the start, $(cut -d' ' -f1-3 /proc/loadavg) at the end; \
$("$bin" --version 2>/dev/null || echo 'bogieval ?') (repo at $(cd "$repo" && git rev-parse --short HEAD 2>/dev/null || echo '?'))"
exit "$status"
