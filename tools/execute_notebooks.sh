#!/usr/bin/env bash
# Execute every notebook and solution in place (stored outputs = a run of the code as it is), timing each
# (the times go to notebooks/run_times.json, which tests/test_notebooks.py compares with each stated run time).
set -euo pipefail
cd "$(dirname "$0")/../notebooks"
# No progress widgets in committed outputs: a saved tqdm widget shows a frozen "0%" bar (students running a
# notebook themselves still get the bars), and widget state would make the website load a widget manager.
export TQDM_DISABLE=1
log=$(mktemp)
for nb in "${@:-*.ipynb solutions/*.ipynb}"; do
  for f in $nb; do
    t0=$(date +%s)
    jupyter nbconvert --to notebook --execute --inplace --ExecutePreprocessor.timeout=600 "$f" >/dev/null 2>"$log" || { echo "FAILED $f"; grep -E "Error|assert" "$log" | tail -5; exit 1; }
    secs=$(( $(date +%s) - t0 ))
    python -c "import nbformat, sys; nb = nbformat.read(sys.argv[1], 4); nb.metadata.pop('widgets', None); nbformat.write(nb, sys.argv[1])" "$f"
    python ../tools/record_run_time.py "$f" "$secs"
    echo "$f $secs s"
  done
done
