#!/usr/bin/env bash
# Execute every notebook and solution in place (stored outputs = a run of the code as it is), timing each.
set -euo pipefail
cd "$(dirname "$0")/../notebooks"
for nb in "${@:-*.ipynb solutions/*.ipynb}"; do
  for f in $nb; do
    t0=$(date +%s)
    jupyter nbconvert --to notebook --execute --inplace --ExecutePreprocessor.timeout=600 "$f" >/dev/null 2>/tmp/nbexec.log || { echo "FAILED $f"; grep -E "Error|assert" /tmp/nbexec.log | tail -5; exit 1; }
    echo "$f $(( $(date +%s) - t0 )) s"
  done
done
