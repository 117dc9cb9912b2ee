"""Trust at the boundary: a results folder never runs code, bad input is a clear ValueError (or a
one-line CLI error) before anything is computed, whatever the input — checked on listed cases
and on random ones (Hypothesis)."""
from __future__ import annotations

import json
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import workbench as wb
from workbench.cli.main import build_parser, main
from workbench.cli.options import options_from_namespace
from workbench.experiments.problems import all_experiments
from workbench.experiments.grid.study import all_studies
from workbench.report.renderers import render

EXPERIMENTS = all_experiments()
STUDIES = all_studies()
OPTION_CLASSES = {**{n: e.options for n, e in EXPERIMENTS.items()}, **{f"study {n}": s.options for n, s in STUDIES.items()}}

# junk of every kind: wrong types, non-finite and extreme numbers, empty and odd strings, containers
JUNK = st.one_of(st.none(), st.booleans(), st.integers(-10**12, 10**12), st.floats(allow_nan=True, allow_infinity=True),
                 st.text(max_size=8), st.lists(st.integers(-3, 3), max_size=3), st.dictionaries(st.text(max_size=3),
                                                                                                st.integers(), max_size=2))


# ------------------------------------------------------------------------------- no code from data
@pytest.mark.parametrize("config", [{"kind": "shutil:rmtree"}, {"kind": "os:system"}, {"kind": ["list"]},
                                    {"kind": "comparison", "renderer": "shutil:rmtree"}])
