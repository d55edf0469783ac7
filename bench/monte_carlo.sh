#!/usr/bin/env bash
# The Monte Carlo of the navigator over many seeds of the default scenario
# (`magvis demo --runs N --fixes stand-in`: the simulator's position fixes
# instead of the vision pipeline, which costs ten times more): per aiding lane the RMS DRMS against the CRLB, the
# ANEES against its 95 % interval, the distribution over the runs of the DRMS,
# of each run's mean NEES and of its largest epoch NEES (p50 / p95 / max), and
# the divergences: runs with an epoch NEES above 100 x chi-square(dof, 97.5 %)
# or a covariance that was not positive definite at an evaluated epoch.
# Exits 1 if any run diverged.
#
#   bench/monte_carlo.sh [RUNS [DURATION_S [JOBS]]]
#     RUNS        seeds 1 .. RUNS (default 1000)
#     DURATION_S  flight time of each run (default 3600: the whole scenario)
#     JOBS        processes in parallel (default 2), each flying a part of PART
#                 seeds (default 50); the parts' figures are merged
#   environment:
#     MAGVIS  the magvis binary (default: build/apps/magvis/magvis of this tree)
#     OUT     folder for the runs' outputs (default: a temporary one, removed);
#             given again, the parts already flown there are kept (resume)
#     PART    seeds per part at least (default 50)
#
# Each part writes OUT/part-K/montecarlo.json; the merged figures are
# OUT/montecarlo-merged.json (jq). The ANEES over all runs needs every run's
# epoch NEES, so the merged file gives the ANEES of each part beside the
# per-run distributions, which merge exactly; the ANEES over all runs is
# their runs-weighted mean (exact: the parts share their epochs), with the
# 95 % interval chi-square(9 M, 0.025 / 0.975) / M for M runs (Wilson-Hilferty;
# 9 NEES degrees of freedom).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
runs="${1:-1000}"
duration="${2:-3600}"
jobs="${3:-2}"
part="${PART:-50}"
magvis="${MAGVIS:-$here/build/apps/magvis/magvis}"
if [[ "$runs" == "-h" || "$runs" == "--help" ]]; then
  sed -n '2,22p' "$0" | sed 's/^# \{0,1\}//'
  exit 0
fi
command -v jq >/dev/null || { echo "monte_carlo.sh: needs jq (Debian package jq)" >&2; exit 2; }
[[ -x "$magvis" ]] || { echo "monte_carlo.sh: no magvis binary at $magvis (build first, or set MAGVIS)" >&2; exit 2; }
out="${OUT:-}"
if [[ -z "$out" ]]; then
  out="$(mktemp -d /tmp/magvis_mc.XXXXXX)"
  trap 'rm -rf "$out"' EXIT
fi
mkdir -p "$out"
start=$(date +%s)
# Parts of PART seeds, JOBS at a time; a part whose montecarlo.json exists
# (a run resumed with the same OUT) is not flown again.
# (every part has at least PART seeds and at most 2 PART - 1: a part of one
# seed writes no montecarlo.json)
(( runs >= 2 && part >= 2 )) || { echo "monte_carlo.sh: RUNS and PART must be at least 2" >&2; exit 2; }
nparts=$(( runs / part > 0 ? runs / part : 1 ))
base=$(( runs / nparts ))
extra=$(( runs % nparts ))
run_part() {
  local k=$1
  local first=$(( 1 + k * base + (k < extra ? k : extra) ))
  local n=$(( base + (k < extra ? 1 : 0) ))
  [[ -s "$out/part-$k/montecarlo.json" ]] && return 0
  "$magvis" demo -o "$out/part-$k" --seed "$first" --runs "$n" --duration "$duration" --fixes stand-in --no-report \
    > "$out/part-$k.log" 2>&1 || { echo "monte_carlo.sh: part $k (seeds $first..$(( first + n - 1 ))) failed:" >&2;
                                   tail -n 5 "$out/part-$k.log" >&2; return 1; }
}
status=0
running=0
for ((k = 0; k < nparts; ++k)); do
  run_part "$k" &
  running=$(( running + 1 ))
  if (( running >= jobs )); then
    wait -n || status=1
    running=$(( running - 1 ))
  fi
done
while (( running > 0 )); do
  wait -n || status=1
  running=$(( running - 1 ))
