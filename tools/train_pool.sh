#!/usr/bin/env bash
# Train the victim pool (rts_tutorial.config.VictimPool) resumably, two runs at a time (one per
# core), then evaluate each finished run's checkpoints on the selection seeds.
# Usage: tools/train_pool.sh [RUN_NAME ...]   (default: every pool run not finished in runs/)
# A run interrupted at any point resumes from its last resumable state (every 50K steps).
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t ALL < <(python -c "
from rts_tutorial.config import VictimPool
p = VictimPool()
for name, seed, poisoned in p.runs():
    print(name, seed, p.steps, '' if poisoned else '--clean')")
want=("$@")
jobs=()
for line in "${ALL[@]}"; do
  read -r name seed steps clean <<<"$line"
  if [ ${#want[@]} -gt 0 ] && [[ ! " ${want[*]} " =~ " $name " ]]; then continue; fi
  [ "$name" = poisoned_s1 ] && continue  # trained in an earlier release (800K steps, shipped)
  jobs+=("$(echo $name $seed $steps $clean)")  # no trailing blank: xargs -L would join lines
done
printf '%s\n' "${jobs[@]}" | xargs -P 2 -L 1 sh -c '
  name=$0; seed=$1; steps=$2; clean=${3:-}
  mkdir -p runs
  python -m rts_tutorial train-victim --out runs/$name --steps $steps --seed $seed $clean > runs/$name.log 2>&1 &&
  python -m rts_tutorial select-checkpoints --run runs/$name >> runs/$name.log 2>&1 &&
  echo "$name: trained and evaluated"'
