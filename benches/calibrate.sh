#!/usr/bin/env bash
# bogieval calibrate on 20 min campaigns made by the model with a perturbed vehicle: recovery of
# the truth, interval coverage, the verdict before and after, and the time a fit takes.
#
#   benches/calibrate.sh [--runs N] [--no-build]
#
#   --runs N    repetitions of each calibrate run (default 3; the table shows the median)
#   --no-build  use target/release/bogieval as it is
#
# Campaigns (20 min each: 5 min at 100, 120, 140 and 160 km/h, 10 s ramps, zstd MCAP, about
# 20 MB) are made once with `bogieval --config PERTURBED fixture` and kept in
#   ${BOGIEVAL_BENCH_CACHE:-$HOME/.cache/bogieval-bench}/calibrate
# Scenarios (truth = the perturbed config; every fit starts from the default config):
#   kc    primary stiffness x1.3 and damping x0.7      fit k_b,c_b        (the 2-parameter timing)
#   mb    bogie mass x1.1                              fit m_b,a_track
#   kr    track stiffness x0.5                         fit k_r,a_track
#   all4  all four at once                             fit k_b,c_b,m_b,k_r,k_H,a_track
# Needs python3 (JSON) and GNU time (installed with apt-get when missing).
# Exit: 0 every run finished; 1 a run failed; 2 usage or setup error.
set -euo pipefail

runs=3 build=1
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs="${2:?--runs needs a number}"; shift ;;
    --no-build) build=0 ;;
    -h|--help) sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "calibrate.sh: unknown argument '$1' (try --help)" >&2; exit 2 ;;
  esac
  shift
done
case "$runs" in ''|*[!0-9]*|0) echo "calibrate.sh: --runs needs a positive integer" >&2; exit 2 ;; esac

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="$repo/target/release/bogieval"
cache="${BOGIEVAL_BENCH_CACHE:-$HOME/.cache/bogieval-bench}/calibrate"
mkdir -p "$cache"
say() { printf '%s\n' "$*" >&2; }
. "$repo/benches/common.sh"
ensure_bin calibrate.sh "$build" "$bin" "$repo"
command -v python3 >/dev/null || { say "calibrate.sh: python3 is needed to read the JSON"; exit 2; }
ensure_gnu_time

profile='0-300:100,300-310:100>120,310-600:120,600-610:120>140,610-900:140,900-910:140>160,910-1200:160'
kb=800800.0 cb=6335.0 mb=2970.0 kr=35000000.0
declare -A cfg params seed
cfg[kc]="suspension_stiffness_n_per_m = $kb
suspension_damping_n_s_per_m = $cb"
cfg[mb]="bogie_mass_kg = $mb"
cfg[kr]="rail_stiffness_n_per_m = $kr"
cfg[all4]="${cfg[kc]}
${cfg[mb]}
${cfg[kr]}"
params[kc]=k_b,c_b
params[mb]=m_b,a_track
params[kr]=k_r,a_track
params[all4]=k_b,c_b,m_b,k_r,k_H,a_track
seed[kc]=22 seed[mb]=25 seed[kr]=23 seed[all4]=21

for s in kc mb kr all4; do
  printf '[vehicle]\n%s\n' "${cfg[$s]}" > "$cache/$s.toml"
  if [ ! -s "$cache/$s.mcap" ]; then
    say "== making the $s campaign"
    "$bin" --config "$cache/$s.toml" fixture --profile "$profile" --seed "${seed[$s]}" \
      --out "$cache/$s.mcap" --force >&2
  fi
done

median() { sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
status=0
printf '| scenario | parameter | truth | fitted | error | 95 %% interval | covers | wall s | CPU s | default validate | fitted validate |\n'
printf '|---|---|---:|---:|---:|---|---|---:|---:|---|---|\n'
for s in kc mb kr all4; do
  walls=() cpus=()
  for r in $(seq "$runs"); do
    if ! /usr/bin/time -v -o "$cache/$s.time" "$bin" calibrate "$cache/$s.mcap" \
        --params "${params[$s]}" --format json --out "$cache/$s.fitted.toml" --force \
        > "$cache/$s.fit.json" 2> "$cache/$s.err"; then
      say "calibrate $s failed: $(cat "$cache/$s.err")"; status=1; continue 2
    fi
    walls+=("$(python3 -c 'import sys; t=[l.split(": ",1)[1] for l in open(sys.argv[1]) if "Elapsed (wall" in l][0].strip().split(":"); print(sum(float(x)*60**i for i,x in enumerate(reversed(t))))' "$cache/$s.time")")
    cpus+=("$(awk -F': ' '/User time|System time/ {s+=$2} END {print s}' "$cache/$s.time")")
  done
  wall=$(printf '%s\n' "${walls[@]}" | median) cpu=$(printf '%s\n' "${cpus[@]}" | median)
  "$bin" validate "$cache/$s.mcap" --out "$cache/$s.rep-default" >/dev/null 2>&1 && d=0 || d=$?
  "$bin" --config "$cache/$s.fitted.toml" validate "$cache/$s.mcap" --out "$cache/$s.rep-fitted" >/dev/null 2>&1 && f=0 || f=$?
  word() { case "$1" in 0) echo "pass (0)" ;; 1) echo "FAIL (1)" ;; *) echo "exit $1" ;; esac; }
  python3 - "$cache/$s.fit.json" "$s" "$wall" "$cpu" "$(word $d)" "$(word $f)" <<'EOF'
import json, sys
fit = json.load(open(sys.argv[1]))
s, wall, cpu, d, f = sys.argv[2:]
truth = {"vehicle.suspension_stiffness_n_per_m": 800800.0, "vehicle.suspension_damping_n_s_per_m": 6335.0,
         "vehicle.bogie_mass_kg": 2970.0, "vehicle.rail_stiffness_n_per_m": 35e6}
first = True
for p in fit["params"]:
    o = p["outcome"]
    t = truth.get(p["key"])
    cells = [s if first else "", p["symbol"]]
    if o["status"] == "fitted":
        v, (lo, hi) = o["value"], o["ci95"]
        if t is None:
            t_txt, err, cov = ("1 (fixture's level)" if p["symbol"] == "a_track" else "-"), "", ""
            if p["symbol"] == "a_track":
                err, cov = f"{100*(v-1):+.1f} %", "yes" if lo <= 1 <= hi else "no"
        else:
            t_txt, err, cov = f"{t:.6g}", f"{100*(v/t-1):+.2f} %", "yes" if lo <= t <= hi else "no"
        cells += [t_txt, f"{v:.6g}", err, f"[{lo:.6g}, {hi:.6g}]", cov]
    else:
        cells += [f"{t:.6g}" if t else "default", "not identifiable", "", "", ""]
    cells += [wall if first else "", cpu if first else "", d if first else "", f if first else ""]
    print("| " + " | ".join(cells) + " |")
    first = False
EOF
done
say ""
say "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), load average $(cut -d' ' -f1-3 /proc/loadavg)"
say "bogieval: $(cd "$repo" && git rev-parse --short HEAD 2>/dev/null || echo unknown), runs: $runs"
exit "$status"
