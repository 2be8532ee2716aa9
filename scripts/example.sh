#!/usr/bin/env bash
# The README's main job until `rescan demo` exists: the tool at work on a small example it makes itself.
#   scripts/example.sh [OUT_DIR]   (default: out/example)
# 1. rescan synth: a synthetic room scanned three times while furniture moves (seconds);
# 2. rescan info: what the first scan holds;
# 3. rescan init: the temporal model from the segmented first scan;
# 4. rescan baseline static + rescan eval: the no-motion baseline, scored with the paper's metrics.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="$root/build/rescan"
out="${1:-$root/out/example}"
[ -x "$bin" ] || { echo "example: $bin not built; run scripts/setup.sh first" >&2; exit 1; }
set -x
"$bin" synth --preset tiny --seed 1 --out "$out/data"
scene="$(head -n 1 "$out/data/scene_list.txt")"
"$bin" info "$out/data/$scene/gt_segmentation/${scene}_0.ply"
"$bin" init "$out/data/$scene/gt_segmentation/${scene}_0.ply" --out "$out/model"
"$bin" baseline static "$out/data" --out "$out/baseline"
"$bin" eval "$out/data" "$out/baseline" --json "$out/baseline_eval.json"
{ set +x; } 2>/dev/null
echo "example: outputs in $out (data/, model/, baseline/, baseline_eval.json)" >&2
