#!/usr/bin/env bash
# Runs one Blender test script, bounded in time:
#   run_blender.sh [--window] SECONDS SCRIPT [ARGS...]
# Headless (`blender -b`) by default; --window runs a real Blender window on a virtual
# X display (xvfb-run) for screenshots. The script's own arguments follow Blender's
# `--`. Exit 77 (ctest's skip) only when Blender (or, with --window, xvfb-run) is not
# installed; a script that raises, or a run past SECONDS, fails.
set -u
window=0
if [ "${1:-}" = "--window" ]; then
  window=1
  shift
fi
seconds=$1
script=$2
shift 2
blender=${BLENDER:-$(command -v blender || true)}
if [ -z "$blender" ]; then
  echo "SKIPPED: blender is not installed (scripts/setup.sh installs Debian's blender)"
  exit 77
fi
# Under the sanitizer build the module needs the ASan runtime loaded into Blender (and
# only Blender: not Xvfb).
run=("$blender")
if [ -n "${PUPPETSEARCH_BLENDER_PRELOAD:-}" ]; then
  run=(env "LD_PRELOAD=$PUPPETSEARCH_BLENDER_PRELOAD" "$blender")
fi
if [ "$window" = 0 ]; then
  exec timeout --kill-after=5 "$seconds" "${run[@]}" -b --factory-startup --python-exit-code 1 \
    --python "$script" -- "$@"
fi
if ! command -v xvfb-run >/dev/null; then
  echo "SKIPPED: xvfb-run is not installed (scripts/setup.sh installs Debian's xvfb)"
  exit 77
fi
# Mesa's software OpenGL draws the window; the script quits Blender itself.
exec timeout --kill-after=5 "$seconds" xvfb-run -a -s "-screen 0 1280x800x24" \
  "${run[@]}" --factory-startup --enable-event-simulate --python-exit-code 1 --python "$script" -- "$@"
