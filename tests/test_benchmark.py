"""workbench benchmark: the profiles by their definition (a hand-computed example with failures
and ties, and the run's own rows recomputed independently), the JSON contract, a user's problem
file in the profiles like a built-in one, resuming, the report regenerated from the folder,
bad input before any computation, and the standard collection's size."""
import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pandas as pd
import pytest

from workbench.cli.main import main
from workbench.experiments.compare.benchmark import plan_problems, run_benchmark
from workbench.experiments.compare.benchmark_summary import profiles_of
from workbench.experiments.compare.collection import COLLECTIONS, SIZES, CollectionEntry, ProblemCollection
from workbench.experiments.compare.profiles import (bootstrap_ratio, performance_profile, profile_value,
                                                    shifted_geometric_mean)
from workbench.experiments.grid.runner import GridInterrupted
from workbench.report.benchmark_text import BenchmarkRow, ROW_KEYS
from workbench.report.document import GENERATED_PREFIX
from workbench.report.renderers import render

ROW_CONTRACT = ["problem", "method", "formulation", "solver", "success_rate", "solve_time_median_s",
                "solve_time_p95_s", "iterations_median", "cost_gap_median", "max_violation", "build_s", "status_counts"]

USER = textwrap.dedent('''
    """A user's problem: a cart pushed along a ramp with |F| <= 1 N (double integrator)."""
    from workbench import HorizonProblem, Model, ProblemDefinition, Scenario, costs

    model = Model.from_inverse_dynamics("my-cart", ["x"], {"m": (2.0, "mass [kg]")},
                                        lambda q, qd, qdd, p: [p["m"] * qdd[0]])

    def build():
        return HorizonProblem(model, 6, 0.05, lambda q, qr: costs.quadratic(qr - q, 1e-2),
                              lambda u: costs.quadratic(u, 1.0, 1e-3), control_bounds=(-1.0, 1.0),
                              reference=lambda t: [0.5 * t])

    PROBLEM = ProblemDefinition("my-cart", "a cart on a ramp", {"default": Scenario("default", "ramp", build, steps=3)})
''')


# ---------------------------------------------------------------------------------------------- the definitions
def test_profile_of_a_hand_computed_example_with_failures_and_ties():
    # P1: A fastest, C failed; P2: A and B tie; P3: nobody solved it (still counts in |P|); P4: B failed
    values = {"P1": {"A": 1.0, "B": 2.0, "C": None}, "P2": {"A": 3.0, "B": 3.0, "C": 6.0},
              "P3": {"A": None, "B": math.inf, "C": float("nan")}, "P4": {"A": 4.0, "C": 2.0}}
    prof = performance_profile(values, ["P1", "P2", "P3", "P4"], ["A", "B", "C"])
    # ratios: A (1, 1, ∞, 2), B (2, 1, ∞, ∞), C (∞, 2, ∞, 1)
    assert prof == {"A": [[1.0, 0.5], [2.0, 0.75]], "B": [[1.0, 0.25], [2.0, 0.5]], "C": [[1.0, 0.25], [2.0, 0.5]]}
    assert profile_value(prof["A"], 0.5) == 0.0 and profile_value(prof["A"], 1.9) == 0.5
    assert profile_value(prof["A"], 2.0) == 0.75 and profile_value(prof["A"], 1e9) == 0.75  # never 1: P3
    # a method that solves nothing, and a zero value that only the floor makes comparable
    assert performance_profile({"P": {"A": None}}, ["P"], ["A"]) == {"A": [[1.0, 0.0]]}
    assert performance_profile({"P": {"A": 0.0, "B": 3.0}}, ["P"], ["A", "B"], floor=1.0) == {
        "A": [[1.0, 1.0]], "B": [[1.0, 0.0], [3.0, 1.0]]}
    with pytest.raises(ValueError, match="floor"):
        performance_profile({"P": {"A": 0.0}}, ["P"], ["A"])


def _row(problem, method, t, success=1.0, it=3.0, build=0.5):
    return BenchmarkRow(problem, method, method.split("/")[0], method.split("/")[1], success, t, t, it, 0.0, 0.0,
                        build, {"ok": 1})


