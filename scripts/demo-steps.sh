#!/usr/bin/env bash
# The demo's steps, with a puppetsearch program already built (scripts/demo.sh builds
# the release one; the `demo_steps` test runs them with the dev build's, --quick):
# info on a clip, import the staged CMU data into a behaviour index, stats, the first
# behaviours, a query with an example clip, a query with the sample puppet take
# (examples/), a BVH export of its best match, and the evaluation with the simulated
# puppeteer. Ends by printing how to open the web UI. Stops at the first failing step.
#
# Usage: scripts/demo-steps.sh [--quick] PROGRAM DATA_DIR OUT_DIR
#   PROGRAM   the puppetsearch program
#   DATA_DIR  the data folder (holding cmu/), see the README's Data section
#   OUT_DIR   where the index, the export and the evaluation go (created)
#   --quick   a small evaluation (6 targets, DTW and MSM) instead of 60 targets
#             with every method, for tests
set -euo pipefail

quick=0
positional=()
for arg in "$@"; do
  case "$arg" in
    --quick) quick=1 ;;
    -h|--help) sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "demo-steps.sh: unknown option $arg" >&2; exit 2 ;;
    *) positional+=("$arg") ;;
  esac
done
if [ "${#positional[@]}" -ne 3 ]; then
  echo "usage: scripts/demo-steps.sh [--quick] PROGRAM DATA_DIR OUT_DIR" >&2
  exit 2
fi
absolute() { (cd "$(dirname "$1")" && echo "$(pwd)/$(basename "$1")"); }
ps=$(absolute "${positional[0]}")
data=$(absolute "${positional[1]}")
mkdir -p "${positional[2]}"
out=$(absolute "${positional[2]}")
here=$(cd "$(dirname "$0")/.." && pwd)
sample="$here/examples/jumping-jacks.take.csv"
db="$out/cmu.db"

[ -x "$ps" ] || { echo "demo-steps.sh: no program at $ps" >&2; exit 2; }
[ -d "$data/cmu" ] || { echo "demo-steps.sh: no cmu/ folder in $data (see the README's Data section)" >&2; exit 2; }

if [ ! -f "$(dirname "$ps")/web/index.html" ]; then
  echo "demo-steps.sh: the web page's folder $(dirname "$ps")/web is missing, so serve would fail:" \
       "build the puppetsearch_web target (scripts/setup.sh installs three.js for it first)" >&2
  exit 2
fi

step() {
  echo
  echo "== $*"
}
started=$SECONDS

step "info: what a motion file holds"
"$ps" --data "$data" info cmu/asf-amc/14/14_06.amc

# A fresh index each run, so that the ids below are those of this import.
rm -f "$db" "$db-wal" "$db-shm"
# All of it in quick mode too (without the progress lines), so that the test lists
# as many behaviours as the demo does.
quiet=()
[ "$quick" = 1 ] && quiet=(-q)
step "import: every staged clip, segmented into behaviours"
"$ps" import --db "$db" "${quiet[@]}" "$data/cmu" --descriptions "$data/cmu/index.tsv"

step "stats"
"$ps" stats --db "$db"

step "behaviors (the first 10; all of them in $out/behaviors.txt)"
# Into a file first: `| head` would stop the program with SIGPIPE, which fails the
# script under pipefail.
"$ps" behaviors --db "$db" >"$out/behaviors.txt"
sed -n '1,11p' "$out/behaviors.txt"
echo "($(($(wc -l <"$out/behaviors.txt") - 1)) behaviours in all)"

step "query with an example clip: 14_06, frames 600 to 960 (jogging)"
"$ps" --data "$data" query --db "$db" --example cmu/asf-amc/14/14_06.amc --range 600:960 --top 5

step "query with the sample puppet take ($(basename "$sample"), see examples/README.md)"
"$ps" query --db "$db" --take "$sample" --top 5
"$ps" query --db "$db" --take "$sample" --top 1 --json >"$out/take-query.json"
top=$(grep -m1 -o '"id": *[0-9][0-9]*' "$out/take-query.json" | grep -o '[0-9][0-9]*$')
[ -n "$top" ] || { echo "demo-steps.sh: the take query found nothing" >&2; exit 1; }

step "export the best match (behaviour $top) as BVH"
"$ps" export --db "$db" "$top" -o "$out/export" --force

if [ "$quick" = 1 ]; then
  step "eval (quick: 6 targets, DTW and MSM)"
  "$ps" eval --db "$db" --targets 6 --methods dtw,msm -o "$out/eval"
else
  step "eval: the simulated puppeteer performs 60 behaviours, every method ranks them"
  "$ps" eval --db "$db" --targets 60 -o "$out/eval"
fi

step "serve: the web UI starts (on a free port here, stopped again)"
"$ps" serve --db "$db" --port 0 >"$out/serve.log" 2>&1 &
serve_pid=$!
for _ in $(seq 1 600); do
  if grep -q 'http://' "$out/serve.log" || ! kill -0 "$serve_pid" 2>/dev/null; then break; fi
  sleep 0.1
done
if ! grep -q 'http://' "$out/serve.log"; then
  kill "$serve_pid" 2>/dev/null || true
  cat "$out/serve.log" >&2
  echo "demo-steps.sh: serve did not start" >&2
  exit 1
fi
cat "$out/serve.log"
kill -TERM "$serve_pid"
serve_status=0
wait "$serve_pid" || serve_status=$?
[ "$serve_status" = 0 ] || { echo "demo-steps.sh: serve exited with $serve_status on SIGTERM" >&2; exit 1; }

echo
echo "== done in $((SECONDS - started)) s. Report and plot: $out/eval/"
echo
echo "Open the web UI: run"
echo
echo "  $ps serve --db $db"
echo
echo "and open http://127.0.0.1:8080/ in a browser (Ctrl-C stops the server)."
