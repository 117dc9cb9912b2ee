"""Every registered plug-in is *run* by a test at a small size, not matched by name: each problem
in each of its scenarios goes through ``wb.compare``, each experiment through ``wb.run_experiment``,
each study through ``wb.run_study``, and each report kind renders a folder saved by one of those
runs. The parameters are read from the registries when the tests are collected, so a plug-in
added anywhere (a problem file in problems/, an experiment it declares) is run without editing
this file; only an experiment whose options cannot be shrunk by :func:`small_options` needs an
entry in :data:`SMALL`.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
import workbench_problems

import workbench as wb

PROBLEM_SCENARIOS = [(p.name, s) for p in wb.list_problems() for s in p.scenarios]
EXPERIMENTS = sorted(wb.list_experiments())
STUDIES = sorted(wb.list_studies())

#: option → the small value every experiment having it runs with
SHRINK = {"steps": 4, "rounds": 1, "t_end": 0.3, "transient": 0.1, "duration": 0.3, "settle": 0.1, "iterations": 3,
          "samples": 20, "particles": 4, "seeds": 1, "workers": 1, "max_iter": 5}
#: experiment → options beyond SHRINK (what keeps it small and self-contained)
SMALL = {"vdp-pso-online": {"baselines": False}, "robot3-pso-offline": {"baselines": False},
         "scara-heavy-rhc": {"jit": "off"}, "furuta-lugre": {"jit": False}, "furuta-adaptive-rhc": {"jit": False}}


def small_options(name: str) -> dict:
    fields = {f.name for f in wb.list_experiments()[name].options.fields()}
    return {k: v for k, v in SHRINK.items() if k in fields} | SMALL.get(name, {})


def _fast_methods(definition, scenario: str) -> list[str] | None:
    """The comparison's cheapest informative subset: constrained/IPOPT (the reference) and one
    embedded Newton where the problem lists them, else what it lists (None: every pair)."""
    if definition.compare is not None:
        return None
    names = [m.name for m in definition.methods] if definition.methods else None
    wanted = [m for m in ("constrained/ipopt", "embedded/gradient-newton") if names is None or m in names]
    return wanted or names[:2]


@pytest.mark.parametrize("problem, scenario", PROBLEM_SCENARIOS, ids=[f"{p}-{s}" for p, s in PROBLEM_SCENARIOS])
def test_every_problem_scenario_runs_a_comparison(problem, scenario):
    definition = wb.load_problem(problem)
    result = wb.compare(problem, scenario=scenario, methods=_fast_methods(definition, scenario), steps=1, jit=False,
                        progress=False)
    summary = result.summary
    if definition.compare is not None:  # a head-to-head of its own (the IK methods)
        assert summary, problem
        return
    assert summary["problem"] == problem and summary["scenario"] == definition.scenario(scenario).name
    assert summary["results"], f"{problem}/{scenario}: no method ran ({summary['not_applicable']})"
    for r in summary["results"]:
        # a success is a finite, feasible point; a failure says so — never a silent NaN success
        if r["success_rate"] == 1.0:
            assert math.isfinite(r["cost_median"]) and r["max_violation"] <= summary["feasibility_tol"], r


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_every_experiment_runs_at_a_small_size(name, tmp_path):
    result = wb.run_experiment(name, progress=False, out=tmp_path / name, **small_options(name))
    assert result.summary and result.lines, name
    saved = json.loads((tmp_path / name / "summary.json").read_text())
    assert saved == json.loads(result.json()), name  # the folder holds exactly the run's summary
    assert (tmp_path / name / "report.md").is_file()


@pytest.mark.parametrize("name", STUDIES)
def test_every_study_runs_at_a_small_size(name, tmp_path):
    study = wb.list_studies()[name]
    fields = {f.name for f in study.options.fields()}
    options = {k: v for k, v in SHRINK.items() if k in fields}
    first = next(iter(study.conditions)) if getattr(study, "conditions", None) else None
    if first is not None and "conditions" in fields:
        options["conditions"] = [first]
    if "methods" in fields and getattr(study, "default_methods", None):
        options["methods"] = list(study.default_methods)[:1]
    result = wb.run_study(name, out=tmp_path / name, progress=False, **options)
    assert result.summary["computed"] >= 1, result.summary
    assert (tmp_path / name / "study.json").is_file() and (tmp_path / name / "study.md").is_file()


@pytest.fixture(scope="module")
def saved_folders(tmp_path_factory):
    """One saved folder per result kind, from small runs."""
    root = tmp_path_factory.mktemp("kinds")
    wb.compare("toy", steps=1, progress=False, out=root / "comparison")
    wb.run_experiment("vdp-saturation", steps=50, progress=False, out=root / "simulation")
    wb.run_experiment("toy-gram-schmidt", rounds=1, progress=False, out=root / "experiment")
    wb.reproduce("tiny", only="toy-gram-schmidt", progress=False, out=root / "reproduce")
    wb.run_study("vdp-filters-vs-ukf", out=root / "study", progress=False, t_end=0.3, transient=0.1, seeds=1,
                 methods=["fpi-2"], conditions=["no noise"], workers=1)
    spec = {"sweep": {"name": "kinds", "kind": "compare", "jit": False},
            "grid": {"problem": ["cartpole"], "method": ["constrained/ipopt"], "steps": [1]}}
    wb.run_sweep(spec, out=root / "sweep", serial=True, progress=False)
    two_tanks = Path(workbench_problems.__file__).parent / "examples" / "first_order.py"  # a problem file by path
    wb.benchmark("none", [two_tanks], ["constrained/ipopt", "embedded/riccati-newton"], "tiny", out=root / "benchmark",
                 progress=False)
    from workbench.report.renderers import detect_kind
    return {detect_kind(f): f for f in root.iterdir() if f.is_dir() and not f.name.startswith(".")}


@pytest.mark.parametrize("kind", sorted(__import__("workbench.report.renderers", fromlist=["renderers"]).renderers()))
def test_every_report_kind_renders_a_saved_folder(kind, saved_folders):
    assert kind in saved_folders, f"no small run saves a folder of kind {kind!r}: add one to saved_folders"
    folder = saved_folders[kind]
    for old in ("report.md", "report.html"):
        (folder / old).unlink(missing_ok=True)
    path = wb.render_report(folder)
    assert path.is_file() and path.read_text().startswith("# "), kind
    assert (folder / "report.html").is_file()


@pytest.mark.parametrize("kind", sorted(__import__("workbench.report.renderers", fromlist=["renderers"]).renderers()))
def test_every_report_kind_reads_in_a_real_browser(kind, saved_folders):
    """The report as a person opens it: headless Chromium loads report.html, every image decodes
    to a picture, no link leads nowhere, and figures come before any collapsed section."""
    from browser import broken_links, chromium, open_in_browser
    if chromium() is None:
        pytest.skip("Debian's chromium is not installed (.ci/run installs it with apt-get)")
    report = saved_folders[kind] / "report.html"
    page = open_in_browser(report)
    assert page["title"], kind
    assert all(img["ok"] and img["width"] > 50 for img in page["images"]), (kind, page["images"])
    assert not broken_links(report, page), (kind, broken_links(report, page))
    order = page["order"]
    if "figure" in order and "details" in order:
        assert order.index("figure") < order.index("details"), (kind, order)


def test_the_browser_probe_sees_a_broken_image_and_a_dead_link(tmp_path):
    from browser import broken_links, chromium, open_in_browser
    if chromium() is None:
        pytest.skip("Debian's chromium is not installed (.ci/run installs it with apt-get)")
    page_file = tmp_path / "report.html"
    page_file.write_text('<!DOCTYPE html><html><head><title>t</title></head><body><h2 id="a">A</h2>'
                         '<img alt="bad" src="data:image/png;base64,AAAA"><img alt="gone" src="missing.png">'
                         '<a href="#a">ok</a><a href="#nowhere">x</a><a href="missing.csv">y</a>'
                         '<a href="https://example.org/">z</a></body></html>')
    page = open_in_browser(page_file)
    assert [img["ok"] for img in page["images"]] == [False, False]
    assert [b.split(":")[0] for b in broken_links(page_file, page)] == ["#nowhere", "missing.csv", "https"]