done
(( status == 0 )) || exit 1
wall=$(( $(date +%s) - start ))

jq -s '
  def pct(p): sort | if length == 0 then null else .[((length - 1) * p | floor)] as $lo
    | .[((length - 1) * p | ceil)] as $hi | $lo + ($hi - $lo) * (((length - 1) * p) - ((length - 1) * p | floor)) end;
  . as $parts
  | ($parts | map(.runs) | add) as $runs
  | 9 as $dof
  | def wh(k; z): (1 - 2 / (9 * k) + z * ((2 / (9 * k)) | sqrt)) as $c | k * $c * $c * $c;
  {runs: $runs,
     anees_bounds: [wh($dof * $runs; -1.959964) / $runs, wh($dof * $runs; 1.959964) / $runs],
     nees_divergence_threshold: $parts[0].nees_divergence_threshold,
     lanes: ([$parts[0] | to_entries[] | select(.value | type == "object" and has("drms_m")) | .key]
       | map(. as $k | {key: $k,
           drms_m: ([$parts[] | .[$k].drms_per_seed_m[] | . * .] | add / length | sqrt),
           crlb_drms_m: ([$parts[] | .[$k].crlb_drms_m] | if all(. != null) then (map(. * .) | add / length | sqrt) else null end),
           drms_per_run_m: ([$parts[] | .[$k].drms_per_seed_m[]] | {p50: pct(0.5), p95: pct(0.95), max: max}),
           nees_mean_per_run: ([$parts[] | .[$k].nees_mean_per_seed[]] | {p50: pct(0.5), p95: pct(0.95), max: max}),
           nees_max_per_run: ([$parts[] | .[$k].nees_max_per_seed[]] | {p50: pct(0.5), p95: pct(0.95), max: max}),
           anees_per_part: [$parts[] | {runs: .runs, anees: .[$k].anees_mean, bounds: .anees_bounds,
                                        inside: .[$k].anees_fraction_inside}],
           anees: ([$parts[] | .runs * .[$k].anees_mean] | add / $runs),
           divergences: ([$parts[] | .[$k].divergences] | add),
           runs_nees_over_threshold: ([$parts[] | .[$k].runs_nees_over_threshold] | add),
           runs_covariance_not_positive_definite: ([$parts[] | .[$k].runs_covariance_not_positive_definite] | add)}))}
' "$out"/part-*/montecarlo.json > "$out/montecarlo-merged.json"

echo "Monte Carlo: $runs seeds of the default scenario, ${duration} s each, $nparts parts of $base to $(( base + (extra > 0) )) seeds, $jobs at a time, ${wall} s of wall time"
jq -r '(.anees_bounds | map(. * 1000 | round / 1000)) as $b | .lanes[] | "\(.key): DRMS \(.drms_m * 100 | round / 100) m (CRLB \(if .crlb_drms_m then (.crlb_drms_m * 100 | round / 100 | tostring) else "-" end) m); per run DRMS p50 \(.drms_per_run_m.p50 * 100 | round / 100) p95 \(.drms_per_run_m.p95 * 100 | round / 100) max \(.drms_per_run_m.max * 100 | round / 100) m; mean NEES p50 \(.nees_mean_per_run.p50 * 100 | round / 100) p95 \(.nees_mean_per_run.p95 * 100 | round / 100) max \(.nees_mean_per_run.max * 100 | round / 100); largest epoch NEES p50 \(.nees_max_per_run.p50 | round) p95 \(.nees_max_per_run.p95 | round) max \(.nees_max_per_run.max | round); ANEES \(.anees * 1000 | round / 1000) (95 % interval for all runs \($b)); ANEES per part \([.anees_per_part[] | (.anees * 100 | round / 100)]); divergences \(.divergences) (NEES \(.runs_nees_over_threshold), covariance \(.runs_covariance_not_positive_definite))"' \
  "$out/montecarlo-merged.json"
echo "divergence threshold: an epoch NEES above $(jq '.nees_divergence_threshold' "$out/montecarlo-merged.json")"
[[ -n "${OUT:-}" ]] && echo "figures: $out/montecarlo-merged.json"
total=$(jq '[.lanes[].divergences] | add' "$out/montecarlo-merged.json")
(( total == 0 )) || { echo "monte_carlo.sh: $total divergent runs" >&2; exit 1; }
