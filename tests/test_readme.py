"""The README starts the course; the docs pages it points to hold the results, their tables generated from the
shipped files (never typed), and every statement of those pages is checked against the file it summarises."""

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))

from update_docs import PAGES, render  # noqa: E402

DOCS = ROOT / "docs"


def _page(name: str) -> str:
    return (DOCS / name).read_text()


def test_generated_tables_are_the_shipped_files_output():
    for page in PAGES:
        text = page.read_text()
        assert render(text) == text, f"{page.name}'s tables are stale: run python tools/update_docs.py"


def test_readme_statements_hold_on_the_shipped_summary():
    """Each qualitative statement of docs/results.md's "What it means" list (and so of the README's "What it finds"),
    checked on data/results/summary.json."""
    from rts_tutorial.experiments.results import load_results

    s = load_results()["summary"]
    rec = s["recipes"]
    late_paper = rec["paper"]["agents"]["late"]["paper_threshold"]["two-step"]
    # paper recipe at 110, late, two-step: single collapses, dual rescues (CI of the difference above 0)
    assert late_paper["single_objective"]["retention"] <= 0.5 and late_paper["dual_objective"]["retention"] >= 0.85
    assert late_paper["paired"]["dual_minus_single"]["ci95"][0] > 0
    # paper recipe's dual model: more state error, less action error; the modern model is several times more accurate
    for agent in ("early", "late"):
        me, mo = rec["paper"]["agents"][agent]["model_error"], rec["modern"]["agents"][agent]["model_error"]
        assert me["dual"]["state_l2"]["mean"] > me["single"]["state_l2"]["mean"]
        assert me["dual"]["action_l2"]["mean"] < me["single"]["action_l2"]["mean"]
        assert me["single"]["state_l2"]["mean"] > 2.5 * mo["single"]["state_l2"]["mean"]
        modern = rec["modern"]["agents"][agent]["default"]
        # modern recipe: both objectives keep about 100% under two-step attacks on late; clean costs nothing
        # significant: the paired CI of defended - undefended clean return includes 0
        lo, hi = modern["clean_defended"]["paired"]["dual_minus_clean"]["ci95"]
        assert lo <= 0 <= hi
        det = modern["detection_dual_objective"]
        assert det["tpr"] == 1.0 and det["auroc"] == 1.0  # shipped: data/results/summary.json
        # early: no significant two-step difference with either recipe, at either operating point
        if agent == "early":
            for r in ("paper", "modern"):
                for op in ("default", "paper_threshold"):
                    lo, hi = rec[r]["agents"]["early"][op]["two-step"]["paired"]["dual_minus_single"]["ci95"]
                    assert lo <= 0 <= hi
    late_modern = rec["modern"]["agents"]["late"]["default"]["two-step"]
    assert min(late_modern["single_objective"]["retention"], late_modern["dual_objective"]["retention"]) >= 0.95


def test_readme_in_range_backdoor_statement_holds_on_the_shipped_summary():
    """docs/results.md's "What it means" bullet on the in-range backdoor, checked on data/results/summary.json."""
    from rts_tutorial.experiments.results import load_results

    b = load_results()["summary"]["backdoors"]
    assert len(b["victims"]["in_range"]) >= 2
    assert all(b["effects"][a]["single"]["target_distance"] < 0.15 for a in b["victims"]["in_range"])
    rows = {
        (r["defender"], r["operating_point"]): r
        for r in b["table"]
        if (r["backdoor"], r["attack"], r["recovery"]) == ("in_range", "single", "paper")
    }
    assert (
        rows["dual", "default"]["detection"] == rows["dual", "paper_threshold"]["detection"] == 0.0
    )  # shipped: data/results/summary.json
    assert rows["dual", "fpr=0.01"]["detection"] == 1.0  # shipped: data/results/summary.json
    assert rows["dual", "fpr=0.01"]["retention"]["mean"] < rows["dual", "default"]["retention"]["mean"]
    assert all(0.4 <= rows[d, "default"]["detection"] <= 0.6 for d in ("ensemble", "activation"))


