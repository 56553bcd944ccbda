#!/usr/bin/env bash
# The deterministic route on a 20 min campaign with its track geometry: time and memory.
#
#   benches/deterministic.sh [--runs N] [--no-build]
#
#   --runs N    repetitions of each run (default 3; the table shows the median)
#   --no-build  use target/release/bogieval as it is
#
# The campaign is made once by `bogieval fixture` (zstd MCAP, 10 min at 117 km/h, a 10 s ramp,
# 10 min at 137 km/h; accelerometer noise 0.05 m/s^2, drift and corrugation out of band, GPS
# noise 0.1 km/h) with `--track-out` (the exact track, 0.25 m), and kept in
#   ${BOGIEVAL_BENCH_CACHE:-$HOME/.cache/bogieval-bench}/deterministic/
# Timed, each under /usr/bin/time -v:
#   validate REC                                 (the statistical route alone, for reference)
#   validate REC --track-geometry TRACK --chainage-start 37.3   (both routes; target < 5 s)
#   estimate-track REC --out EST
#   validate REC --track-geometry EST            (the frame channels on the estimated track)
# Prints a Markdown table (median wall s, CPU s, peak RSS MB) and the verdict lines.
# BOGIEVAL_BIN=PATH runs that binary instead (implies --no-build).
# Exit: 0 all runs finished (exit 0 or 1 of validate both count as finished); 1 a run failed;
# 2 usage or setup error.
set -euo pipefail

runs=3 build=1
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs="${2:?--runs needs a number}"; shift ;;
    --no-build) build=0 ;;
    -h|--help) sed -n '2,21p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "deterministic.sh: unknown argument '$1' (try --help)" >&2; exit 2 ;;
  esac
  shift
done
case "$runs" in ''|*[!0-9]*|0) echo "deterministic.sh: --runs needs a positive integer, got '$runs'" >&2; exit 2 ;; esac

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cache="${BOGIEVAL_BENCH_CACHE:-$HOME/.cache/bogieval-bench}/deterministic"
bin="${BOGIEVAL_BIN:-$repo/target/release/bogieval}"
[ -n "${BOGIEVAL_BIN:-}" ] && build=0
say() { printf '%s\n' "$*" >&2; }
mkdir -p "$cache"
. "$repo/benches/common.sh"
ensure_bin deterministic.sh "$build" "$bin" "$repo"
ensure_gnu_time

profile="0-600:117,600-610:117>137,610-1210:137"
rec="$cache/campaign-20min.mcap"
track="$cache/campaign-20min.track.csv"
est="$cache/campaign-20min.estimated.csv"
key="$cache/campaign-20min.key"
want_key="$("$bin" --version) $profile noise0.05 oob gps0.1 seed11"
if [ ! -f "$rec" ] || [ ! -f "$track" ] || [ "$(cat "$key" 2>/dev/null)" != "$want_key" ]; then
  say "== making the 20 min campaign and its track"
  "$bin" fixture --out "$rec" --track-out "$track" --profile "$profile" --seed 11 \
    --noise 0.05 --out-of-band --gps-noise-kmh 0.1 --force >&2
  printf '%s' "$want_key" > "$key"
fi

out="$cache/last-run"
rm -rf "$out"; mkdir -p "$out"
tsv="$out/runs.tsv"
printf 'name\trun\twall_s\tcpu_s\trss_mb\texit\n' > "$tsv"

# time_run NAME RUN CMD...: one run under time -v; exit 0 or 1 counts as finished.
time_run() {
  local name="$1" i="$2"; shift 2
  local tv="$out/$name.$i.time" so="$out/$name.$i.out"
  set +e
  /usr/bin/time -v "$@" > "$so" 2> "$tv"
  local code=$?
  set -e
  if [ "$code" -gt 1 ]; then
    say "deterministic.sh: $name failed (exit $code):"; tail -5 "$tv" >&2; return 1
  fi
  awk -v n="$name" -v i="$i" -v c="$code" -F': ' '
    /Elapsed \(wall clock\)/ { split($2, t, ":"); w = (length(t) == 3) ? t[1]*3600 + t[2]*60 + t[3] : t[1]*60 + t[2] }
    /User time/ { u = $2 } /System time/ { s = $2 } /Maximum resident/ { r = $2 / 1024 }
    END { printf "%s\t%s\t%.3f\t%.3f\t%.1f\t%s\n", n, i, w, u + s, r, c }' "$tv" >> "$tsv"
}

for i in $(seq 1 "$runs"); do
  say "== run $i of $runs"
  time_run "validate" "$i" "$bin" validate "$rec" --out "$out/rep-stat"
  time_run "validate_track" "$i" "$bin" validate "$rec" --track-geometry "$track" \
    --chainage-start 37.3 --out "$out/rep-track"
  time_run "estimate_track" "$i" "$bin" estimate-track "$rec" --out "$est" --force
  time_run "validate_estimated" "$i" "$bin" validate "$rec" --track-geometry "$est" \
    --out "$out/rep-est"
done

say ""
printf '| run | wall s | CPU s | peak RSS MB |\n|---|---:|---:|---:|\n'
for n in validate validate_track estimate_track validate_estimated; do
  awk -F'\t' -v n="$n" '$1 == n { w[++k] = $3; c[k] = $4; r[k] = $5 }
    function med(a, m,   i, j, t) { for (i = 1; i <= m; i++) for (j = i + 1; j <= m; j++) if (a[j] < a[i]) { t = a[i]; a[i] = a[j]; a[j] = t }; return a[int((m + 1) / 2)] }
    END { printf "| %s | %.2f | %.2f | %.0f |\n", n, med(w, k), med(c, k), med(r, k) }' "$tsv"
done
say ""
grep -h "deterministic comparison\|deterministic verdict" "$out"/validate_track.1.out "$out"/validate_estimated.1.out >&2 || true
say "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), load $(cut -d' ' -f1-3 /proc/loadavg); bogieval $(cd "$repo" && git rev-parse --short HEAD 2>/dev/null || echo '?')"
