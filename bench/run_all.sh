#!/usr/bin/env bash
# Produces every number quoted in the README's accuracy and performance sections, and checks the targets
# README "Accuracy" lists against them.
#   bench/run_all.sh [--quick] [OUT_DIR]    (default out/bench; needs a Release build in build/, or in
#                                            the folder RESCAN_BUILD names)
#   --quick   leave out the ablation (five more batches) and the Vulkan-kernel batch
# About 40 minutes on 2 cores (10 with --quick). Prints, in order: the machine; synthesis and baseline
# times; the pipeline on the paper preset with CPU kernels (metrics beside the no-motion baseline, mean
# time per stage and step) and with Vulkan kernels; the tiny preset for seeds 1-5; the ablation (the
# paper's Table 2); the targets, each PASS or FAIL; kernel, PLY IO and point-processing benchmarks.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${RESCAN_BUILD:-$root/build}"
bin="$build/rescan"
quick=0
if [ "${1:-}" = "--quick" ]; then quick=1; shift; fi
out="${1:-$root/out/bench}"
seed=1
[ -x "$bin" ] || { echo "run_all: $bin not built; run scripts/setup.sh first" >&2; exit 1; }
mkdir -p "$out"
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "commit:  $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)$(git -C "$root" diff --quiet 2>/dev/null || echo ' (modified)')"
echo "vulkan:  $(vulkaninfo --summary 2>/dev/null | grep -m1 deviceName | sed 's/.*= //' || true)"
echo
timed() {  # timed LABEL CMD...: runs CMD quietly (output in OUT/LABEL.log), prints wall seconds
  local label="$1"; shift
  local t0 ms
  t0=$(date +%s%N)
  "$@" >"$out/$label.log" 2>&1 || { echo "run_all: $label failed, see $out/$label.log" >&2; tail -5 "$out/$label.log" >&2; exit 1; }
  ms=$(( ($(date +%s%N) - t0) / 1000000 ))
  printf '  %-28s %6d.%01d s\n' "$label" $((ms / 1000)) $(((ms % 1000) / 100))
}
# row FILE NAME: the cells of the markdown table row whose first cell is NAME, '|' separated
row() { awk -F'|' -v n="$2" '{c=$2; gsub(/^ +| +$/, "", c)} c == n {print; exit}' "$1"; }
cell() { echo "$1" | awk -F'|' -v i="$2" '{c=$i; gsub(/[ *]/, "", c); print c}'; }
overall() {  # overall REPORT.md: our row and the baseline's
  sed -n '/^| method/,/^$/p' "$1" | head -4
}

echo "== wall time (seed $seed)"
rm -rf "$out/paper" "$out/paper_baseline" "$out"/tiny_*
timed synth_paper "$bin" synth --preset paper --seed "$seed" --out "$out/paper"
timed baseline_static_paper "$bin" -q baseline static "$out/paper" --out "$out/paper_baseline"
timed eval_baseline_paper "$bin" -q eval "$out/paper" "$out/paper_baseline" --no-steps
for s in 1 2 3 4 5; do timed "synth_tiny_seed$s" "$bin" -q synth --preset tiny --seed "$s" --out "$out/tiny_$s"; done
echo

paper_batch() {  # paper_batch DEVICE: the pipeline on the paper preset with that kernel device
  echo "== pipeline on the paper preset, $1 kernels: rescan --device $1 batch $out/paper --no-pictures --seed $seed"
  rm -rf "$out/run_paper_$1"
  timed "batch_paper_$1" "$bin" --device "$1" batch "$out/paper" --out "$out/run_paper_$1" --no-pictures --seed "$seed"
  overall "$out/run_paper_$1/report.md"
  echo
  sed -n '/^## Time/,$p' "$out/run_paper_$1/report.md" | tail -n +3
  echo
}
paper_batch cpu
if [ "$quick" = 0 ]; then paper_batch vulkan; fi