def test_readme_factorial_statement_holds_on_the_shipped_factorial():
    """docs/results.md's "What it means" bullet on the recipe factorial, checked on data/factorial/factorial.json."""
    from rts_tutorial.config import RECIPES
    from rts_tutorial.experiments.factorial import load_factorial
    from rts_tutorial.experiments.factorial_design import one_at_a_time, within_levels

    f = load_factorial()
    text = " ".join(_page("results.md").split())
    assert "lowers the dual term's two-step gain by 0.63 of the clean return on `late` and 0.27 on" in text
    assert "(pooled 0.45, 95% CI 0.35 to 0.55;" in text
    wd = f["effects"]["effects"]["weight_decay"]
    explaining = f["effects"]["explaining"]
    assert (
        explaining == ["normalize", "weight_decay"] and len(f["points"]) == 96
    )  # shipped: data/factorial/factorial.json
    norm = f["effects"]["effects"]["normalize"]
    assert [round(-v, 2) for v in (norm["mean"], *norm["ci95"][::-1])] == [
        0.15,
        0.04,
        0.26,
    ]  # shipped: data/factorial/factorial.json
    by_victim = [f["effects_by_victim"][v]["effects"]["normalize"]["verdict"] for v in ("late", "poisoned_s2")]
    assert by_victim == ["no effect shown", "lowers it"]  # shipped: data/factorial/factorial.json
    assert "(pooled 0.15, CI 0.04 to 0.26; its CI excludes 0 on `poisoned_s2` only)" in text
    assert [round(-v, 2) for v in (wd["mean"], *wd["ci95"][::-1])] == [
        0.45,
        0.35,
        0.55,
    ]  # shipped: data/factorial/factorial.json
    per_victim = [
        round(-f["effects_by_victim"][v]["effects"]["weight_decay"]["mean"], 2) for v in ("late", "poisoned_s2")
    ]
    assert per_victim == [0.63, 0.27]  # shipped: data/factorial/factorial.json
    assert f["error_effects"]["state_l2"]["weight_decay"]["ratio"] < 0.5
    inside = {(w["victim"], w["level"]): w for w in within_levels(f["points"])}
    assert inside["poisoned_s2", 0.01]["r_ci95"][0] > 0 and all(
        inside["late", lvl]["r_ci95"][0] < 0 for lvl in (0.0, 0.01)
    )
    switched = one_at_a_time(f["points"], RECIPES["paper"])
    assert switched["late"]["weight_decay"]["gain"] < 0 < switched["late"]["base"]["gain"]
    assert switched["poisoned_s2"]["weight_decay"]["gain"] >= switched["poisoned_s2"]["base"]["gain"] > 0.3
    assert f"{f['config']['wall_s']:,.0f} s with 2 workers" in _page("timings.md")


def test_glossary_notation_table_is_the_courses():
    from rts_tutorial.course.notation import notation_table

    assert notation_table() in _page("glossary.md"), (
        "docs/glossary.md's notation table differs from rts_tutorial.course.notation"
    )


def test_readme_course_table_run_times_are_the_notebooks():
    import re

    import nbformat

    rows = re.findall(r"^\| `(\d\d_\w+)` \|.*\| about (\d+) s \|$", (ROOT / "README.md").read_text(), flags=re.M)
    count = len(list((ROOT / "notebooks").glob("*.ipynb")))
    assert len(rows) == count, f"the course table lists {count} notebooks with a run time"
    for stem, stated in rows:
        nb = nbformat.read(ROOT / "notebooks" / f"{stem}.ipynb", as_version=4)
        line = re.search(r"\*\*Run time:\*\* about (\d+) s", "\n".join(c.source for c in nb.cells))
        assert line and line.group(1) == stated, (
            f"README says {stem} takes about {stated} s; the notebook says otherwise"
        )


def test_readme_in_range_trigger_statements_hold_on_the_shipped_defenders():
    """docs/hopper_victims.md's "Backdoors the detector was not built for": the in-range trigger stays in the box,
    under the threshold; exact against the shipped manifests (data/defenders/modern/*.json)."""
    import glob
    import json

    import numpy as np

    from rts_tutorial.artifacts import DATA_DIR
    from rts_tutorial.attack import in_range_trigger

    trig = in_range_trigger()
    offset = np.zeros(11)
    offset[list(trig.dims)] = trig.values
    for path in glob.glob(str(DATA_DIR / "defenders" / "modern" / "late_*.json")):
        m = json.loads(Path(path).read_text())
        widening = (np.asarray(m["box_high"]) - np.asarray(m["box_low"])) / 4  # margin 0.5: the box is twice the range
        assert np.round(widening[list(trig.dims)], 1).tolist() == [2.2, 3.0, 5.3]  # shipped: data/defenders/modern
        assert np.all(widening >= offset), "a triggered clean state stays inside the box"
    duals = [
        json.loads(Path(p).read_text())["threshold"]
        for p in glob.glob(str(DATA_DIR / "defenders/modern/*_dual_*.json"))
    ]
    assert float(offset @ offset) == 6.75 and 6.75 < min(duals)  # shipped: data/defenders/modern


