#!/usr/bin/env bash
# The deterministic route on long campaigns: peak memory and time against the recording's length.
#
#   benches/deterministic_long.sh [--hours "1 2 4"] [--runs N] [--no-build]
#
#   --hours LIST  campaign lengths in hours (default "1 2 4")
#   --runs N      repetitions of each run (default 1; the table shows the median)
#   --no-build    use target/release/bogieval as it is
#
# Each campaign is made once by `bogieval fixture` (zstd MCAP at 2048 Hz: the first half at 117
# km/h, a 10 s ramp, the rest at 137 km/h; accelerometer noise 0.05 m/s^2, drift and corrugation
# out of band, exact GPS speed, seed 11) with `--track-out` (its exact track, 0.25 m), and
# kept in ${BOGIEVAL_BENCH_CACHE:-$HOME/.cache/bogieval-bench}/deterministic-long/. The GPS speed
# is exact: with the 0.1 km/h of deterministic.sh the integrated chainage wanders enough over
# 2 h that one common offset no longer fits (peak correlation 0.485 at 2 h) and the comparison is
# refused before any sequence is simulated, which would time the wrong thing.
# Timed, each under /usr/bin/time -v:
#   validate REC --track-geometry TRACK --chainage-start 37.3   (both routes)
#   estimate-track REC --out EST
#   validate REC1 --track-geometry TRACK   (the first length's recording on each longer track:
#                                           what the geometry's own size costs)
# Prints a Markdown table (hours, median wall s, CPU s, peak RSS MB, and the RSS as a multiple
# of the first length's; for first_rec_on_track, hours is the track's) and the deterministic
# verdict lines.
# BOGIEVAL_BIN=PATH runs that binary instead (implies --no-build).
# Exit: 0 all runs finished (exit 0 or 1 of validate both count as finished); 1 a run failed;
# 2 usage or setup error.
set -euo pipefail

runs=1 build=1 hours="1 2 4"
while [ $# -gt 0 ]; do
  case "$1" in
    --hours) hours="${2:?--hours needs a list}"; shift ;;
    --runs) runs="${2:?--runs needs a number}"; shift ;;
    --no-build) build=0 ;;
    -h|--help) sed -n '2,27p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "deterministic_long.sh: unknown argument '$1' (try --help)" >&2; exit 2 ;;
  esac
  shift
done
case "$runs" in ''|*[!0-9]*|0) echo "deterministic_long.sh: --runs needs a positive integer, got '$runs'" >&2; exit 2 ;; esac
for h in $hours; do
  case "$h" in ''|*[!0-9]*|0) echo "deterministic_long.sh: --hours takes whole hours, got '$h'" >&2; exit 2 ;; esac
done

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cache="${BOGIEVAL_BENCH_CACHE:-$HOME/.cache/bogieval-bench}/deterministic-long"
bin="${BOGIEVAL_BIN:-$repo/target/release/bogieval}"
[ -n "${BOGIEVAL_BIN:-}" ] && build=0
say() { printf '%s\n' "$*" >&2; }
mkdir -p "$cache"
. "$repo/benches/common.sh"
ensure_bin deterministic_long.sh "$build" "$bin" "$repo"
ensure_gnu_time
# The key follows the generator's sources, not the binary, so that a before/after pair of
# binaries (BOGIEVAL_BIN) times the same files.
key_base="$(BOGIEVAL_BIN= fixture_key "$bin" "$repo")"

# campaign H: make the H-hour campaign and its track when missing or stale.
campaign() {
  local h="$1" t half
  t=$((h * 3600)); half=$((t / 2))
  local profile="0-$half:117,$half-$((half + 10)):117>137,$((half + 10))-$t:137"
  local rec="$cache/campaign-${h}h.mcap" track="$cache/campaign-${h}h.track.csv" key="$cache/campaign-${h}h.key"
  local want="$key_base $profile noise0.05 oob gps0 seed11"
  if [ ! -f "$rec" ] || [ ! -f "$track" ] || [ "$(cat "$key" 2>/dev/null)" != "$want" ]; then
    say "== making the ${h} h campaign and its track"
    "$bin" fixture --out "$rec" --track-out "$track" --profile "$profile" --seed 11 \
      --noise 0.05 --out-of-band --force >&2
    printf '%s' "$want" > "$key"
  fi
}

