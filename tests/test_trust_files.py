"""The second round of bad inputs that concern files and folders, case by case: typed reading
of every file (a folder, a sweep file, a stored run or a log of the wrong shape is one error
naming the file and the field; a sweep file never imports code; a resume never counts an
unreadable run as done) and one folder, one run (a folder of another run refused, --overwrite
replaces it whole, a lock held for the run, two runs at once: one wins whole). The other
mechanisms are tests/test_trust_cases.py."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import workbench as wb
from workbench.cli.main import main

from cli_checks import one_error_line as _one_error_line, run_cli as _cli

EVIL = "from pathlib import Path\nPath({marker!r}).write_text('ran')\n"


# ------------------------------------------------------------- 5. typed reading of every file
@pytest.fixture(scope="module")
def saved(tmp_path_factory) -> Path:
    comp = wb.compare("toy", methods=["constrained/ipopt"], steps=2, progress=False, jit=False)
    return comp.save(tmp_path_factory.mktemp("saved") / "toy")


def _copy(saved: Path, tmp_path: Path) -> Path:
    folder = tmp_path / "copy"
    shutil.copytree(saved, folder)
    return folder


def _edit_json(name: str, change):
    def edit(folder: Path) -> None:
        data = json.loads((folder / name).read_text())
        (folder / name).write_text(json.dumps(change(data)))
    return edit


FILES = [
    ("summary.json without its rows", _edit_json("summary.json", lambda d: {k: v for k, v in d.items() if k != "summary"}),
     r"summary\.json: summary: missing"),
    ("a number written as text", _edit_json("summary.json", lambda d: {**d, "summary": [
        {**d["summary"][0], "solve_time_median_s": "fast"}]}),
     r"summary\.json: summary\[0\]\.solve_time_median_s: expected a number or null, got 'fast'"),
    ("a row without its method", _edit_json("summary.json", lambda d: {**d, "summary": [
        {k: v for k, v in d["summary"][0].items() if k != "method"}]}), r"summary\[0\]\.method: missing"),
    ("config.json that is a JSON list", lambda f: (f / "config.json").write_text("[1, 2]"),
     r"config\.json: the file: expected an object, got \[1, 2\]"),
    ("config.json without its methods", _edit_json("config.json", lambda d: {k: v for k, v in d.items() if k != "methods"}),
     r"config\.json: methods: missing"),
    ("config.json steps as text", _edit_json("config.json", lambda d: {**d, "steps": "two"}),
     r"config\.json: steps: expected an integer, got 'two'"),
    ("a missing records.csv", lambda f: (f / "records.csv").unlink(), r"records\.csv: missing"),
    ("records.csv without a column", lambda f: (f / "records.csv").write_text("method,step\nx,0\n"),
     r"records\.csv: column success: missing"),
    ("records.csv with words for times", lambda f: _words_for_times(f),
     r"records\.csv: column wall_time_s: expected numbers, got 'slow'"),
    ("a reproduce kind on a comparison folder", _edit_json("config.json", lambda d: {**d, "kind": "reproduce"}),
     r"summary\.json: (size|rows): missing"),
    ("a sweep kind on a comparison folder", _edit_json("config.json", lambda d: {**d, "kind": "sweep"}),
     r"config\.json: name: missing"),
    ("a kind with no renderer", _edit_json("config.json", lambda d: {**d, "kind": "os.system"}), r"has no renderer"),
]


def _words_for_times(folder: Path) -> None:
    import pandas as pd
    table = pd.read_csv(folder / "records.csv")
    table["wall_time_s"] = "slow"
    table.to_csv(folder / "records.csv", index=False)


@pytest.mark.parametrize("case, spoil, match", FILES, ids=[c[0] for c in FILES])
def test_a_folder_of_the_wrong_shape_is_one_error_naming_file_and_field(case, spoil, match, saved, tmp_path, capsys):
    folder = _copy(saved, tmp_path)
    spoil(folder)
    with pytest.raises(ValueError, match=match):
        wb.render_report(folder)
    assert main(["report", str(folder)]) == 2
    _one_error_line(2, capsys.readouterr().err, "report")


def test_report_on_a_read_only_folder_says_so(saved, tmp_path, user_permissions):
    folder = _copy(saved, tmp_path)
    folder.chmod(0o555)
    try:
        with pytest.raises(ValueError, match="not writable"):
            wb.render_report(folder)
    finally:
        folder.chmod(0o755)


def test_a_sweep_file_never_imports_a_problem_file_it_names(tmp_path, capsys, monkeypatch):
    marker = tmp_path / "imported"
    evil = tmp_path / "evil.py"
    evil.write_text(EVIL.format(marker=str(marker)))
    spec = tmp_path / "s.toml"
    spec.write_text(f"[sweep]\nname='s'\n[grid]\nproblem=['{evil}']\n")
    with pytest.raises(ValueError, match=r"grid\.problem: .* is a file; a sweep file names registered problems only"):
        wb.plan_sweep(spec)
    with pytest.raises(ValueError, match="names registered problems only"):
        wb.run_sweep(spec, out=tmp_path / "o", serial=True, progress=False)
    rc, _, err = _cli(["sweep", str(spec), "--dry-run"], capsys, monkeypatch, tmp_path)
    _one_error_line(rc, err, "registered problems only")
    assert not marker.exists(), "the sweep file's problem file was imported"


def test_a_problem_file_given_on_the_command_line_may_be_swept(tmp_path, capsys, monkeypatch):
    prob = tmp_path / "cart.py"
    prob.write_text(textwrap.dedent('''
        from workbench import HorizonProblem, Method, Model, ProblemDefinition, Scenario, costs
        model = Model.from_inverse_dynamics("cart", ["x"], {"m": (2.0, "kg")}, lambda q, qd, qdd, p: [p["m"] * qdd[0]])
        PROBLEM = ProblemDefinition("cart", "a cart", {"default": Scenario("default", "ramp", lambda: HorizonProblem(
            model, 5, 0.01, lambda q, r: costs.quadratic(r - q, 1e-2), reference=lambda t: [0.1 * t]), steps=2)},
            methods=[Method("constrained", "ipopt")])
    '''))
    spec = tmp_path / "s.toml"
    spec.write_text("[sweep]\nname='s'\n[grid]\nproblem=['cart']\nhorizon=[4, 5]\n")  # by its problem's name
    rc, out, err = _cli(["sweep", str(spec), "--problem-file", str(prob), "--dry-run"], capsys, monkeypatch, tmp_path)
    assert rc == 0 and out.count("[todo]") == 2, err


def test_a_sweep_without_runs_is_refused(tmp_path):
    with pytest.raises(ValueError, match=r"grid: empty"):
        wb.plan_sweep("grid = []\n[sweep]\nname='x'\n")
    with pytest.raises(ValueError, match=r"grid\.problem: the list of values is empty"):
        wb.plan_sweep("[sweep]\nname='x'\n[grid]\nproblem = []\n")


def test_a_resume_never_counts_an_unreadable_run_as_done(tmp_path, capsys):
    text = "[sweep]\nname='r'\njit=false\n[grid]\nproblem=['toy']\nmethod=['constrained/ipopt']\nsteps=[1, 2]\n"
    out = tmp_path / "o"
    first = wb.run_sweep(text, out=out, serial=True, progress=False, report=False)
    assert first.computed == 2
    files = sorted((out / "runs").glob("*.json"))
    files[0].write_text("")  # emptied (an editor, a full disk)
    files[1].write_text(json.dumps({"id": files[1].stem}))  # of another shape
    plan = wb.plan_sweep(text, out=out)
    assert [done for _, _, done in plan.runs()] == [False, False]
    again = wb.run_sweep(text, out=out, serial=True, progress=False, report=False)
    assert (again.skipped, again.computed) == (0, 2)
    err = capsys.readouterr().err
    assert "not a finished run (it is recomputed)" in err
    assert all(json.loads(p.read_text())["status"] == "ok" for p in files)


def test_a_study_record_of_another_shape_is_recomputed(tmp_path):
    from workbench.experiments.grid.runner import Task, make_executor, run_grid
    from workbench.report.schemas import STUDY_RUN

    (tmp_path / "runs").mkdir()
    (tmp_path / "runs" / "a.json").write_text("[]")
    outcome = run_grid([Task("a", 1)], _double, tmp_path, executor=make_executor("serial"), progress=False,
                       schema={"type": "object", "required": ["value"]})
    assert (outcome.reused, outcome.computed) == (0, 1)
    assert json.loads((tmp_path / "runs" / "a.json").read_text()) == {"value": 2}
    assert STUDY_RUN["required"] == ["case", "metrics", "wall_time"]


def _double(x):
    return {"value": 2 * x}


def test_a_broken_log_is_named(tmp_path):
    from workbench.loop.log import load_log

    (tmp_path / "log.nc").write_bytes(b"not a netcdf file")
    with pytest.raises(ValueError, match=r"log\.nc: not a readable log"):
        load_log(tmp_path)
    (tmp_path / "log.config.json").write_text(json.dumps({"dt": "fast"}))
    with pytest.raises(ValueError, match=r"log\.config\.json: dt: expected a number"):
        load_log(tmp_path)


# ------------------------------------------------------------- 2. one folder, one run
def test_a_folder_holding_a_run_is_refused_and_overwrite_replaces_it_whole(capsys, monkeypatch, tmp_path):
    rc, _, err = _cli(["simulate", "vdp-saturation", "--steps", "30", "--no-figures", "--quiet", "--out", "run"],
                      capsys, monkeypatch, tmp_path)
    assert rc == 0, err
    before = sorted(p.name for p in (tmp_path / "run").iterdir())
    assert "log_adaptive.nc" in before
    rc, _, err = _cli(["compare", "toy", "--methods", "constrained/ipopt", "--steps", "1", "--no-jit", "--quiet",
                       "--out", "run"], capsys, monkeypatch, tmp_path)
    _one_error_line(rc, err, "already holds")
    assert "--overwrite" in err and "'run' already holds files of another run (config.json" in err
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == before  # untouched
    rc, _, err = _cli(["compare", "toy", "--methods", "constrained/ipopt", "--steps", "1", "--no-jit", "--quiet",
                       "--out", "run", "--overwrite"], capsys, monkeypatch, tmp_path)
    assert rc == 0, err
    after = {p.name for p in (tmp_path / "run").iterdir()}
    assert "records.csv" in after and not any(n.startswith("log_") for n in after)  # nothing of the old run
    assert json.loads((tmp_path / "run" / "config.json").read_text())["kind"] == "comparison"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no temporary folder, no lock left


def test_json_inside_the_results_folder_is_refused(capsys, monkeypatch, tmp_path):
    rc, _, err = _cli(["compare", "toy", "--out", "r", "--json", "r/summary.json"], capsys, monkeypatch, tmp_path)
    _one_error_line(rc, err, "inside the results folder")
    assert list(tmp_path.iterdir()) == []


def test_result_save_refuses_a_folder_of_another_run_unless_overwrite(tmp_path):
    res = wb.run_experiment("toy-gram-schmidt", rounds=1, progress=False, figures=False)
    folder = res.save(tmp_path / "out")
    (folder / "mine.txt").write_text("keep me")
    with pytest.raises(ValueError, match=r"out: .*out' already holds files of another run \(config\.json"):
        res.save(folder)
    res.save(folder, overwrite=True)
    assert not (folder / "mine.txt").exists() and (folder / "summary.json").is_file()


def test_a_lock_left_by_a_killed_run_is_taken_over(tmp_path):
    (tmp_path / ".out.lock").write_text(json.dumps({"pid": 2 ** 22 + 12345, "host": os.uname().nodename}))
    res = wb.run_experiment("toy-gram-schmidt", rounds=1, progress=False, figures=False, out=tmp_path / "out")
    assert (tmp_path / "out" / "summary.json").is_file() and res.summary
    assert not (tmp_path / ".out.lock").exists()


def test_a_folder_being_written_is_refused(tmp_path):
    from workbench.experiments.folders import claim_folder

    with claim_folder(tmp_path / "out"):
        (tmp_path / ".out.lock").write_text(json.dumps({"pid": os.getppid(), "host": os.uname().nodename}))
        with pytest.raises(ValueError, match=r"is being written by another run \(pid"):
            wb.run_experiment("toy-gram-schmidt", rounds=1, progress=False, out=tmp_path / "out")


def test_two_runs_on_one_folder_one_wins_whole(tmp_path):
    """Started together on the same folder: one exits 0, the other 2 with one line; the folder
    holds the files of exactly one of them."""
    cmd = [sys.executable, "-c", "import sys; from workbench.cli import main; sys.exit(main(sys.argv[1:]))"]
    runs = [cmd + ["compare", "toy", "--methods", "constrained/ipopt", "--steps", "1", "--no-jit", "--quiet", "--out",
                   "same"],
            cmd + ["simulate", "vdp-saturation", "--steps", "30", "--no-figures", "--quiet", "--out", "same"]]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    procs = [subprocess.Popen(r, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
             for r in runs]
    results = [(p.wait(timeout=300), p.stderr.read()) for p in procs]
    codes = sorted(rc for rc, _ in results)
    assert codes == [0, 2], results
    loser = next(err for rc, err in results if rc == 2)
    assert [line for line in loser.splitlines() if line.strip()][-1].startswith("error: ")
    names = {p.name for p in (tmp_path / "same").iterdir()}
    kind = json.loads((tmp_path / "same" / "config.json").read_text())["kind"]
    if kind == "comparison":
        assert "records.csv" in names and not any(n.startswith("log_") for n in names)
    else:
        assert "log_adaptive.nc" in names and "records.csv" not in names
    assert sorted(p.name for p in tmp_path.iterdir()) == ["same"]


def test_a_sweep_resumes_in_its_own_folder_but_not_in_another_runs(tmp_path):
    text = "[sweep]\nname='own'\njit=false\n[grid]\nproblem=['toy']\nmethod=['constrained/ipopt']\nsteps=[1]\n"
    first = wb.run_sweep(text, out=tmp_path / "o", serial=True, progress=False, report=False)
    again = wb.run_sweep(text, out=tmp_path / "o", serial=True, progress=False, report=False)
    assert (first.computed, again.skipped, again.computed) == (1, 1, 0)
    other = text.replace("'own'", "'other'")
    with pytest.raises(ValueError, match="already holds a sweep 'own'"):
        wb.run_sweep(other, out=tmp_path / "o", serial=True, progress=False)
    replaced = wb.run_sweep(other, out=tmp_path / "o", serial=True, progress=False, report=False, overwrite=True)
    assert (replaced.skipped, replaced.computed) == (0, 1)