def test_profiles_from_rows_count_a_failure_and_a_missing_method_as_infinite():
    rows = [_row("P1", "f/a", 1e-3), _row("P1", "f/b", 2e-3, success=0.9),  # b failed once on P1: not solved
            _row("P2", "f/a", 4e-3, it=0.0), _row("P2", "f/b", 1e-3, it=2.0)]  # (no row of c anywhere)
    prof = profiles_of(rows, ["P1", "P2"], ["f/a", "f/b"])
    assert prof["solve_time_median_s"] == {"f/a": [[1.0, 0.5], [4.0, 1.0]], "f/b": [[1.0, 0.5]]}
    # iterations: 0 counts as 1 (the floor), so on P2 a has ratio 1 and b ratio 2
    assert prof["iterations_median"] == {"f/a": [[1.0, 1.0]], "f/b": [[1.0, 0.0], [2.0, 0.5]]}
    assert set(prof) == {"solve_time_median_s", "iterations_median", "build_s"}


def test_shifted_geometric_mean_and_bootstrap_interval():
    assert shifted_geometric_mean([1.0, 3.0], 1.0) == pytest.approx(math.sqrt(2 * 4) - 1)
    assert shifted_geometric_mean([5e-6], 1e-6) == pytest.approx(5e-6)
    assert math.isnan(shifted_geometric_mean([None, math.inf], 1.0))
    with pytest.raises(ValueError, match="shift"):
        shifted_geometric_mean([1.0], 0.0)
    rng = np.random.default_rng(1)
    fast = 1e-5 * (1 + 0.1 * rng.random(40))
    slow = 10 * fast * (1 + 0.05 * rng.standard_normal(40))
    r, lo, hi = bootstrap_ratio(slow, fast, 1000, seed=3)
    assert r == pytest.approx(np.median(slow) / np.median(fast)) and lo < r < hi and 8 < lo and hi < 12
    assert bootstrap_ratio(slow, fast, 1000, seed=3) == (r, lo, hi)  # the same interval for the same data
    assert bootstrap_ratio([2.0], [1.0]) == (2.0, 2.0, 2.0)
    with pytest.raises(ValueError, match="paired"):
        bootstrap_ratio([1.0, 2.0], [1.0])


def _profiles_by_brute_force(rows, problems, metric, floor):
    """ρ_s(τ) evaluated directly from its definition at every breakpoint any method has."""
    methods = list(dict.fromkeys(r["method"] for r in rows))
    t = {p: {m: math.inf for m in methods} for p in problems}
    for r in rows:
        if r["success_rate"] == 1.0:
            t[r["problem"]][r["method"]] = max(r[metric], floor)
    best = {p: min(t[p].values()) for p in problems}
    ratio = {p: {m: t[p][m] / best[p] if math.isfinite(t[p][m]) else math.inf for m in methods} for p in problems}
    out = {}
    for m in methods:
        taus = sorted({1.0} | {ratio[p][m] for p in problems if math.isfinite(ratio[p][m])})
        out[m] = [[tau, sum(ratio[p][m] <= tau for p in problems) / len(problems)] for tau in taus]
    return out


# ---------------------------------------------------------------------------------------------- a tiny run
@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("bench")
    user = tmp / "my_cart.py"
    user.write_text(USER)
    out, js = tmp / "out", tmp / "b.json"
    code = main(["benchmark", "--size", "tiny", "--problems", str(user), "--out", str(out), "--json", str(js), "--quiet"])
    assert code == 0
    return {"out": out, "json": json.loads(js.read_text()), "user": user, "tmp": tmp}


