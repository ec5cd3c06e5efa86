"""Record a notebook's measured execution time in notebooks/run_times.json (called by execute_notebooks.sh).

    python tools/record_run_time.py solutions/03_solutions.ipynb 23

tests/test_notebooks.py checks each notebook's stated run time against this record.
"""

import json
import sys
from pathlib import Path

RECORD = Path(__file__).resolve().parent.parent / "notebooks" / "run_times.json"

if __name__ == "__main__":
    name, seconds = sys.argv[1], int(sys.argv[2])
    times = json.loads(RECORD.read_text()) if RECORD.exists() else {}
    times[name] = seconds
    RECORD.write_text(json.dumps(dict(sorted(times.items())), indent=1) + "\n")
