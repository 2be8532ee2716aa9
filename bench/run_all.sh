#!/usr/bin/env bash
# Produces every number quoted in the README's accuracy and performance sections.
#   bench/run_all.sh [OUT_DIR]   (default: out/bench; needs a Release build in build/, ~5 minutes on 2 cores)
# Prints: synthetic benchmark generation time, the no-motion baseline's metrics on the paper preset,
# and the Google Benchmark tables for PLY IO and point processing.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="$root/build/rescan"
out="${1:-$root/out/bench}"
seed=1
[ -x "$bin" ] || { echo "run_all: $bin not built; run scripts/setup.sh first" >&2; exit 1; }
mkdir -p "$out"
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "commit:  $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)"
echo
timed() {  # timed LABEL CMD...: runs CMD quietly, prints wall seconds
  local label="$1"; shift
  local t0 ms
  t0=$(date +%s%N)
  "$@" >"$out/$label.log" 2>&1
  ms=$(( ($(date +%s%N) - t0) / 1000000 ))
  printf '  %-28s %5d.%01d s\n' "$label" $((ms / 1000)) $(((ms % 1000) / 100))
}
echo "== wall time (seed $seed)"
rm -rf "$out/tiny" "$out/paper" "$out/paper_baseline"
timed synth_tiny "$bin" synth --preset tiny --seed "$seed" --out "$out/tiny"
timed synth_paper "$bin" synth --preset paper --seed "$seed" --out "$out/paper"
timed baseline_static_paper "$bin" -q baseline static "$out/paper" --out "$out/paper_baseline"
timed eval_paper "$bin" -q eval "$out/paper" "$out/paper_baseline" --json "$out/paper_baseline_eval.json" --no-steps
echo
echo "== no-motion baseline on the paper preset (seed $seed): rescan eval $out/paper $out/paper_baseline"
sed -n '/^Overall/,/^$/p' "$out/eval_paper.log"
echo "== PLY IO (bench_ply)"
"$root/build/bench/bench_ply" --benchmark_min_time=0.5 2>/dev/null | sed -n '/^Benchmark/,$p'
echo
echo "== point processing (bench_points)"
"$root/build/bench/bench_points" 2>/dev/null | sed -n '/^Benchmark/,$p'