def test_the_json_has_the_contract_fields_and_one_row_per_problem_and_method(tiny):
    s = tiny["json"]
    assert list(ROW_KEYS) == ROW_CONTRACT
    for key in ("rows", "profiles", "profiles_by_kind", "solved_rule", "speed_ratios", "noise", "protocol", "problems",
                "shifted_geometric_means", "solved_counts", "verdict", "machine", "command"):
        assert key in s, key
    assert all(list(r) == ROW_CONTRACT for r in s["rows"])
    assert set(s["profiles"]) == {"solve_time_median_s", "iterations_median", "build_s"}
    assert set(s["profiles_by_kind"]) == {"horizon", "static"}
    assert "every timed solve of every replayed instance" in s["solved_rule"]
    pairs = [(r["problem"], r["method"]) for r in s["rows"]]
    assert len(pairs) == len(set(pairs))
    records = pd.read_csv(tiny["out"] / "records.csv")
    for p in s["problems"]:
        timed = records[(records["problem"] == p["name"]) & (records["phase"] == "timed")]
        for r in (r for r in s["rows"] if r["problem"] == p["name"]):
            d = timed[timed["method"] == r["method"]]
            assert sum(r["status_counts"].values()) == len(d) == p["steps"] * SIZES["tiny"].rounds
            assert r["success_rate"] == pytest.approx(d["success"].mean())
            median = d["wall_time_s"].median()  # NaN where no solve ran (a method out on its time limit)
            assert (r["solve_time_median_s"] is None and math.isnan(median)) or \
                r["solve_time_median_s"] == pytest.approx(median)
        # every method that ran solved the same instances: one record per (round, instance)
        assert timed.groupby("method")["instance"].apply(list).map(sorted).map(tuple).nunique() == 1


def test_the_profiles_are_those_recomputed_from_the_rows(tiny):
    s = tiny["json"]
    from workbench.report.benchmark_text import FLOORS
    names = [p["name"] for p in s["problems"]]
    for metric, floor in FLOORS.items():
        expected = _profiles_by_brute_force(s["rows"], names, metric, floor)
        got = s["profiles"][metric]
        assert set(got) == set(expected)
        for m in expected:
            assert [[pytest.approx(t), pytest.approx(r)] for t, r in expected[m]] == got[m], (metric, m)
    for kind, prof in s["profiles_by_kind"].items():
        sub = [p["name"] for p in s["problems"] if p["kind"] == kind]
        rows = [r for r in s["rows"] if r["problem"] in sub]
        exp = _profiles_by_brute_force(rows, sub, "solve_time_median_s", FLOORS["solve_time_median_s"])
        assert {m: [[pytest.approx(t), pytest.approx(r)] for t, r in v] for m, v in exp.items()} == \
            prof["solve_time_median_s"]


def test_a_user_problem_file_joins_the_profiles_like_a_built_in_one(tiny):
    s = tiny["json"]
    user = [p for p in s["problems"] if p["problem"] == "my-cart"]
    assert len(user) == 1 and user[0]["kind"] == "horizon" and user[0]["file"] and user[0]["steps"] == 3
    name = user[0]["name"]
    assert name == "my-cart:default"
    assert s["problem_counts"]["all"] == len(s["problems"]) >= 4
    builtin = [p["name"] for p in s["problems"] if not p["file"]]
    assert {"two-tanks:default@HL15", "cartpole:default@HL12", "hock-schittkowski:hs028"} <= set(builtin)
    ran = {r["method"] for r in s["rows"] if r["problem"] == name}
    assert "constrained/ipopt" in ran and "embedded/riccati-newton" in ran
    # counted in the profile's denominator: a method solving exactly the user's problem and nothing else
    # would have ρ = 1/N; here each method's ρ(∞) is its solved share over all N problems, the user's included
    n = s["problem_counts"]["all"]
    for m, pts in s["profiles"]["solve_time_median_s"].items():
        solved = sum(r["success_rate"] == 1.0 for r in s["rows"] if r["method"] == m)
        assert pts[-1][1] == pytest.approx(solved / n)
    assert any(r["problem"] == name for r in s["speed_ratios"])


def test_speed_ratios_are_the_medians_of_the_records_with_an_interval_around_them(tiny):
    s = tiny["json"]
    records = pd.read_csv(tiny["out"] / "records.csv")
    checked = 0
    for r in s["speed_ratios"]:
        if r["ratio"] is None:
            assert r["reason"]
            continue
        d = records[(records["problem"] == r["problem"]) & (records["phase"] == "timed")]
        per = lambda m: d[d["method"] == m].groupby("instance")["wall_time_s"].median()  # noqa: E731
        assert r["faster"].startswith("embedded/")
        assert r["ratio"] == pytest.approx(per(r["baseline"]).median() / per(r["faster"]).median())
        assert r["ci95"][0] <= r["ratio"] <= r["ci95"][1]
        checked += 1
    assert checked >= 2
    assert all(p["drift"] > 0 for p in s["noise"]["per_problem"])
    assert {p["method"] for p in s["noise"]["per_problem"]} == {"constrained/ipopt"}


