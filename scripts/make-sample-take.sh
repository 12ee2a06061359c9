#!/usr/bin/env bash
# Makes the sample take examples/jumping-jacks.take.csv the way a puppeteer would,
# with the emulated puppet standing in for the hardware (docs/device.md):
#   1. ps_make_take fits a puppet performance to CMU clip 14_06 (subject 14's
#      jumping jacks, source frames START to END) and writes it as a take;
#   2. `emulate --script calibration` performs the calibration procedure and
#      `calibrate` measures the (emulated) puppet from it;
#   3. `emulate --take` plays the fitted performance as raw frames on a
#      pseudo-terminal and `record --auto` records it, through that calibration,
#      into the sample take (starting when the puppet moves, ending when it rests).
# Usage: scripts/make-sample-take.sh [BUILD_DIR] [START END]
#   BUILD_DIR  a build with puppetsearch and ps_make_take (default build/dev:
#              cmake --build --preset dev --target puppetsearch ps_make_take)
#   START END  source frames of 14_06 at 120 fps (default 40 448: three jumping jacks, 3.4 s)
# Environment: PUPPETSEARCH_DATA (default ../shared/mocap beside the checkout).
set -euo pipefail
cd "$(dirname "$0")/.."

build="${1:-build/dev}"
start="${2:-40}"
end="${3:-448}"
ps="$build/src/cli/puppetsearch"
make_take="$build/tests/ps_make_take"
data="${PUPPETSEARCH_DATA:-$(pwd)/../shared/mocap}"
clip="$data/cmu/asf-amc/14/14_06.amc"
out=examples/jumping-jacks.take.csv
for program in "$ps" "$make_take"; do
  [ -x "$program" ] || { echo "make-sample-take.sh: $program is not built" >&2; exit 2; }
done

work=$(mktemp -d)
emulator=""
cleanup() {
  if [ -n "$emulator" ]; then kill "$emulator" 2>/dev/null || true; wait "$emulator" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT
link="$work/puppet.tty"

# Starts the emulator in the background with these arguments; waits for its pty link.
start_emulator() {
  "$ps" emulate --link "$link" "$@" >"$work/emulate.log" 2>&1 &
  emulator=$!
  for _ in $(seq 1 100); do
    [ -e "$link" ] && return 0
    kill -0 "$emulator" 2>/dev/null || break
    sleep 0.1
  done
  cat "$work/emulate.log" >&2
  echo "make-sample-take.sh: the emulator did not start" >&2
  exit 1
}
stop_emulator() {
  kill "$emulator" 2>/dev/null || true
  wait "$emulator" 2>/dev/null || true
  emulator=""
}

echo "1. fitting a puppet performance to 14_06 frames $start:$end"
"$make_take" "$clip" "$start" "$end" "$work/performance.take.csv"

echo "2. calibrating the emulated puppet"
start_emulator --script calibration --speed 5
"$ps" calibrate --device "$link" -o "$work/calib.json" </dev/null
stop_emulator

echo "3. playing the performance on the emulated puppet and recording it"
start_emulator --take "$work/performance.take.csv" --lead-in 1
"$ps" record --device "$link" --calib "$work/calib.json" -o "$work/recorded.take.csv" --auto \
  --max-seconds 30 </dev/null
stop_emulator

mkdir -p examples
{
  echo "# puppetsearch sample take: CMU 14_06 (jumping jacks), source frames $start:$end at 120 fps,"
  echo "# played by \`puppetsearch emulate\` and recorded with \`puppetsearch record --auto\`"
  echo "# (scripts/make-sample-take.sh; see examples/README.md)."
  cat "$work/recorded.take.csv"
} >"$out.tmp"
mv "$out.tmp" "$out"
echo "wrote $out: $(($(grep -vc '^#' "$out") - 1)) samples"