def test_a_hostile_results_folder_runs_no_code(tmp_path, config, capsys):
    folder = tmp_path / "received"
    folder.mkdir()
    (folder / "config.json").write_text(json.dumps(config))
    (folder / "keep.txt").write_text("still here")
    with pytest.raises(ValueError, match="report"):
        render(folder)
    assert main(["report", str(folder)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: report") and err.count("\n") == 1 and "Traceback" not in err
    assert (folder / "keep.txt").read_text() == "still here"


def test_corrupt_json_in_a_folder_is_named(tmp_path):
    (tmp_path / "config.json").write_text('{"kind": "comparison"')
    with pytest.raises(ValueError, match=r"config\.json is not valid JSON"):
        render(tmp_path)


def test_a_sweep_file_names_only_registered_things(tmp_path):
    spec = tmp_path / "evil.toml"
    spec.write_text("[sweep]\nname='x'\nkind='experiment'\n[grid]\nexperiment=['os.system']\n")
    with pytest.raises(ValueError, match="unknown experiment 'os.system'"):
        wb.run_sweep(spec, out=tmp_path / "o", serial=True, progress=False)


# ------------------------------------------------------------------------------- listed bad inputs
BAD_CLI = [
    (["compare", "toy", "--methods", ""], "methods"),
    (["compare", "toy", "--steps", "0"], "steps"),
    (["compare", "furuta", "--scenario", "nope"], "unknown scenario"),
    (["simulate", "vdp-filters-vs-ukf", "--omega", "nan"], "omega"),
    (["simulate", "vdp-filters-vs-ukf", "--t-end", "inf"], "t_end"),
    (["simulate", "vdp-filters-vs-ukf", "--warmup", "nan"], "warmup"),
    (["simulate", "vdp-filters-vs-ukf", "--seed", "-1"], "seed"),
    (["simulate", "furuta-adaptive-rhc", "--max-iter", "-1"], "max_iter"),
    (["simulate", "furuta-adaptive-rhc", "--solver-options", '{"max_iter": "abc"}', "--steps", "2"], "max_iter"),
    (["simulate", "furuta-adaptive-rhc", "--solver", "ipopt", "--formulation", "constrained", "--solver-options",
      '{"max_iter": -1}', "--steps", "2"], "max_iter"),
    (["simulate", "furuta-adaptive-rhc", "--solver-options", "[1, 2]"], "JSON object"),
    (["simulate", "furuta-adaptive-rhc", "--solver", "nope"], "unknown solver"),
    (["simulate", "furuta-adaptive-rhc", "--dt", "0"], "dt"),
    (["simulate", "furuta-adaptive-rhc", "--steps", "2.5"], "integer"),
    (["simulate", "vdp-saturation", "--compare-adaptive", "--non-adaptive"], "choose one"),
    (["simulate", "vdp-pso-online", "--duration", "2", "--settle", "2"], "settle"),
    (["simulate", "nope"], "invalid choice"),
    (["identify", "robot3", "--log", "missing-folder", "--iterations", "0"], "iterations"),
    (["sweep", "sweeps/furuta-horizon.toml", "--workers", "0"], "workers"),
    (["study", "vdp-filters-vs-ukf", "--seeds", "0"], "seeds"),
    (["frobnicate"], "invalid choice"),
]


@pytest.mark.parametrize("argv,word", BAD_CLI, ids=[" ".join(a)[:50] for a, _ in BAD_CLI])
def test_bad_cli_input_is_one_clear_line(argv, word, capsys, tmp_path, monkeypatch):
    import pathlib
    monkeypatch.chdir(pathlib.Path(__file__).resolve().parents[1])
    assert main(argv + (["--no-report"] if argv[0] in ("compare", "simulate") and len(argv) > 2 else [])) == 2
    err = capsys.readouterr().err
    assert word in err and "Traceback" not in err and err.count("\n") == 1, err


def test_paths_are_checked_before_the_run(tmp_path, capsys):
    (tmp_path / "a-file").write_text("x")
    assert main(["simulate", "furuta-adaptive-rhc", "--out", str(tmp_path / "a-file")]) == 2
    assert main(["compare", "toy", "--json", str(tmp_path), "--no-report"]) == 2
    assert main(["compare", "toy", "--json", str(tmp_path / "no" / "such" / "x.json"), "--no-report"]) == 2
    err = capsys.readouterr().err
    assert "is a file" in err and "is a folder" in err and "does not exist" in err
    assert not any(p.name.startswith("results") for p in tmp_path.iterdir())


def test_problem_files_that_fail_to_load_are_named(tmp_path):
    (tmp_path / "syntax.py").write_text("def broken(:\n")
    (tmp_path / "imports.py").write_text("import no_such_module_here\n")
    (tmp_path / "junk.py").write_text("from workbench import ProblemDefinition, Scenario\n"
                                      "PROBLEM = ProblemDefinition('j', 'j', {'default': Scenario('default', 'x', "
                                      "lambda: 42)})\n")
    with pytest.raises(ValueError, match="syntax error"):
        wb.load_problem(tmp_path / "syntax.py")
    with pytest.raises(ValueError, match="no_such_module_here"):
        wb.load_problem(tmp_path / "imports.py")
    with pytest.raises(ValueError, match="build\\(\\) returned a int"):
        wb.compare(tmp_path / "junk.py", progress=False)


def test_model_and_problem_mistakes_name_the_field():
    import casadi as ca
    from workbench_problems.furuta import make_model
    m = make_model()
    with pytest.raises(ValueError, match="not parameters of model"):
        m.scaled_variant("x", 2.0, ["nope"])
    with pytest.raises(ValueError, match="'mm' is not a parameter of the model"):
        wb.Model.from_inverse_dynamics("x", ["q"], {"m": (1.0, "")}, lambda q, qd, qdd, p: [p["mm"] * qdd[0]])
    with pytest.raises(ValueError, match="state_cost: expected a function"):
        wb.HorizonProblem(m, 6, 1e-3, 3.0)
    with pytest.raises(ValueError, match="beta"):
        wb.build_nlp(wb.HorizonProblem(m, 6, 1e-3, lambda q, r: ca.sumsqr(q - r)), "single-constraint", beta="x")


# ------------------------------------------------------------------------------- random bad inputs
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(sorted(OPTION_CLASSES)), data=st.data())
def test_random_options_give_a_clear_error_or_valid_options(name, data):
    cls = OPTION_CLASSES[name]
    fields = [f.name for f in cls.fields()]
    keys = st.one_of(st.sampled_from(fields), st.text(min_size=1, max_size=10))
    given_options = data.draw(st.dictionaries(keys, JUNK, max_size=4))
    try:
        opts = cls.create(given_options)
    except ValueError as exc:
        # the message names the field it is about (a known one, or the unknown name given)
        assert any(str(exc).startswith(k) for k in [*fields, *map(str, given_options)]), exc
        return
    for info in cls.fields():  # what was accepted is well-typed and in range
        value = getattr(opts, info.name)
        if isinstance(value, float):
            assert math.isfinite(value) or not info.finite
        if info.choices is not None and value is not None and not isinstance(value, tuple):
            assert value in info.choices


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(sorted(EXPERIMENTS)), data=st.data())
def test_random_command_lines_parse_to_a_clear_error_or_valid_options(name, data):
    cls = EXPERIMENTS[name].options
    flags = [f"--{f.name.replace('_', '-')}" for f in cls.fields()] + [f.cli_flag for f in cls.fields()]
    token = st.one_of(st.sampled_from(flags), st.sampled_from(["nan", "inf", "-1", "0", "1e300", "", "x", "{}", "[1]"]),
                      st.text(max_size=6))
    argv = ["simulate", name] + data.draw(st.lists(token, max_size=6))
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: a one-line usage error (or --help)
        assert exc.code in (0, 2)
        return
    try:
        options_from_namespace(cls, args)
    except ValueError:
        pass