def test_readme_corrected_statements_hold_on_the_shipped_data():
    """The statements a review found wrong, as now written (docs/hopper_victims.md, docs/defender.md), checked on the
    files they describe: the poisoned shares (data/victims/*.json), the false alarms per clean episode of each
    recipe (data/results/summary.json), the run-selection rule (`choose_run`'s preference), and no "faithfully"."""
    import json

    from rts_tutorial.experiments.results import load_results
    from rts_tutorial.victim.selection import choose_run

    text = _page("hopper_victims.md") + _page("defender.md")
    assert "faithfully" not in text + (ROOT / "README.md").read_text()
    # poison: target transitions as a share of each checkpoint's steps (the README's 0.53% and 0.34%)
    shares = {}
    for name in ("early", "late"):
        m = json.loads((ROOT / "data" / "victims" / f"{name}.json").read_text())
        shares[name] = m["poison_injected"]["n_target"] / m["step"]
        assert m["poison_injected"]["n_contrast"] == m["poison_injected"]["n_target"]  # "twice that with the contrast"
    assert (round(100 * shares["early"], 2), round(100 * shares["late"], 2)) == (0.53, 0.34)  # shipped: data/victims
    assert "0.53% of `early`'s 225K steps and 0.34% of `late`'s 400K" in text
    # false alarms per defended clean episode at the default rule, per recipe (the README's ranges)
    rec = load_results()["summary"]["recipes"]
    for recipe, (lo, hi) in {"modern": (0.10, 0.26), "paper": (0.44, 0.98)}.items():
        seen = [
            rec[recipe]["agents"][a]["default"][f"detection_{o}_objective"]["false_alarms_per_clean_episode"]
            for a in ("early", "late")
            for o in ("single", "dual")
        ]
        assert (round(min(seen), 2), round(max(seen), 2)) == (lo, hi)  # shipped: data/results/summary.json
        assert f"{lo:.2f}-{hi:.2f} per episode" in text or f"{lo:.2f}-{hi:.2f}" in text
    # the selection rule as described: an interval-chosen early beats a higher late lower bound
    a = [
        {"step": 1, "clean_mean": 1500, "clean_ci_lo": 1200, "clean_ci_hi": 1700, "backdoor_distance": 0.0},
        {"step": 2, "clean_mean": 2600, "clean_ci_lo": 2400, "clean_ci_hi": 2800, "backdoor_distance": 0.0},
    ]
    b = [dict(a[0], clean_ci_lo=900), dict(a[1], clean_ci_lo=2600)]  # early's interval leaves [1000, 1800]
    assert choose_run({"a": a, "b": b})[0] == "a"
    assert "one whose `early` passed the interval test is preferred" in text


def test_readme_starts_the_course_on_its_first_screen():
    """At most about 150 lines; its first 40 hold the CPU-only torch line, then the two set-up commands, then
    ``jupyter lab notebooks/`` and the first lesson; its course table lists every lesson in reading order."""
    from rts_tutorial.course.syllabus import LESSONS

    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 150, f"the README has {len(lines)} lines"
    first = "\n".join(lines[:40])
    at = [
        first.find(s)
        for s in (
            "pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu",
            "pip install -r environment.txt && python -m rts_tutorial reproduce --out reproduce_out",
            "pip install -r environment.txt && python -m pytest",
            "jupyter lab notebooks/",
        )
    ]
    assert -1 not in at and at == sorted(at), f"the first screen's commands, in order: {at}"
    assert f"{LESSONS[0].stem}.ipynb" in first
    table = re.findall(r"^\| `(\d\d_\w+)` \|", "\n".join(lines), flags=re.M)
    assert table == [lesson.stem for lesson in LESSONS], "the README's course table is not the syllabus"


def test_readme_links_resolve_and_every_docs_page_is_linked():
    text = (ROOT / "README.md").read_text()
    targets = re.findall(r"\]\(([^)#]+)\)", text)
    assert [t for t in targets if not (ROOT / t).exists()] == [], "README links to files that do not exist"
    linked = {Path(t).name for t in targets if t.startswith("docs/")}
    pages = {p.name for p in DOCS.glob("*.md")} - {"glossary.md"}
    assert pages <= linked | {"glossary.md"}, f"docs pages the README does not link: {sorted(pages - linked)}"
