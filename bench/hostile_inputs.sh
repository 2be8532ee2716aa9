#!/usr/bin/env bash
# Every input of the hostile corpus (tests/hostile/corpus.py) through `rescan info`, `init`, `step` and
# `batch` (as step 0 and as step 1 of a one-scene dataset), and every corpus dataset through `batch`; prints
# the longest time and the largest peak memory per command, with the input that took them. Budget: no run
# over 10 s or 1 GB (docs/cli.md, "Hostile input"). A bench, not a test: the numbers depend on the machine.
#
#   bench/hostile_inputs.sh [path/to/rescan] [work folder]     (defaults: build/rescan, /tmp/rescan_hostile_bench)
#
# Per-run figures go to <work>/runs.tsv (command, input, exit code, seconds, peak KiB).
set -u
cd "$(dirname "$0")/.."
RESCAN=$(realpath "${1:-build/rescan}")
WORK=${2:-/tmp/rescan_hostile_bench}
rm -rf "$WORK" && mkdir -p "$WORK"
[ -x /usr/bin/time ] || { echo "needs /usr/bin/time (GNU time)" >&2; exit 2; }
python3 tests/hostile/corpus.py make --rescan "$RESCAN" --work "$WORK/corpus" || exit 2
M=$WORK/corpus/cases.json
field() { python3 -c 'import json,sys; v=json.load(open(sys.argv[1]))[sys.argv[2]]; print("\n".join(v) if isinstance(v, list) else v)' "$M" "$1"; }
mapfile -t PLYS < <(field plys)
mapfile -t DATASETS < <(field datasets)
STORE=$(field store)
GOOD0=$(field good0)
RUNS=$WORK/runs.tsv
: > "$RUNS"

# measure <command label> <input> <rescan arguments...>
measure() {
  local label=$1 input=$2
  shift 2
  /usr/bin/time -f "%e %M" -o "$WORK/time.txt" timeout 120 "$RESCAN" -q --device cpu "$@" > /dev/null 2> "$WORK/stderr.txt"
  local rc=$?
  local secs kib
  read -r secs kib < <(tail -n 1 "$WORK/time.txt")
  printf '%s\t%s\t%s\t%s\t%s\n' "$label" "$input" "$rc" "$secs" "$kib" >> "$RUNS"
}

# A one-scene dataset with `ply` as step `k` (the good first scan as step 0 otherwise).
dataset_with() {
  local ply=$1 k=$2 root=$WORK/ds
  rm -rf "$root" && mkdir -p "$root/s/gt_segmentation"
  echo s > "$root/scene_list.txt"
  if [ "$k" = 0 ]; then
    ln -s "$ply" "$root/s/gt_segmentation/s_0.ply"
    ln -s "$(dirname "$GOOD0")/good_1.ply" "$root/s/gt_segmentation/s_1.ply"
  else
    ln -s "$GOOD0" "$root/s/gt_segmentation/s_0.ply"
    ln -s "$ply" "$root/s/gt_segmentation/s_1.ply"
  fi
  echo "$root"
}

n=0
for ply in "${PLYS[@]}"; do
  n=$((n + 1))
  name=$(basename "$ply")
  measure info "$name" info "$ply"
  rm -rf "$WORK/o"; measure init "$name" init "$ply" --out "$WORK/o/store"
  rm -rf "$WORK/o"; measure step "$name" step --model "$STORE" --scan "$ply" --out "$WORK/o" --no-pictures
  rm -rf "$WORK/o"; measure "batch (as step 0)" "$name" batch "$(dataset_with "$ply" 0)" --out "$WORK/o" --no-pictures
  rm -rf "$WORK/o"; measure "batch (as step 1)" "$name" batch "$(dataset_with "$ply" 1)" --out "$WORK/o" --no-pictures
done
for ds in "${DATASETS[@]}"; do
  rm -rf "$WORK/o"; measure "batch (dataset)" "$(basename "$ds")" batch "$ds" --out "$WORK/o" --no-pictures
done

echo
echo "hostile inputs: ${#PLYS[@]} PLY files, ${#DATASETS[@]} datasets, $(wc -l < "$RUNS") runs; $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
awk -F'\t' '
  { c = $1; if (!(c in runs)) order[++k] = c; runs[c]++
    if ($4 + 0 > t[c] + 0 || !(c in t)) { t[c] = $4; ti[c] = $2 }
    if ($5 + 0 > m[c] + 0 || !(c in m)) { m[c] = $5; mi[c] = $2 }
    if ($3 == 124) hung[c]++
    if ($4 + 0 > T) { T = $4; TI = $1 " " $2 } if ($5 + 0 > MM) { MM = $5; MI = $1 " " $2 } }
  END {
    printf "%-20s %5s %9s  %-28s %10s  %-28s %s\n", "command", "runs", "longest", "input", "peak", "input", "timed out"
    for (i = 1; i <= k; i++) { c = order[i]
      printf "%-20s %5d %8.2fs  %-28s %7.0f MiB  %-28s %d\n", c, runs[c], t[c], ti[c], m[c] / 1024, mi[c], hung[c] }
    printf "\nlongest run %.2f s (%s), largest peak %.0f MiB (%s): %s\n", T, TI, MM / 1024, MI,
           (T <= 10 && MM <= 1048576) ? "within 10 s and 1 GB" : "OVER BUDGET"
  }' "$RUNS"
