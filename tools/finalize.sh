#!/usr/bin/env bash
# The release pipeline, in order: evaluate every checkpoint on the selection seeds, choose and ship
# the victims, train the defenders. Then run `reproduce` and tools/execute_notebooks.sh.
# Usage: tools/finalize.sh CLEAN_RUN POISONED_RUN [POISONED_RUN ...]
set -euo pipefail
cd "$(dirname "$0")/.."
CL=$1; shift
t0=$(date +%s)
# selection evaluations, two at a time (cached in each run's selection.csv)
printf '%s\n' "$@" "$CL" | xargs -P 2 -I{} sh -c 'python -m rts_tutorial select-checkpoints --run {} > /dev/null'
echo "selection: $(( $(date +%s) - t0 )) s"
python -m rts_tutorial ship-victims --poisoned-runs "$@" --clean-run "$CL" --overwrite
echo "shipped: $(( $(date +%s) - t0 )) s"
python -m rts_tutorial train-defenders --agents early --overwrite > /tmp/def_early.log 2>&1 & e=$!
python -m rts_tutorial train-defenders --agents late --overwrite > /tmp/def_late.log 2>&1 & l=$!
wait $e; wait $l
grep -h "state L2" /tmp/def_early.log /tmp/def_late.log | sed 's/.*\r//'
echo "defenders: $(( $(date +%s) - t0 )) s"
