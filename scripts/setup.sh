#!/usr/bin/env bash
# Installs the Debian packages the project needs when they are missing (as root, non-interactive),
# then configures and builds a Release build in build/ (the `rescan` binary is build/rescan).
#   scripts/setup.sh [--deps-only] [--build-dir DIR] [--sanitize] [-- extra cmake args]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
build_dir="$root/build"
deps_only=0
sanitize=0
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --deps-only) deps_only=1 ;;
    --build-dir) build_dir="$2"; shift ;;
    --sanitize) sanitize=1 ;;
    --) shift; extra=("$@"); break ;;
    -h|--help) sed -n '2,4p' "$0"; exit 0 ;;
    *) echo "setup.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done

mapfile -t wanted < <(grep -v '^\s*#' "$here/packages.txt" | grep -v '^\s*$')
missing=()
for p in "${wanted[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then missing+=("$p"); fi
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${#missing[@]} missing package(s): ${missing[*]}" >&2
  sudo=""
  if [ "$(id -u)" != 0 ]; then
    if command -v sudo >/dev/null; then sudo="sudo"; else echo "setup: run as root to install packages" >&2; exit 1; fi
  fi
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -q >&2
  $sudo apt-get install -y -q --no-install-recommends "${missing[@]}" >&2
else
  echo "setup: all ${#wanted[@]} packages present" >&2
fi
[ "$deps_only" = 1 ] && exit 0

jobs="$(nproc 2>/dev/null || echo 2)"
type=Release
flags=()
if [ "$sanitize" = 1 ]; then type=RelWithDebInfo; flags+=(-DRESCAN_SANITIZE=ON -DRESCAN_BUILD_BENCH=OFF); fi
# ccache (when installed) makes rebuilds, clean clones and sibling worktrees reuse earlier compiles;
# CCACHE_BASEDIR keeps the cache keys free of the checkout's absolute path.
if command -v ccache >/dev/null; then
  flags+=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$root}"
fi
echo "setup: configuring $type build in $build_dir" >&2
cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE="$type" "${flags[@]}" "${extra[@]}" >&2
echo "setup: building with $jobs jobs" >&2
cmake --build "$build_dir" -j "$jobs" >&2
echo "setup: done; the tool is $build_dir/rescan" >&2
