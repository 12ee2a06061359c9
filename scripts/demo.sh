#!/usr/bin/env bash
# Sets up, builds the release program and its web page, and runs the main job on
# real CMU data (scripts/demo-steps.sh): import every staged clip into a behaviour
# index, summarise it, query it with a clip and with the sample puppet take, export
# the best match as BVH, then measure retrieval with the simulated puppeteer on a
# sample of its behaviours (report and plot in build/demo/eval/). Ends by printing
# how to open the web UI.
# Usage: scripts/demo.sh [--quick]   (--quick: a small evaluation)
# Environment: PUPPETSEARCH_DATA (default ../shared/mocap beside the checkout).
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/setup.sh
cmake --preset release >/dev/null
cmake --build --preset release -j"$(nproc)" --target puppetsearch puppetsearch_web
data="${PUPPETSEARCH_DATA:-$(pwd)/../shared/mocap}"
scripts/demo-steps.sh "$@" build/release/src/cli/puppetsearch "$data" build/demo
