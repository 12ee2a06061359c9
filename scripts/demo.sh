#!/usr/bin/env bash
# Sets up, builds the release program and runs the main job on real CMU data:
# import every staged clip into a behaviour index, summarise it, query it with a
# clip, then measure retrieval with the simulated puppeteer on a sample of its
# behaviours (report and plot in build/demo/eval/).
# Environment: PUPPETSEARCH_DATA (default ../shared/mocap beside the checkout).
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/setup.sh
cmake --preset release >/dev/null
cmake --build --preset release -j"$(nproc)" --target puppetsearch
ps=build/release/src/cli/puppetsearch
data="${PUPPETSEARCH_DATA:-$(pwd)/../shared/mocap}"
mkdir -p build/demo
$ps info cmu/asf-amc/14/14_06.amc
$ps import --db build/demo/cmu.db "$data/cmu" --descriptions "$data/cmu/index.tsv"
$ps stats --db build/demo/cmu.db
$ps behaviors --db build/demo/cmu.db | head -n 10
$ps query --db build/demo/cmu.db --example cmu/asf-amc/14/14_06.amc --range 600:960 --top 5
$ps eval --db build/demo/cmu.db --targets 60 -o build/demo/eval
