#!/usr/bin/env bash
# Builds (installing missing packages first) and runs the whole test suite with ctest.
#   scripts/test.sh             Release build in build/, warnings as errors
#   scripts/test.sh --sanitize  ASan + UBSan build in build-asan/
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
if [ "${1:-}" = "--sanitize" ]; then
  dir="$root/build-asan"
  bash "$here/setup.sh" --sanitize --build-dir "$dir" -- -DRESCAN_WERROR=ON
  export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
else
  dir="$root/build"
  bash "$here/setup.sh" --build-dir "$dir" -- -DRESCAN_WERROR=ON
fi
# Pin Vulkan to lavapipe so GPU tests run the same on every CPU machine.
export VK_ICD_FILENAMES="${VK_ICD_FILENAMES:-/usr/share/vulkan/icd.d/lvp_icd.x86_64.json}"
cd "$dir"
ctest --output-on-failure -j "$(nproc 2>/dev/null || echo 2)" --timeout 600
