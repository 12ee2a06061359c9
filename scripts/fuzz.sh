#!/usr/bin/env bash
# Builds the libFuzzer targets (preset `fuzz`, clang + ASan + UBSan; FUZZ_PRESET=dev
# uses the dev build's, which scripts/test.sh has just built) and runs each
# for SECONDS_PER_TARGET seconds (default 20). Crashing inputs land in
# fuzz/regressions/<target>/ (replayed by tests/io/fuzz_regressions_test.cpp); the
# exit status is non-zero if any target crashed, timed out or ran out of memory.
#
# Inputs already in fuzz/regressions/<target>/ are replayed first, each once.
# Corpus: build/fuzz/corpus/<target>/ (kept between runs so coverage accumulates),
# started from fuzz/seeds/<target>/ plus a few small real files from the data folder
# (${PUPPETSEARCH_DATA:-<repo>/../shared/mocap}), cut short so each run is fast.
set -euo pipefail

seconds="${1:-20}"
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -lt 1 ]; then
  echo "usage: $0 [SECONDS_PER_TARGET]" >&2
  exit 2
fi
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
data="${PUPPETSEARCH_DATA:-$repo/../shared/mocap}"
preset="${FUZZ_PRESET:-fuzz}"
build="$repo/build/$preset"
# fuzz_assimp is not in the timed run: it finds crashes inside Debian's assimp 5.2.5
# itself within a minute (fuzz/README.md), which would fail every run. Run it by hand.
targets=(bvh asf amc frames take descriptions index_rows json_bodies)
cd "$repo"

echo "== building fuzz targets (preset $preset)"
mkdir -p "$build"
if ! { cmake --preset "$preset" && cmake --build --preset "$preset" -j2 --target "${targets[@]/#/fuzz_}"; } \
     >"$build/fuzz-build.log" 2>&1; then
  tail -40 "$build/fuzz-build.log" >&2
  echo "fuzz build failed (log: $build/fuzz-build.log)" >&2
  exit 1
fi

corpus="$build/corpus"
for t in "${targets[@]}"; do mkdir -p "$corpus/$t" "$repo/fuzz/regressions/$t"; done

# Real seeds, staged at run time (never committed). BVH: the three smallest files,
# cut to their first 20 frames (Frames: rewritten) so they stay under -max_len.
# `sed -n 1,Np`, not `head -N`: head's early exit can kill sort with SIGPIPE, which
# pipefail turns into a failed run (seen once: exit 141).
if [ -d "$data/cmu" ]; then
  find "$data/cmu" -name '*.bvh' -printf '%s %p\n' | sort -n | sed -n 1,3p | while read -r _ path; do
    awk 'BEGIN { n = 20 } /^Frames:/ { print "Frames: " n; next }
         motion && ++k > n { exit } { print } /^Frame Time:/ { motion = 1 }' \
      "$path" >"$corpus/bvh/real_$(basename "$path")"
  done
  if [ -f "$data/cmu/asf-amc/02/02.asf" ]; then
    cp "$data/cmu/asf-amc/02/02.asf" "$corpus/asf/real_02.asf"
  fi
  # AMC: subject 02's two smallest trials, cut before the last frame that starts
  # within the first 2000 lines (whole frames only; the fuzz skeleton has CMU's bones).
  find "$data/cmu/asf-amc/02" -name '*.amc' -printf '%s %p\n' 2>/dev/null | sort -n | sed -n 1,2p |
    while read -r _ path; do
      awk 'NR > 2000 { exit } /^[0-9]+[ \t\r]*$/ { if (NR > 1) { printf "%s", buf } buf = "" }
           { buf = buf $0 "\n" } END { }' "$path" >"$corpus/amc/real_$(basename "$path")"
    done
else
  echo "warning: no data folder at $data; fuzzing from fuzz/seeds only" >&2
fi

logs="$build/logs"
mkdir -p "$logs"
status=0
for t in "${targets[@]}"; do
  echo "== fuzz_$t for ${seconds}s"
  # Known crashers first, one run each (their artifacts go to scratch, so they are
  # not written again); one that still fails counts like a new crash.
  mapfile -t known < <(find "$repo/fuzz/regressions/$t" -type f ! -name '.*' | sort)
  if [ "${#known[@]}" -gt 0 ]; then
    for file in "${known[@]}"; do
      if ! "$build/fuzz/fuzz_$t" -timeout=10 -rss_limit_mb=2048 -artifact_prefix="$build/scratch-" \
           "$file" >"$logs/$t-known.log" 2>&1; then
        status=1
        echo "fuzz_$t: known crasher still fails: ${file#"$repo"/}" >&2
        grep -E 'violation|ERROR|SUMMARY' "$logs/$t-known.log" | head -3 >&2 || true
      fi
    done
  fi
  inputs=("$corpus/$t" "$repo/fuzz/seeds/$t")
  if "$build/fuzz/fuzz_$t" -max_total_time="$seconds" -max_len=65536 -timeout=10 \
       -rss_limit_mb=2048 -dict="$repo/fuzz/dicts/$t.dict" -print_final_stats=1 \
       -artifact_prefix="$repo/fuzz/regressions/$t/" "${inputs[@]}" >"$logs/$t.log" 2>&1; then
    grep -E '^stat::number_of_executed_units|^#[0-9]+ *DONE' "$logs/$t.log" | tail -2 || true
  else
    status=1
    echo "fuzz_$t FAILED (log: $logs/$t.log):" >&2
    grep -E 'ERROR|SUMMARY|violation|Test unit written' "$logs/$t.log" | head -20 >&2 || true
  fi
done
if [ "$status" -ne 0 ]; then
  echo "== crashes found: see fuzz/regressions/ and rerun a target on one file to reproduce" >&2
fi
exit "$status"
