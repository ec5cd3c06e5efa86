"""Compare two reproduce summary.json files number by number (wall times and versions aside).

Usage: python tools/compare_summaries.py A/summary.json B/summary.json [--ignore-order]
``--ignore-order`` compares pooled ``returns`` as multisets and skips ``ci95`` and ``per_model_seed``
key order: for runs whose pooling order was not fixed (before results were pooled in grid order).
Exit 0 when equal, 1 otherwise (each difference printed).
"""

from __future__ import annotations

import json
import sys
from typing import Any

SKIP = {"wall_s", "versions", "date"}


def diff(a: Any, b: Any, path: str, ignore_order: bool, out: list[str]) -> None:
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k in SKIP:
                continue
            if k not in a or k not in b:
                out.append(f"{path}.{k}: only in {'B' if k not in a else 'A'}")
                continue
            if ignore_order and k == "ci95":
                continue
            x, y = a[k], b[k]
            if ignore_order and k == "returns":
                x, y = sorted(x), sorted(y)
            diff(x, y, f"{path}.{k}", ignore_order, out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: lengths {len(a)} != {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            diff(x, y, f"{path}[{i}]", ignore_order, out)
    elif isinstance(a, float) and isinstance(b, float):
        if abs(a - b) > 1e-9 * max(1.0, abs(a)):
            out.append(f"{path}: {a!r} != {b!r}")
    elif a != b:
        out.append(f"{path}: {a!r} != {b!r}")


if __name__ == "__main__":
    args = [x for x in sys.argv[1:] if not x.startswith("--")]
    A, B = (json.load(open(p)) for p in args)
    found: list[str] = []
    diff(A, B, "summary", "--ignore-order" in sys.argv, found)
    print("\n".join(found[:50]) if found else "identical")
    print(f"{len(found)} difference(s)")
    sys.exit(1 if found else 0)
