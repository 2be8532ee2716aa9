#!/usr/bin/env bash
# The README's main job: `rescan demo` on the built-in example.
#   scripts/example.sh [OUT_DIR]   (default: out/demo)
# Synthesises a small room scanned three times while furniture moves, segments every later scan
# inductively (pose proposal on Vulkan/lavapipe or the CPU kernels, arrangement optimisation, transfer,
# fusion), evaluates it beside the no-motion baseline and writes the report; about a minute on 2 cores.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="$root/build/rescan"
out="${1:-$root/out/demo}"
[ -x "$bin" ] || { echo "example: $bin not built; run scripts/setup.sh first" >&2; exit 1; }
set -x
"$bin" demo --out "$out"
