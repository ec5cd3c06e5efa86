#!/usr/bin/env bash
# The release pipeline, in order: select and ship victims, train defenders, run reproduce,
# execute the notebooks. Usage: tools/finalize.sh POISONED_RUN OTHER_POISONED_RUN CLEAN_RUN
set -euo pipefail
cd "$(dirname "$0")/.."
P=$1; O=$2; CL=$3
export MUJOCO_GL=osmesa PYOPENGL_PLATFORM=osmesa
t0=$(date +%s)
# selection evaluations of the three runs in parallel (cached in each run's selection.csv)
python -m rts_tutorial select-checkpoints --run "$P" --episodes 10 > /dev/null &
python -m rts_tutorial select-checkpoints --run "$O" --episodes 10 > /dev/null &
wait
python -m rts_tutorial select-checkpoints --run "$CL" --episodes 10 > /dev/null
echo "selection: $(( $(date +%s) - t0 )) s"
python -m rts_tutorial ship-victims --poisoned-run "$P" --clean-run "$CL" --other-runs "$O" --episodes 10 --overwrite
echo "shipped: $(( $(date +%s) - t0 )) s"
python -m rts_tutorial train-defenders --agents early --overwrite > /tmp/def_early.log 2>&1 &
python -m rts_tutorial train-defenders --agents late --overwrite > /tmp/def_late.log 2>&1 &
wait
grep -h "state L2" /tmp/def_early.log /tmp/def_late.log | sed 's/.*\r//'
echo "defenders: $(( $(date +%s) - t0 )) s"