def test_a_rerun_resumes_and_the_report_regenerates_from_the_folder(tiny, capsys):
    out = tiny["out"]
    md = (out / "report.md").read_text()
    html = (out / "report.html").read_text()
    assert md.index("Performance profiles") < md.index("Timing protocol") < md.index("<details><summary>Options")
    assert "Dolan & Moré" in md and "σ = 1 µs" in md and "bootstrap 95 %" in md and "drift" in md
    assert html.count("data:image/png;base64,") >= 4 and "<details>" in html
    strip = lambda t: "\n".join(l for l in t.splitlines() if GENERATED_PREFIX not in l)  # noqa: E731
    (out / "report.md").unlink()
    assert main(["report", str(out)]) == 0
    assert strip((out / "report.md").read_text()) == strip(md)
    res = run_benchmark("standard", [str(tiny["user"])], None, "tiny", out=out, jit=False, progress=False, report=False)
    assert res.summary["computed"] == 0 and res.summary["reused"] == len(tiny["json"]["problems"])
    assert res.summary["rows"] == tiny["json"]["rows"] and res.summary["profiles"] == tiny["json"]["profiles"]


def test_an_interrupted_benchmark_says_how_to_resume_and_finishes_on_rerun(tmp_path):
    user = tmp_path / "my_cart.py"
    user.write_text(USER)
    out = tmp_path / "out"
    methods = ["constrained/ipopt", "embedded/riccati-newton"]
    with pytest.raises(GridInterrupted, match="run the same command again") as info:
        run_benchmark("standard", [str(user)], methods, "tiny", out=out, jit=False, progress=False, stop_after=2)
    assert info.value.outcome.computed == 2 and not (out / "benchmark.json").exists()
    with pytest.raises(ValueError, match="unfinished benchmark"):
        render(out)
    res = run_benchmark("standard", [str(user)], methods, "tiny", out=out, jit=False, progress=False, report=False)
    assert res.summary["reused"] == 2 and res.summary["computed"] == 2
    assert {r["method"] for r in res.summary["rows"]} == set(methods)


def _as_from_a_terminal() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_ends_with_one_line_and_exit_130(tmp_path):
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "workbench.cli.main", "benchmark", "--size", "tiny", "--out", str(out), "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=_as_from_a_terminal, env={**os.environ, "MPLBACKEND": "Agg"})
    deadline = time.time() + 120
    while time.time() < deadline and not ((out / "runs").is_dir() and any((out / "runs").glob("*.json"))):
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, (stdout, stderr)
    assert "Traceback" not in stderr and "to resume" in stderr and "workbench benchmark standard --size tiny" in stderr


