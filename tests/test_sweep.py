"""Sweeps: validation naming the bad key, serial == LocalCluster, resume after a kill, load_sweep."""
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from workbench.cli.main import main
from workbench.experiments.grid.sweep import load_spec, load_sweep, run_id, run_sweep, sweep_dataset

SMALL = """
[sweep]
name = "small"
jit = false
[grid]
problem = ["furuta"]
method = ["constrained/ipopt", "embedded/gradient-newton"]
horizon = [4, 6]
steps = [{steps}]
"""


def _as_from_a_terminal() -> None:
    """In the child before exec: SIGINT back to its default. A command started in the background
    by a non-interactive shell (CI launched with `&`) inherits SIGINT ignored, and Python keeps an
    ignored SIGINT ignored, so a Ctrl-C test would test the launcher, not the workbench."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


CART = textwrap.dedent('''
    import os, time
    from workbench import Model, HorizonProblem, costs
    from workbench.experiments.problems import ProblemDefinition, Scenario, Method

    model = Model.from_inverse_dynamics("cart", ["x"], {"m": (2.0, "mass [kg]")},
                                        lambda q, qd, qdd, p: [p["m"] * qdd[0]])

    def build():
        time.sleep(float(os.environ.get("CART_SLEEP", "0")))  # a slow run, for the interrupt tests
        return HorizonProblem(model, 5, 0.01, lambda q, qr: costs.quadratic(qr - q, 1e-2),
                              lambda u: costs.quadratic(u, 10.0), reference=lambda t: [0.1 * t])

    PROBLEM = ProblemDefinition("cart", "a cart", {"default": Scenario("default", "ramp", build, steps=2)},
                                methods=[Method("embedded", "gradient-newton"), Method("constrained", "ipopt")])
''')


@pytest.fixture()
def cart(tmp_path) -> Path:
    path = tmp_path / "cart.py"
    path.write_text(CART)
    return path


def _cli(*args: str) -> list[str]:
    """The `workbench` command in a fresh interpreter."""
    return [sys.executable, "-c", "import sys; from workbench.cli import main; sys.exit(main(sys.argv[1:]))", *args]


def _children_gone(children, timeout: float = 3.0) -> bool:
    import psutil

    def gone(p) -> bool:
        try:
            return p.status() == psutil.STATUS_ZOMBIE
        except psutil.NoSuchProcess:
            return True
    deadline = time.monotonic() + timeout
    while not all(gone(p) for p in children):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def _files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted((folder / "runs").glob("*.json")) if not p.name.startswith(".")}


@pytest.mark.parametrize("text, key", [
    ("[sweep]\nname='x'\n[grid]\nproblem=['furuta']\nhorizn=[4]", "grid.horizn"),
    ("[sweep]\nname='x'\n[grid]\nproblem=['furuta']\nhorizon=[2]", "grid.horizon"),
    ("[sweep]\nname='x'\n[grid]\nproblem=['furuta']\nhorizon=['six']", "grid.horizon"),
    ("[sweep]\nname='x'\n[grid]\nproblem=['furuta']\ndt=[-1e-3]", "grid.dt"),
    ("[sweep]\nname='x'\n[grid]\nproblem=['furuta']\nsteps=[0]", "grid.steps"),
    ("[sweep]\nname='x'\n[grid]\nproblem=['nosuch']", "grid.problem"),
    ("[sweep]\nname='x'\n[grid]\nproblem=['furuta']\nscenario=['nosuch']", "grid.scenario"),
    ("[sweep]\nname='x'\n[grid]\nproblem=['furuta']\nmethod=['embedded/nothing']", "grid.methods"),
    ("[sweep]\nname='x'\n[grid]\nproblem=['toy']\nhorizon=[6]", "grid.horizon"),
    ("[sweep]\nname='x'\nkind='nope'\n[grid]\nproblem=['toy']", "sweep.kind"),
    ("[sweep]\nname='x'\njit='yes'\n[grid]\nproblem=['toy']", "sweep.jit"),
    ("[sweep]\nname='x'\ncolour=1\n[grid]\nproblem=['toy']", "sweep.colour"),
    ("[sweep]\n[grid]\nproblem=['toy']", "sweep.name"),
    ("[sweep]\nname='x'", "grid"),
    ("[sweep]\nname='x'\n[grid]\nproblem=['toy']\n[extra]\na=1", "extra"),
    ("[sweep]\nname='x'\n[grid]\nproblem=[]", "grid.problem"),
    ("[sweep]\nname='x'\nkind='experiment'\n[grid]\nexperiment=['furuta-adaptive-rhc']\nstepz=[10]", "grid.stepz"),
    ("[sweep]\nname='x'\nkind='experiment'\n[grid]\nexperiment=['furuta-adaptive-rhc']\n[args]\nsteps='many'",
     "args.steps"),
    ("[sweep\nname='x'", "sweep: not valid TOML"),
])
def test_malformed_sweep_names_the_key(text, key):
    with pytest.raises(ValueError, match=key.replace(".", r"\.")):
        load_spec(text + "\n")


def test_cli_reports_malformed_file_and_dry_run(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[sweep]\nname='x'\n[grid]\nproblem=['furuta']\nhorizon=[0]\n")
    assert main(["sweep", str(bad)]) == 2
    assert "grid.horizon" in capsys.readouterr().err
    good = tmp_path / "good.toml"
    good.write_text(SMALL.format(steps=2))
    assert main(["sweep", str(good), "--dry-run", "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "4 runs, 0 already" in out and out.count("[todo]") == 4
    assert not (tmp_path / "o").exists()  # a dry run writes nothing


def test_grid_union_and_method_expansion():
    spec = load_spec(textwrap.dedent("""
        [sweep]
        name = "u"
        [[grid]]
        problem = "toy"
        method = ["single-constraint"]
        [[grid]]
        problem = "furuta"
        method = "embedded/gradient-newton"
        horizon = [4, 8]
        dt = 2e-3
        seed = [0, 1]
    """))
    toy = [r for r in spec.runs if r["problem"] == "toy"]
    assert {r["method"] for r in toy} == {"single-constraint(β=2)/reduced-gradient",
                                          "single-constraint(β=1.1)/reduced-gradient"}
    assert all(r["horizon"] is None for r in toy)
    assert len([r for r in spec.runs if r["problem"] == "furuta"]) == 4
    assert len({run_id(r) for r in spec.runs}) == len(spec.runs)


def test_serial_processes_and_dask_give_the_same_results(tmp_path, cart):
    spec = load_spec(f"[sweep]\nname='e'\njit=false\n[grid]\nproblem=['{cart}']\nhorizon=[4, 6]\n", [cart])
    a = run_sweep(spec, out=tmp_path / "serial", serial=True, progress=False, report=False)
    b = run_sweep(spec, out=tmp_path / "processes", workers=2, progress=False, report=False)
    c = run_sweep(spec, out=tmp_path / "dask", workers=2, executor="dask", progress=False, report=False)
    assert [(o.computed, o.errors, o.lost) for o in (a, b, c)] == [(4, 0, 0)] * 3
    modes = [json.loads((tmp_path / f / "config.json").read_text())["execution"]["mode"]
             for f in ("serial", "processes", "dask")]
    assert modes == ["serial", "processes", "local-cluster"]
    key = ["id", "step"]
    sa = load_sweep(tmp_path / "serial", "step").sort_values(key).reset_index(drop=True)
    for other in ("processes", "dask"):
        sb = load_sweep(tmp_path / other, "step").sort_values(key).reset_index(drop=True)
        assert list(sa["id"]) == list(sb["id"]) and len(sa) == 4 * 2
        for col in ("success", "iterations", "status"):
            assert list(sa[col]) == list(sb[col])
        np.testing.assert_allclose(sa["cost"], sb["cost"], rtol=1e-12, atol=1e-300)
        np.testing.assert_allclose(sa["max_violation"], sb["max_violation"], rtol=1e-9, atol=1e-14)
        workers = {json.loads(p.read_text())["worker"] for p in (tmp_path / other / "runs").glob("*.json")}
        assert len(workers) >= 1 and all(not w.endswith(f":{os.getpid()}") for w in workers)
    # one table; the cross-method gap: both methods reach the same optimum on these instances
    t = load_sweep(tmp_path / "processes")
    assert len(t) == 4 and set(t["horizon"]) == {4, 6} and (t["status"] == "ok").all()
    assert (t["cost_gap_max"] < 1e-6).all()
    ds = sweep_dataset(tmp_path / "processes", ["solve_time_median_s", "cost_gap_median"])
    assert ds["solve_time_median_s"].sizes["horizon"] == 2  # (the report of a sweep: tests/test_report.py)


def test_interrupted_sweep_resumes_every_run_exactly_once(tmp_path, cart):
    spec = load_spec(f"[sweep]\nname='r'\njit=false\n[grid]\nproblem=['{cart}']\nhorizon=[4, 6]\n", [cart])
    out = tmp_path / "o"
    first = run_sweep(spec, out=out, serial=True, progress=False, stop_after=3, report=False)
    assert first.computed == 3
    before = _files(out)
    index = json.loads((out / "index.json").read_text())
    assert index["finished"] == 3 and index["total"] == 4
    seen = []
    second = run_sweep(spec, out=out, workers=2, progress=False, on_result=lambda r: seen.append(r["id"]),
                       report=False)
    assert (second.skipped, second.computed) == (3, 1)
    after = _files(out)
    assert len(after) == 4 and all(after[k] == v for k, v in before.items())  # nothing recomputed
    assert seen == [i for i in map(run_id, spec.runs) if f"{i}.json" not in before]
    third = run_sweep(spec, out=out, serial=True, progress=False, report=False)
    assert (third.skipped, third.computed) == (4, 0)


def test_sweep_killed_with_sigkill_leaves_no_worker_and_resumes(tmp_path, cart, monkeypatch):
    import psutil

    sweep = tmp_path / "s.toml"
    sweep.write_text(f"[sweep]\nname='k'\njit=false\n[grid]\nproblem=['{cart}']\nhorizon=[4, 5, 6]\n")
    out = tmp_path / "out"
    proc = subprocess.Popen(_cli("sweep", str(sweep), "--workers", "2", "--quiet", "--out", str(out),
                                 "--problem-file", str(cart)),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env={**os.environ, "CART_SLEEP": "0.4"})
    try:
        deadline = time.time() + 60
        while time.time() < deadline and len(_files(out) if (out / "runs").is_dir() else {}) < 1:
            time.sleep(0.02)
        children = psutil.Process(proc.pid).children(recursive=True)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait()
    assert len(children) == 2 and _children_gone(children), "a worker survived its driver"
    before = _files(out)
    assert 1 <= len(before) < 6, "the sweep was not interrupted midway"
    for rec in map(json.loads, before.values()):
        assert rec["status"] == "ok"  # complete files only
    res = run_sweep(load_spec(sweep, [cart]), out=out, serial=True, progress=False, report=False)
    assert res.skipped == len(before) and res.computed == 6 - len(before)
    after = _files(out)
    assert len(after) == 6 and all(after[k] == v for k, v in before.items())


def test_a_run_that_raises_is_stored_as_error_and_retried_on_request(tmp_path):
    prob = tmp_path / "flaky.py"
    prob.write_text(textwrap.dedent('''
        import os
        from workbench import Model, HorizonProblem, costs
        from workbench.experiments.problems import ProblemDefinition, Scenario, Method

        model = Model.from_inverse_dynamics("cart", ["x"], {"m": (2.0, "mass [kg]")},
                                            lambda q, qd, qdd, p: [p["m"] * qdd[0]])

        def build():
            if os.environ.get("FLAKY_FAIL"):
                raise RuntimeError("scenario build failed on purpose")
            return HorizonProblem(model, 5, 0.01, lambda q, qr: costs.quadratic(qr - q, 1e-2),
                                  lambda u: costs.quadratic(u, 10.0), reference=lambda t: [0.1 * t])

        PROBLEM = ProblemDefinition("cart", "a cart", {"default": Scenario("default", "ramp", build, steps=2)},
                                    methods=[Method("embedded", "gradient-newton")])
    '''))
    text = f"[sweep]\nname='f'\n[grid]\nproblem=['{prob}']\nhorizon=[4, 5]\n"
    spec = load_spec(text, [prob])  # a problem file only when given explicitly
    os.environ["FLAKY_FAIL"] = "1"
    try:
        res = run_sweep(spec, out=tmp_path / "o", serial=True, progress=False)
    finally:
        del os.environ["FLAKY_FAIL"]
    assert (res.computed, res.errors) == (2, 2)
    t = load_sweep(tmp_path / "o")
    assert (t["status"] == "error").all() and t["error"].str.contains("on purpose").all()
    assert run_sweep(spec, out=tmp_path / "o", serial=True, progress=False).computed == 0
    again = run_sweep(spec, out=tmp_path / "o", serial=True, progress=False, retry_failed=True)
    assert (again.computed, again.errors) == (2, 0)
    assert (load_sweep(tmp_path / "o")["status"] == "ok").all()


def test_a_killed_worker_loses_nothing_and_an_existing_scheduler_is_used(tmp_path):
    """A worker process dies in the middle of a run (os._exit): a fresh worker reruns it, the
    driver stores every run exactly once. The same grid then runs on an existing Dask scheduler."""
    from dask.distributed import LocalCluster

    marker = tmp_path / "killed-once"
    prob = tmp_path / "killer.py"
    prob.write_text(textwrap.dedent(f'''
        import os
        from pathlib import Path
        from workbench import Model, HorizonProblem, costs
        from workbench.experiments.problems import ProblemDefinition, Scenario, Method

        model = Model.from_inverse_dynamics("cart", ["x"], {{"m": (2.0, "mass [kg]")}},
                                            lambda q, qd, qdd, p: [p["m"] * qdd[0]])

        def build():
            marker = Path({str(marker)!r})
            if os.environ.get("SWEEP_KILL", str(os.getpid())) != str(os.getpid()) and not marker.exists():
                marker.write_text(str(os.getpid()))
                os._exit(1)  # the worker process dies mid-run
            return HorizonProblem(model, 5, 0.01, lambda q, qr: costs.quadratic(qr - q, 1e-2),
                                  lambda u: costs.quadratic(u, 10.0), reference=lambda t: [0.1 * t])

        PROBLEM = ProblemDefinition("cart", "a cart", {{"default": Scenario("default", "ramp", build, steps=2)}},
                                    methods=[Method("embedded", "gradient-newton"), Method("constrained", "ipopt")])
    '''))
    spec = load_spec(f"[sweep]\nname='k'\njit=false\n[grid]\nproblem=['{prob}']\nhorizon=[4, 5, 6]\n", [prob])
    os.environ["SWEEP_KILL"] = str(os.getpid())  # any process but this driver dies once
    try:
        res = run_sweep(spec, out=tmp_path / "o", workers=2, progress=False, report=False)
    finally:
        del os.environ["SWEEP_KILL"]
    assert marker.exists(), "no worker was killed"
    assert (res.computed, res.errors, res.lost) == (6, 0, 0)
    assert len(_files(tmp_path / "o")) == 6 and (load_sweep(tmp_path / "o")["status"] == "ok").all()

    with LocalCluster(n_workers=1, processes=False, dashboard_address=":0") as cluster:
        other = run_sweep(spec, out=tmp_path / "s", scheduler=cluster.scheduler_address, progress=False,
                          report=False)
    assert other.computed == 6
    cfg = json.loads((tmp_path / "s" / "config.json").read_text())
    assert cfg["execution"] == {"mode": "scheduler", "scheduler": cluster.scheduler_address}
    a = load_sweep(tmp_path / "o", "step").sort_values(["id", "step"])
    b = load_sweep(tmp_path / "s", "step").sort_values(["id", "step"])
    np.testing.assert_allclose(a["cost"].to_numpy(), b["cost"].to_numpy(), rtol=1e-12)


@pytest.mark.parametrize("path", sorted((Path(__file__).resolve().parents[1] / "sweeps").glob("*.toml")),
                         ids=lambda p: p.stem)
def test_shipped_sweep_files_are_valid(path):
    spec = load_spec(path)
    assert spec.runs and len({run_id(r) for r in spec.runs}) == len(spec.runs)


def test_experiment_sweep_runs_each_experiment_into_its_own_folder(tmp_path):
    text = textwrap.dedent("""
        [sweep]
        name = "sat"
        kind = "experiment"
        [args]
        steps = 50
        no_figures = true
        no_progress = true
        [grid]
        experiment = ["vdp-saturation"]
        amplitude = ["small", "big"]
    """)
    res = run_sweep(text, out=tmp_path, serial=True, progress=False)
    assert (res.computed, res.errors) == (2, 0)
    t = load_sweep(tmp_path)
    assert set(t["amplitude"]) == {"small", "big"} and (t["status"] == "ok").all()
    assert t["steps"].tolist() == [50, 50] and t["finite"].all()
    for rid in t["id"]:
        assert (tmp_path / "runs" / rid / "log_adaptive.nc").is_file()
    assert "Sweep: sat" in (tmp_path / "report.md").read_text()


def test_ctrl_c_stops_within_two_seconds_and_resumes(tmp_path, cart):
    sweep = tmp_path / "s.toml"
    sweep.write_text(f"[sweep]\nname='c'\njit=false\n[grid]\nproblem=['{cart}']\nhorizon=[4, 5, 6]\n")
    out = tmp_path / "out"
    proc = subprocess.Popen(_cli("sweep", str(sweep), "--workers", "2", "--quiet", "--out", str(out),
                                 "--problem-file", str(cart)),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=_as_from_a_terminal,
                            env={**os.environ, "CART_SLEEP": "0.4"})
    deadline = time.time() + 60
    while time.time() < deadline and len(_files(out) if (out / "runs").is_dir() else {}) < 1:
        time.sleep(0.02)
    tic = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the driver and its workers get it
    stdout, stderr = proc.communicate(timeout=60)
    stopped = time.monotonic() - tic
    before = _files(out)
    assert 1 <= len(before) < 6, "the sweep was not interrupted midway"
    assert proc.returncode == 130 and stopped < 2.0, (proc.returncode, stopped, stderr)
    assert "Traceback" not in stderr and not stdout.strip()
    assert [line for line in stderr.strip().splitlines() if "%|" not in line] == [
        f"interrupted: {len(before)} of 6 runs are stored in {out / 'runs'}; run the same command again to resume "
        "(finished runs are not recomputed)"]
    index = json.loads((out / "index.json").read_text())
    assert index["finished"] == len(before) and index["total"] == 6
    res = run_sweep(load_spec(sweep, [cart]), out=out, workers=2, progress=False, report=False)
    assert res.skipped == len(before) and res.computed == 6 - len(before)
    after = _files(out)
    assert len(after) == 6 and all(after[k] == v for k, v in before.items())


def test_a_folder_from_before_owners_is_adopted_only_by_its_own_kind_and_name(tmp_path):
    """adopt_folder (shared by sweeps and benchmarks): config.json must name the kind and the name."""
    import json as _json

    from workbench.experiments.folders import adopt_folder, folder_owner

    (tmp_path / "config.json").write_text(_json.dumps({"kind": "benchmark", "collection": "standard"}))
    adopt_folder(tmp_path, "sweep", "standard")
    adopt_folder(tmp_path, "benchmark", "other", name_key="collection")
    assert folder_owner(tmp_path) is None
    adopt_folder(tmp_path, "benchmark", "standard", name_key="collection")
    assert folder_owner(tmp_path) == ("benchmark", "standard")