out="$cache/last-run"
rm -rf "$out"; mkdir -p "$out"
tsv="$out/runs.tsv"
printf 'name\thours\trun\twall_s\tcpu_s\trss_mb\texit\n' > "$tsv"

# time_run NAME HOURS RUN CMD...: one run under time -v; exit 0 or 1 counts as finished.
time_run() {
  local name="$1" h="$2" i="$3"; shift 3
  local tv="$out/$name.${h}h.$i.time" so="$out/$name.${h}h.$i.out"
  set +e
  /usr/bin/time -v "$@" > "$so" 2> "$tv"
  local code=$?
  set -e
  if [ "$code" -gt 1 ]; then
    say "deterministic_long.sh: $name ${h} h failed (exit $code):"; tail -5 "$tv" >&2; return 1
  fi
  awk -v n="$name" -v h="$h" -v i="$i" -v c="$code" -F': ' '
    /Elapsed \(wall clock\)/ { split($2, t, ":"); w = (length(t) == 3) ? t[1]*3600 + t[2]*60 + t[3] : t[1]*60 + t[2] }
    /User time/ { u = $2 } /System time/ { s = $2 } /Maximum resident/ { r = $2 / 1024 }
    END { printf "%s\t%s\t%s\t%.3f\t%.3f\t%.1f\t%s\n", n, h, i, w, u + s, r, c }' "$tv" >> "$tsv"
}

for h in $hours; do
  campaign "$h"
  rec="$cache/campaign-${h}h.mcap" track="$cache/campaign-${h}h.track.csv"
  for i in $(seq 1 "$runs"); do
    say "== ${h} h, run $i of $runs"
    time_run validate_track "$h" "$i" "$bin" validate "$rec" --track-geometry "$track" \
      --chainage-start 37.3 --out "$out/rep-${h}h"
    time_run estimate_track "$h" "$i" "$bin" estimate-track "$rec" --out "$out/est-${h}h.csv" --force
  done
done
first_h="${hours%% *}"
for h in $hours; do
  [ "$h" = "$first_h" ] && continue
  for i in $(seq 1 "$runs"); do
    say "== the ${first_h} h recording on the ${h} h track, run $i of $runs"
    time_run first_rec_on_track "$h" "$i" "$bin" validate "$cache/campaign-${first_h}h.mcap" \
      --track-geometry "$cache/campaign-${h}h.track.csv" --chainage-start 37.3 --out "$out/rep-x-${h}h"
  done
done

say ""
printf '| run | hours | wall s | CPU s | peak RSS MB | RSS / first |\n|---|---:|---:|---:|---:|---:|\n'
for n in validate_track estimate_track first_rec_on_track; do
  first=""
  # The first recording on a longer track is put against the first validate_track figure.
  [ "$n" = first_rec_on_track ] && first="$vt_first"
  for h in $hours; do
    [ "$n" = first_rec_on_track ] && [ "$h" = "$first_h" ] && continue
    line="$(awk -F'\t' -v n="$n" -v h="$h" '$1 == n && $2 == h { w[++k] = $4; c[k] = $5; r[k] = $6 }
      function med(a, m,   i, j, t) { for (i = 1; i <= m; i++) for (j = i + 1; j <= m; j++) if (a[j] < a[i]) { t = a[i]; a[i] = a[j]; a[j] = t }; return a[int((m + 1) / 2)] }
      END { printf "%.2f\t%.2f\t%.0f", med(w, k), med(c, k), med(r, k) }' "$tsv")"
    IFS=$'\t' read -r w c r <<< "$line"
    [ -z "$first" ] && first="$r"
    [ "$n" = validate_track ] && [ -z "${vt_first:-}" ] && vt_first="$r"
    printf '| %s | %s | %s | %s | %s | %s |\n' "$n" "$h" "$w" "$c" "$r" \
      "$(awk -v a="$r" -v b="$first" 'BEGIN { printf "%.2f", a / b }')"
  done
done
say ""
for h in $hours; do
  say "${h} h: $(grep -h "deterministic verdict" "$out/validate_track.${h}h.1.out" || echo '?')"
done
say "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), load $(cut -d' ' -f1-3 /proc/loadavg); bogieval $(cd "$repo" && git rev-parse --short HEAD 2>/dev/null || echo '?')"