echo "== tiny preset, seeds 1-5: rescan --device cpu batch tiny_<s> --no-pictures --seed <s> (SL, AP50, IT, moved IT: ours / baseline)"
below=0
for s in 1 2 3 4 5; do
  rm -rf "$out/run_tiny_$s"
  "$bin" -q --device cpu batch "$out/tiny_$s" --out "$out/run_tiny_$s" --no-pictures --seed "$s" >"$out/batch_tiny_$s.log" 2>&1
  o=$(row "$out/run_tiny_$s/report.md" "**Rescan engine**"); b=$(row "$out/run_tiny_$s/report.md" "no-motion baseline")
  line="  seed $s:"
  for i in 3 4 7 8; do
    line="$line $(cell "$o" $i) / $(cell "$b" $i) "
    if [ "$i" != 8 ] && awk -v a="$(cell "$o" $i)" -v c="$(cell "$b" $i)" 'BEGIN{exit !(a+0 < c+0)}'; then below=$((below + 1)); fi
  done
  echo "$line"
done
echo

if [ "$quick" = 0 ]; then
  echo "== ablation (the paper's Table 2) on the paper preset: rescan --device cpu ablate $out/paper --seed $seed"
  rm -rf "$out/ablation"
  timed ablate_paper "$bin" --device cpu ablate "$out/paper" --out "$out/ablation" --seed "$seed"
  sed -n '/^| row | SL | AP50 | Instance Transfer | moved/,/^$/p' "$out/ablation/ablation.md"
fi

echo "== targets (README Accuracy; paper preset, seed $seed, CPU kernels)"
rep="$out/run_paper_cpu/report.md"
o=$(row "$rep" "**Rescan engine**"); b=$(row "$rep" "no-motion baseline")
check() {  # check LABEL VALUE OP BOUND
  if awk -v v="$2" -v t="$4" -v op="$3" 'BEGIN{exit !((op == ">=") ? (v+0 >= t+0) : (v+0 < t+0))}'; then r=PASS; else r=FAIL; fi
  printf '  %-4s %-52s %s (%s %s)\n' "$r" "$1" "$2" "$3" "$4"
}
check "Instance Transfer" "$(cell "$o" 7)" ">=" 0.80
check "Semantic Instance AP50 (nyu40)" "$(cell "$o" 4)" ">=" 0.85
check "Semantic Label (nyu40)" "$(cell "$o" 3)" ">=" 0.90
check "moved-object Instance Transfer" "$(cell "$o" 8)" ">=" 0.90
for i in 3 4 5 6 7; do check "paper preset: column $i at least the baseline's" "$(cell "$o" $i)" ">=" "$(cell "$b" $i)"; done
check "tiny seeds 1-5: whole-scan metrics below the baseline" "$below" "<" 1
step=$(row "$rep" "**step**" | awk -F'|' '{c=$3; gsub(/[ *]/, "", c); print c}')
check "mean inductive step, seconds (must be under 15)" "$step" "<" 15
if [ "$quick" = 0 ]; then
  full=$(row "$out/ablation/ablation.md" "full method")
  for r in "no coverage term" "no geometry term" "no intersection term" "no hysteresis term"; do
    check "ablation: IT of '$r' below the full method's" "$(cell "$(row "$out/ablation/ablation.md" "$r")" 5)" "<" "$(cell "$full" 5)"
  done
fi
echo

echo "== scoring and ICP kernels, CPU reference vs Vulkan (bench_score)"
"$build/bench/bench_score" --benchmark_filter='BM_(Score|IcpStep)(Cpu|Vulkan)/1000/' 2>/dev/null | sed -n '/^Benchmark/,$p'
echo
echo "== PLY IO (bench_ply)"
"$build/bench/bench_ply" --benchmark_min_time=0.5 2>/dev/null | sed -n '/^Benchmark/,$p'
echo
echo "== point processing (bench_points)"
"$build/bench/bench_points" 2>/dev/null | sed -n '/^Benchmark/,$p'
