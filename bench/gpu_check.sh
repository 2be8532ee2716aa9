#!/usr/bin/env bash
# The check for a machine with a GPU, in one prepared script: the GPU, kernel and renderer tests with the
# GPU's Vulkan device selected, the device's peak, the kernel and renderer benchmarks, and one batch with
# `--device vulkan`, on the GPU and on lavapipe (the CPU's Vulkan), with the kernel times side by side.
#   bench/gpu_check.sh [--quick] [--gpu NAME] [OUT_DIR]     (default out/gpu_check; needs a Release build in
#                                                            build/, or in the folder RESCAN_BUILD names)
#   --gpu NAME      a part of the GPU's Vulkan device name (default: nvidia; case does not matter)
#   --require-gpu   exit 1 when no device matches NAME (default: go on with lavapipe alone, as CI does so
#                   that the script cannot rot on machines without a GPU)
#   --quick         the tiny preset's batch instead of two cluttered rooms, the smaller benchmarks only
#                   (what CI runs, as the ctest BenchGpuCheck)
# Devices are chosen with RESCAN_VK_DEVICE (engine/gpu/context.cpp: the first device whose name contains it).
# A few minutes with a GPU and 16 cores; with --quick on 2 cores and lavapipe alone about 2 minutes.
# Exit status: 0 when every test and batch passed on every device, 1 otherwise.
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${RESCAN_BUILD:-$root/build}"
bin="$build/rescan"
gpu=nvidia quick=0 require=0 out=""
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) quick=1 ;;
    --require-gpu) require=1 ;;
    --gpu) gpu="${2:?--gpu needs a name}"; shift ;;
    -h|--help) sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "gpu_check: unknown option $1" >&2; exit 2 ;;
    *) out="$1" ;;
  esac
  shift
done
out="${out:-$root/out/gpu_check}"
for f in "$bin" "$build/bench/bench_peak" "$build/bench/bench_score" "$build/bench/bench_render"; do
  [ -x "$f" ] || { echo "gpu_check: $f not built; run scripts/setup.sh first" >&2; exit 1; }
done
mkdir -p "$out"
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')"
echo "commit:  $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)"
[ -n "$(command -v nvidia-smi)" ] && nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader | sed 's/^/nvidia:  /'

names="$(vulkaninfo --summary 2>/dev/null | sed -n 's/^[[:space:]]*deviceName[[:space:]]*=[[:space:]]*//p' | paste -sd, - | sed 's/,/, /g')"
echo "vulkan:  ${names:-none found}"
devices=()
if echo "$names" | grep -qi -- "$gpu"; then devices+=("$gpu"); else
  echo "gpu_check: no Vulkan device matches '$gpu'$([ "$require" = 1 ] && echo '' || echo '; lavapipe alone')" >&2
  [ "$require" = 1 ] && exit 1
