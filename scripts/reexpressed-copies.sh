#!/usr/bin/env bash
# Re-expressed copies of ASF/AMC clips, for measuring that features, skeleton groups,
# retargeting and `eval` do not depend on a rig's rest pose, up axis or unit
# (docs/formats.md): each trial SS/SS_TT.amc becomes OUT_DIR/SS/SS_TT.bvh, written by
# `puppetsearch convert` with the next of the combinations of rest pose (as-is, a-pose,
# along-x), up axis (y, z) and BVH unit (cm, m, inch, mm), so every combination occurs
# and a subject's trials are spread over several. Prints one line per file:
# "SS_TT rest up unit".
#
# Usage: scripts/reexpressed-copies.sh PROGRAM AMC_DIR OUT_DIR [RESTS]
#   PROGRAM  the puppetsearch program
#   AMC_DIR  a folder of subject folders SS/ with SS.asf and SS_TT.amc (cmu/asf-amc)
#   OUT_DIR  where the copies go (created; existing copies are replaced)
#   RESTS    the rest poses to cycle through, comma-separated (default
#            as-is,a-pose,along-x)
set -euo pipefail

if [ $# -lt 3 ] || [ $# -gt 4 ]; then
  sed -n '2,15p' "$0" >&2
  exit 2
fi
program=$1
amc_dir=$2
out_dir=$3
IFS=, read -r -a rests <<< "${4:-as-is,a-pose,along-x}"

ups=(y z)
units=(cm m inch mm)
i=0
shopt -s nullglob
for amc in "$amc_dir"/*/*.amc; do
  subject=$(basename "$(dirname "$amc")")
  stem=$(basename "$amc" .amc)
  n=${#rests[@]}
  rest=${rests[$((i % n))]}
  up=${ups[$((i / n % 2))]}
  unit=${units[$((i / n / 2 % 4))]}
  mkdir -p "$out_dir/$subject"
  "$program" convert "$amc" "$out_dir/$subject/$stem.bvh" --rest "$rest" --up "$up" --unit "$unit" 2>/dev/null
  echo "$stem $rest $up $unit"
  i=$((i + 1))
done
if [ "$i" -eq 0 ]; then
  echo "no .amc files in $amc_dir/*/" >&2
  exit 1
fi