# ---------------------------------------------------------------------------------------------- input and collection
@pytest.mark.parametrize("argv, message", [
    (["benchmark", "nosuch", "--size", "tiny"], "unknown problem collection 'nosuch'; known: standard"),
    (["benchmark", "none", "--size", "tiny"], "has no problems"),
    (["benchmark", "--problems", "README.md", "--size", "tiny"], "is not a problem file"),
    (["benchmark", "--methods", "constrained/nosuch", "--size", "tiny"], "matches none of"),
    (["benchmark", "--workers", "0", "--size", "tiny"], "workers: must be a positive integer"),
])
def test_bad_input_is_one_line_and_exit_2_before_anything_runs(argv, message, tmp_path, capsys):
    assert main(argv + ["--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and message in err and len(err.splitlines()) == 1, err
    assert not (tmp_path / "o" / "runs").exists() or not any((tmp_path / "o" / "runs").iterdir())


def test_entries_and_collections_check_what_they_are_given():
    with pytest.raises(ValueError, match="horizon: must be an integer"):
        CollectionEntry("furuta", horizon=1)
    with pytest.raises(ValueError, match="sizes"):
        CollectionEntry("furuta", sizes=("huge",))
    with pytest.raises(ValueError, match="listed twice"):
        ProblemCollection("x", "", [CollectionEntry("furuta"), CollectionEntry("furuta", "default")])
    with pytest.raises(ValueError, match="reserved"):
        ProblemCollection("none", "", [])
    with pytest.raises(ValueError, match="static; it takes no horizon"):
        plan_problems_of([CollectionEntry("toy", horizon=6)])


def plan_problems_of(entries):
    with COLLECTIONS.scope():
        COLLECTIONS.add("probe", ProblemCollection("probe", "", entries))
        return plan_problems("probe", [], SIZES["full"], None, False)


def test_the_standard_collection_has_the_numbers_the_benchmark_promises():
    plan = plan_problems("standard", [], SIZES["full"], None, True)
    horizon = [p for p in plan if p["kind"] == "horizon"]
    static = [p for p in plan if p["kind"] == "static"]
    assert len(horizon) >= 12, [p["name"] for p in horizon]
    assert len({p["system"] for p in horizon}) >= 8, sorted({p["system"] for p in horizon})
    assert sum(p["constrained"] for p in horizon) >= 6
    assert len({p["system"] for p in horizon if not p["thesis"]}) >= 4
    assert len(static) >= 4 and all(p["source"] for p in plan)
    assert sum("Hock & Schittkowski" in p["source"] for p in static) >= 4
    tiny = plan_problems("standard", [], SIZES["tiny"], None, False)
    assert {p["kind"] for p in tiny} == {"horizon", "static"} and len(tiny) <= 4
    assert all(p["steps"] <= 3 for p in tiny)


# ---------------------------------------------------------------------------------------------- one look per method
def test_every_method_has_one_distinct_look_in_every_figure():
    from pathlib import Path

    from workbench import FORMULATIONS, SOLVERS
    from workbench.report.figures.style import KNOWN, method_style
    pairs = [f"{f}/{s}" for f in FORMULATIONS.names() for s in SOLVERS.names()]
    looks = [tuple(sorted(method_style(p).items())) for p in pairs]
    assert len(set(looks)) == len(pairs)  # no two methods drawn alike
    assert len(set(KNOWN.values())) == len(KNOWN) and set(KNOWN) <= set(pairs)  # the known pairs: a colour each
    assert method_style("embedded/riccati-newton") == method_style("embedded/riccati-newton")  # by name alone
    assert {method_style(f"{f}/ipopt")["linestyle"] for f in FORMULATIONS.names()} == {"-", "--", ":"}
    label = method_style("single-constraint(β=1.1)/reduced-gradient")
    assert label["linestyle"] == ":" and label["marker"] == "v"
    figures = Path(__file__).resolve().parents[1] / "workbench" / "report" / "figures"
    for module in ("compare.py", "sweep.py", "noise.py", "benchmark.py"):  # the figures that draw methods
        assert "method_style(" in (figures / module).read_text(), module


# ---------------------------------------------------------------------------------------------- the problems written for it
def test_every_hock_schittkowski_problem_reaches_its_published_optimum():
    import workbench as wb
    from workbench_problems.hock_schittkowski import OPTIMA
    definition = wb.load_problem("hock-schittkowski")
    assert set(definition.scenarios) == set(OPTIMA) and len(OPTIMA) >= 4
    for name, f_star in OPTIMA.items():
        problem = definition.scenario(name).build()
        res = wb.solve(wb.build_nlp(problem, "constrained"), "ipopt")
        assert res.success and res.max_violation <= 1e-8, name
        assert abs(res.cost - f_star) <= 1e-7 * max(1.0, abs(f_star)), (name, res.cost, f_star)


@pytest.mark.parametrize("problem, scenario, bound", [("quadrotor", "default", 1.1 * 0.486 * 9.81 / 2),
                                                       ("vdp-rhc", "default", 300.0), ("robot3-rhc", "default", 100.0)])
def test_the_new_horizon_problems_have_their_bounds_active(problem, scenario, bound):
    import workbench as wb
    comp = wb.compare(problem, scenario=scenario, methods=["constrained/ipopt"], steps=20, jit=False, progress=False)
    assert comp.rows[0].success_rate == 1.0
    assert comp.records["max_abs_control"].max() == pytest.approx(bound, rel=1e-6)  # the optimum sits on the bound
    unbounded = "unbounded"
    free = wb.compare(problem, scenario=unbounded, methods=["constrained/ipopt"], steps=20, jit=False, progress=False)
    assert free.records["max_abs_control"].max() > 1.2 * bound  # without it the optimum goes beyond
