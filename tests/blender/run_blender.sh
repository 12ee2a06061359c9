#!/usr/bin/env bash
# Runs one headless Blender test script, bounded in time:
#   run_blender.sh SECONDS SCRIPT [ARGS...]
# The script's own arguments follow Blender's `--`. Exit 77 (ctest's skip) only when
# Blender is not installed; a script that raises, or a run past SECONDS, fails.
set -u
seconds=$1
script=$2
shift 2
blender=${BLENDER:-$(command -v blender || true)}
if [ -z "$blender" ]; then
  echo "SKIPPED: blender is not installed (scripts/setup.sh installs Debian's blender)"
  exit 77
fi
exec timeout --kill-after=5 "$seconds" "$blender" -b --factory-startup --python-exit-code 1 \
  --python "$script" -- "$@"
