#!/usr/bin/env bash
# Runs every test: the unit and real-data tests under AddressSanitizer and UBSan
# (the `dev` preset, clang), then each fuzz target of that same build for a bounded time.
# Environment: PUPPETSEARCH_DATA (default ../shared/mocap beside the checkout),
# FUZZ_SECONDS per fuzz target (default 6: eight targets; their seeds and regressions
# also replay in the unit tests; 0 skips fuzzing).
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/setup.sh
cmake --preset dev >/dev/null
cmake --build --preset dev -j"$(nproc)"
ctest --preset dev -j"$(nproc)" --timeout 600

fuzz_seconds="${FUZZ_SECONDS:-6}"
if [ "$fuzz_seconds" != "0" ]; then
  FUZZ_PRESET=dev scripts/fuzz.sh "$fuzz_seconds"  # the targets the dev build has made
fi