@settings(max_examples=40, deadline=None)
@given(steps=st.one_of(st.integers(max_value=0), st.floats(), st.text(max_size=3), st.booleans()),
       methods=st.one_of(st.just([]), st.just([""]), st.lists(st.integers(), min_size=1, max_size=2)),
       jit=st.one_of(st.integers(2, 5), st.text(min_size=1, max_size=3)))
def test_compare_rejects_bad_arguments_before_computing(steps, methods, jit):
    for kwargs in ({"steps": steps}, {"methods": methods}, {"jit": jit}):
        with pytest.raises(ValueError):
            wb.compare("toy", progress=False, **kwargs)


@settings(max_examples=40, deadline=None)
@given(horizon=st.one_of(st.integers(max_value=2), st.floats(allow_nan=True).filter(lambda h: not float(h).is_integer()
                                                                                    or h < 3), st.text(max_size=2)),
       dt=st.one_of(st.floats(max_value=0.0), st.just(float("nan")), st.just(float("inf")), st.text(max_size=2)))
def test_horizon_problem_rejects_bad_sizes(horizon, dt):
    import casadi as ca
    from workbench_problems.furuta import make_model
    model = make_model()
    with pytest.raises(ValueError):
        wb.HorizonProblem(model, horizon, 1e-3, lambda q, r: ca.sumsqr(q - r))
    with pytest.raises(ValueError):
        wb.HorizonProblem(model, 6, dt, lambda q, r: ca.sumsqr(q - r))


def test_report_on_an_incomplete_folder_says_so(tmp_path):
    unfinished = tmp_path / "study-x"
    (unfinished / "runs").mkdir(parents=True)
    (unfinished / "runs" / "a.json").write_text("{}")
    with pytest.raises(ValueError, match="incomplete.*1 runs stored.*resume"):
        render(unfinished)
    interrupted = tmp_path / ".run.partial-abc"
    interrupted.mkdir()
    with pytest.raises(ValueError, match="incomplete: a save that was interrupted"):
        render(interrupted)


def test_a_result_folder_appears_whole(tmp_path, monkeypatch):
    """Result.save writes into a hidden temporary folder and renames it: a failure half-way
    leaves no folder under the final name (and no temporary one)."""
    res = wb.run_experiment("toy-gram-schmidt", rounds=1, progress=False, figures=False)
    import workbench.report.renderers as renderers

    def broken(folder):
        raise RuntimeError("disk full")
    monkeypatch.setattr(renderers, "render_kind", lambda folder, kind: broken(folder))
    with pytest.raises(RuntimeError):
        res.save(tmp_path / "out")
    assert list(tmp_path.iterdir()) == []
    monkeypatch.undo()
    folder = res.save(tmp_path / "out")
    assert {"config.json", "summary.json", "history.csv", "report.md", "report.html"} <= {p.name for p in folder.iterdir()}


def test_a_log_file_appears_whole(tmp_path, monkeypatch):
    """save_log writes the netCDF file through a synced temporary file: a writer failing half-way
    leaves neither the log nor a temporary file; a completed save reads back equal."""
    import numpy as np

    from workbench.loop.log import RunLog, load_log, save_log

    log = RunLog(np.arange(3) * 0.1, {"q": np.ones((3, 2))}, ("q1", "q2"), 0.1, "completed", None, {"seed": 1}, 0.0)
    import xarray as xr

    def half_written(self, path, *args, **kwargs):
        open(path, "wb").write(b"CDF")
        raise OSError("disk full")
    monkeypatch.setattr(xr.Dataset, "to_netcdf", half_written)
    with pytest.raises(OSError, match="disk full"):
        save_log(log, tmp_path)
    assert list(tmp_path.iterdir()) == []
    monkeypatch.undo()
    save_log(log, tmp_path)
    back = load_log(tmp_path)
    assert np.array_equal(back.signals["q"], log.signals["q"]) and back.config["seed"] == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.config.json", "log.nc"]


def test_a_saved_report_names_its_final_folder(tmp_path):
    """The report is rendered inside the temporary folder before the rename; its title and text
    name the folder the reader opens, never the hidden temporary one."""
    res = wb.compare("arm7-ik", methods=["pseudoinverse"], steps=3, progress=False)
    folder = res.save(tmp_path / "arm")
    for name in ("report.md", "report.html"):
        text = (folder / name).read_text()
        assert ".partial-" not in text, f"{name} names the temporary folder"