fi
echo "$names" | grep -qi llvmpipe && devices+=(llvmpipe)
[ ${#devices[@]} -gt 0 ] || { echo "gpu_check: no Vulkan device at all" >&2; exit 1; }

status=0
if [ "$quick" = 1 ]; then
  preset=(--preset tiny --seed 1) min_time=0.05 score_filter='Vulkan/.*/2000/' render_filter='EmptyFrame|Triangles1M|Points1M/1/'
  peak_filter='/(1024|65536)/'
else
  preset=(--preset cluttered --seed 1 --scenes 2) min_time=0.5 score_filter='Vulkan' render_filter='.' peak_filter='.'
fi
data="$out/${preset[1]}-data"
[ -f "$data/scene_list.txt" ] || "$bin" -q synth "${preset[@]}" --out "$data" >"$out/synth.log" 2>&1 ||
  { echo "gpu_check: synth failed, see $out/synth.log" >&2; exit 1; }

for dev in "${devices[@]}"; do
  d="$out/$dev"
  mkdir -p "$d"
  export RESCAN_VK_DEVICE="$dev"
  echo
  echo "== $dev"
  # Tests that run Vulkan: the context, the kernels against their CPU references, the renderer.
  if (cd "$build" && ctest -R '^(Gpu|IcpStep|ScorePoses|Renderer|StepPictures|ContactSheet)' --output-on-failure >"$d/ctest.log" 2>&1); then
    echo "  tests:  $(grep -m1 'tests passed' "$d/ctest.log")"
  else
    echo "  tests:  FAILED, see $d/ctest.log"; grep -E '\(Failed\)|\*\*\*' "$d/ctest.log" | head -10 | sed 's/^/    /'; status=1
  fi
  "$build/bench/bench_peak" --benchmark_filter="$peak_filter" --benchmark_min_time="$min_time" --benchmark_format=csv \
    >"$d/bench_peak.csv" 2>"$d/bench_peak.log" || { echo "  bench_peak FAILED, see $d/bench_peak.log"; status=1; }
  "$build/bench/bench_score" --benchmark_filter="$score_filter" --benchmark_min_time="$min_time" --benchmark_format=csv \
    >"$d/bench_score.csv" 2>"$d/bench_score.log" || { echo "  bench_score FAILED, see $d/bench_score.log"; status=1; }
  "$build/bench/bench_render" --benchmark_filter="$render_filter" --benchmark_min_time="$min_time" --benchmark_format=csv \
    >"$d/bench_render.csv" 2>"$d/bench_render.log" || { echo "  bench_render FAILED, see $d/bench_render.log"; status=1; }
  rm -rf "$d/batch"
  t0=$(date +%s%N)
  if "$bin" --device vulkan batch "$data" --out "$d/batch" --jobs 1 >"$d/batch.log" 2>&1; then
    ms=$(( ($(date +%s%N) - t0) / 1000000 ))
    echo "  batch:  $((ms / 1000)).$(((ms % 1000) / 100)) s wall"
    python3 - "$d/batch" <<'PY'
import collections, glob, json, sys
recs = [json.load(open(f)) for f in sorted(glob.glob(sys.argv[1] + '/*/steps/*.json'))]
if recs:
    stages = collections.defaultdict(float)
    for r in recs:
        for st in r.get('stages', []): stages[st['stage']] += st['seconds'] / len(recs)
    print(f"    {', '.join(sorted(set(r['device'] for r in recs)))}: {len(recs)} steps, mean step "
          f"{sum(r['seconds'] for r in recs) / len(recs):.2f} s (" + ", ".join(f"{k} {v:.2f}" for k, v in stages.items()) + ")")
PY
    sed -n '/^| method/,/^$/p' "$d/batch/report.md" | head -4 | sed 's/^/    /'
  else
    echo "  batch:  FAILED, see $d/batch.log"; tail -3 "$d/batch.log" | sed 's/^/    /'; status=1
  fi
done
unset RESCAN_VK_DEVICE

# Kernel and renderer times side by side (real time, milliseconds per iteration).
echo
python3 - "$out" "${devices[@]}" <<'EOF'
import csv, sys, os
out, devices = sys.argv[1], sys.argv[2:]
def times(path, peak):
    rows = {}
    if not os.path.exists(path): return rows
    lines = open(path).read().splitlines()
    start = next((i for i, l in enumerate(lines) if l.startswith('name,')), None)
    if start is None: return rows
    for r in csv.DictReader(lines[start:]):
        if r.get('error_occurred') == 'true' or not r.get('real_time'): continue
        scale = {'ns': 1e-6, 'us': 1e-3, 'ms': 1.0, 's': 1e3}.get(r.get('time_unit', 'ns'), 1e-6)
        rows[r['name']] = float(r['best_GFLOP_per_s']) if peak else float(r['real_time']) * scale
    return rows
for bench in ('bench_peak', 'bench_score', 'bench_render'):
    peak = bench == 'bench_peak'
    per = [times(os.path.join(out, d, bench + '.csv'), peak) for d in devices]
    names = sorted(set().union(*per), key=lambda n: next(i for i, p in enumerate(per) if n in p) * 1000 + list(next(p for p in per if n in p)).index(n))
    print(f"{bench} ({'GFLOP/s, best dispatch' if peak else 'ms per iteration'})")
    print("  " + f"{'benchmark':44s}" + "".join(f"{d:>12s}" for d in devices) + ("   speed-up" if len(devices) == 2 else ""))
    for n in names:
        v = [p.get(n) for p in per]
        cells = "".join(f"{x:12.3f}" if x is not None else f"{'-':>12s}" for x in v)
        ratio = f"   {(v[0] / v[1] if peak else v[1] / v[0]):8.1f}x" if len(v) == 2 and v[0] and v[1] else ""
        print(f"  {n:44s}{cells}{ratio}")
EOF
echo
[ "$status" = 0 ] && echo "gpu_check: all passed" || echo "gpu_check: FAILURES above"
exit "$status"
