"""Every command of the README's set-up and tour runs (at a small size) and does what the README
says of it. A README command without a case here fails the test, so the two stay in step."""
from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

import pandas as pd
import pytest

from workbench.cli.main import main

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def readme_commands() -> list[str]:
    """The `workbench …` lines of the README's code blocks, without their comments."""
    out = []
    for block in re.findall(r"^```[^\n]*\n(.*?)^```", README, flags=re.S | re.M):  # every fenced block, any language
        for line in block.splitlines():
            line = line.split(" #")[0].strip()
            if line.startswith("workbench "):
                out.append(line)
            elif line.startswith("pip install") and "&& workbench " in line:
                out.append(line.split("&& ", 1)[1].strip())
    return list(dict.fromkeys(out))


def _table(folder: Path) -> pd.DataFrame:
    return pd.read_csv(folder / "records.csv")


def _check_penalized(out, folder, capsys_text):
    assert _table(folder)["max_abs_control"].max() < 1e-3  # "the optimum applies almost no force"


def _check_cartpole(out, folder, text):
    from workbench.experiments.problems import load_problem
    prob = load_problem("cartpole").scenario().build()
    assert prob.model.nu == 1 < prob.model.nq == 2  # underactuated
    assert _table(folder)["max_abs_control"].max() <= 2.0 + 1e-8  # |F| ≤ 2


def _check_toy(out, folder, text):
    listed = text.split("not applicable (", 1)[1]
    assert re.search(r"^  embedded/\S+.* — ", listed, flags=re.M), "the embedded pairs are listed with the reason"


def _check_furuta(out, folder, text):
    from workbench.experiments.problems import load_problem
    assert load_problem("furuta").scenario().steps == 50  # "50 replayed RHC steps" by default
    assert "verdict: " in text and "html report:" in text


def _check_windup(out, folder, text):
    metrics = json.loads((folder / "metrics.json").read_text())["adaptive"]
    assert metrics["max_abs_error_integral"][0] > 0.05 * 5  # far beyond the scheme's clamp


def _check_compiled(out, folder, text):
    log_cfg = json.loads((folder / "log_adaptive.config.json").read_text())["config"]
    assert log_cfg.get("loop") == "compiled" or log_cfg.get("stepper") == "compiled", log_cfg


def _check_reproduce(out, folder, text):
    rows = json.loads((folder / "summary.json").read_text())["rows"]
    assert rows and {r["verdict"] for r in rows} <= {"holds", "fails", "not testable as set up"}


def _check_list(out, folder, text):
    assert "cartpole" in text and "furuta-adaptive-rhc" in text and "vdp-filters-vs-ukf" in text


def _check_ik(out, folder, text):
    assert all(m in text for m in ("pseudoinverse", "reduced-gradient", "receding-horizon"))


def _check_summary(out, folder, text):
    assert "html report:" in text and (folder / "summary.json").is_file()


def _check_same_optimum(out, folder, text):
    """The long-horizon pair of the README: both converge on every step at the same optimum."""
    results = {r["method"]: r for r in json.loads((folder / "summary.json").read_text())["results"]}
    assert set(results) == {"embedded/riccati-newton", "constrained/fatrop"}
    for r in results.values():
        assert r["success_rate"] == 1.0 and r["max_violation"] <= 1e-6 and abs(r["cost_gap_median"]) <= 1e-6, r


def _results(folder: Path) -> dict:
    return {r["method"]: r for r in json.loads((folder / "summary.json").read_text())["results"]}


def _check_chain(out, folder, text):
    from workbench.experiments.problems import load_problem
    prob = load_problem("chain").scenario().build()
    assert prob.model.nx == 21 and prob.reference is None and prob.initial_state is not None  # regulation
    assert all(r["success_rate"] == 1.0 for r in _results(folder).values())
    assert (folder / "solutions.nc").is_file()


def _check_rates(out, folder, text):
    config = json.loads((folder / "config.json").read_text())
    assert config["compile_cache"].endswith("wb-cache")  # --cache-dir moved it (the README's /tmp/wb-cache → tmp)
    assert "control_rate_cost" in config["problem_setup"]["terms"] and config["problem_setup"]["control_rate_bounds"]
    assert all(r["success_rate"] == 1.0 for r in _results(folder).values())


def _check_cstr(out, folder, text):
    config = json.loads((folder / "config.json").read_text())
    assert config["problem_setup"]["state_scale"] == [1.0, 1.0, 100.0, 100.0]  # badly scaled, stated so
    costs = [r["cost_median"] for r in _results(folder).values()]
    assert all(r["success_rate"] == 1.0 for r in _results(folder).values()) and max(costs) - min(costs) < 1e-8


def _check_terminal(out, folder, text):
    config = json.loads((folder / "config.json").read_text())
    assert {"path_constraints", "terminal_constraints"} <= set(config["problem_setup"]["terms"])
    assert all(r["success_rate"] == 1.0 for r in _results(folder).values())


def _check_export(argv, folder, text):
    from workbench.export.build import why_not_buildable
    assert (folder / "furuta_riccati_newton.h").is_file() and (folder / "instances.csv").is_file()
    if why_not_buildable() is None:
        assert "check against Python: identical" in text and "per solve" in text
        assert (folder / "furuta_riccati_newton_example").is_file()


def _check_study(argv, folder, text, capsys=None):
    assert "1 runs computed" in text
    assert main(argv) == 0  # the same command again resumes: nothing is computed twice
    assert "0 runs computed, 1 reused" in capsys.readouterr().out


def _check_benchmark(argv, folder, text):
    summary = json.loads((folder / "benchmark.json").read_text())
    assert summary["size"] == "tiny" and summary["rows"] and "verdict: " in text
    assert set(summary["profiles"]) == {"solve_time_median_s", "iterations_median", "build_s"}
    assert (folder / "report.html").is_file() and "Timing protocol" in (folder / "report.md").read_text()


#: README command → (extra arguments that make it small, check(argv, folder, printed text))
CASES = {
    "workbench list": ([], _check_list),
    "workbench compare furuta": (["--steps", "2", "--no-jit", "--methods", "constrained/ipopt,embedded/gradient-newton"],
                                 _check_furuta),
    "workbench compare furuta --scenario penalized": (["--steps", "2", "--no-jit", "--methods", "constrained/ipopt"],
                                                     _check_penalized),
    "workbench compare toy": (["--steps", "2", "--no-jit"], _check_toy),
    "workbench compare cartpole": (["--steps", "2", "--no-jit", "--methods", "constrained/ipopt,embedded/gradient-newton"],
                                   _check_cartpole),
    "workbench compare furuta --methods embedded/riccati-newton,constrained/fatrop --steps 100 --json out.json":
        (["--steps", "2", "--no-jit"], _check_same_optimum),
    "workbench compare chain": (["--steps", "1", "--no-jit", "--methods", "constrained/ipopt,embedded/riccati-newton"],
                                _check_chain),
    "workbench compare chain --scenario rates --cache-dir /tmp/wb-cache":
        (["--steps", "1", "--no-jit", "--methods", "constrained/ipopt,embedded/riccati-newton"], _check_rates),
    "workbench compare cstr --no-jit": (["--steps", "1", "--methods", "constrained/ipopt,embedded/ipopt"], _check_cstr),
    "workbench compare point-robot --scenario terminal":
        (["--steps", "1", "--no-jit", "--methods", "constrained/ipopt,constrained/fatrop"], _check_terminal),
    "workbench compare path/to/my_problem.py": ([], None),  # run below on a real file
    "workbench compare arm7-ik": (["--steps", "2", "--no-jit"], _check_ik),
    "workbench simulate toy-gram-schmidt": (["--rounds", "1"], _check_summary),
    "workbench simulate furuta-adaptive-rhc --compare-adaptive": (["--steps", "20"], _check_summary),
    "workbench simulate furuta-lugre --compare-adaptive": (["--steps", "10", "--max-iter", "5", "--no-jit"],
                                                           _check_summary),
    "workbench simulate scara-heavy-rhc --set 2": (["--steps", "6", "--jit", "off"], _check_summary),
    "workbench simulate scara-heavy-rhc --solver newton-compiled --loop compiled":
        (["--steps", "5", "--solver-options", '{"jit": false}'], _check_compiled),
    "workbench simulate vdp-saturation --no-antiwindup": (["--steps", "2000", "--no-figures"], _check_windup),
    "workbench simulate arm-ik-reduced-gradient --trajectory complex": (["--steps", "10", "--no-jit"], _check_summary),
    "workbench simulate arm-ik-rhc --motion slow --relaxed": (["--steps", "10", "--no-jit"], _check_summary),
    "workbench simulate vdp-filters-vs-ukf --method fpi-2 --noise gaussian --amplitude 1e-4 --seed 3":
        (["--t-end", "0.4", "--transient", "0.1"], _check_summary),
    "workbench simulate vdp-noise-affine": (["--t-end", "0.3", "--transient", "0.1", "--workers", "1", "--no-figures"],
                                            _check_summary),
    "workbench simulate vdp-pso-online --shift -0.5 --trajectory growing --c4 2":
        (["--duration", "0.4", "--settle", "0.1", "--no-baselines"], _check_summary),
    "workbench simulate robot3-pso-offline": (["--duration", "0.3", "--iterations", "10", "--no-baselines"],
                                              _check_summary),
    "workbench study vdp-filters-vs-ukf --json out.json": (["--t-end", "0.3", "--transient", "0.1", "--seeds", "1",
                                                             "--methods", "fpi-2", "--conditions", "no noise"],
                                                            _check_study),
    "workbench identify robot3 --log results/RUN": (["--iterations", "10", "--samples", "40"], None),
    "workbench sweep sweeps/furuta-horizon.toml": (["--workers", "1"], None),
    "workbench report results/RUN": ([], None),
    "workbench reproduce --size quick": (["--only", "toy-gram-schmidt"], _check_reproduce),
    "workbench benchmark --size quick": (["--quiet"], _check_benchmark),
    "workbench benchmark none --problems path/to/my_problem.py --methods embedded/riccati-newton,constrained/fatrop,"
    "constrained/ipopt": ([], None),  # run below on a real file
    "workbench export furuta --method embedded/riccati-newton --out exports/furuta": (["--steps", "3"], _check_export),
}


def test_every_readme_command_has_a_case():
    assert set(readme_commands()) == set(CASES), set(readme_commands()) ^ set(CASES)


def _argv(command: str, tmp: Path) -> list[str]:
    argv = shlex.split(command)[1:]
    argv = [str(tmp / "out.json") if a == "out.json" else str(tmp / "wb-cache") if a == "/tmp/wb-cache" else a
            for a in argv]
    if "--size" in argv:  # the smallest size: the README's quick one takes minutes
        argv[argv.index("--size") + 1] = "tiny"
    return argv


def _with(argv: list[str], extra: list[str]) -> list[str]:
    """``argv`` with the options of ``extra``: an option already there gets the new value (the command
    line refuses an option given twice), the others are appended."""
    argv = list(argv)
    i = 0
    while i < len(extra):
        option = extra[i]
        has_value = i + 1 < len(extra) and not extra[i + 1].startswith("--")
        value = [extra[i + 1]] if has_value else []
        if option in argv and has_value:
            argv[argv.index(option) + 1] = value[0]
        elif option not in argv:
            argv += [option, *value]
        i += 2 if has_value else 1
    return argv


@pytest.mark.parametrize("command", [c for c in CASES if CASES[c][1] is not None], ids=lambda c: c[10:60])
def test_readme_command_does_what_the_readme_says(command, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    extra, check = CASES[command]
    folder = tmp_path / "run"
    argv = _with(_argv(command, tmp_path), extra)  # the test's sizes replace the README's (an option is given once)
    if argv[0] not in ("list",):
        argv = _with(argv, ["--out", str(folder)])
    if argv[0] in ("simulate", "reproduce", "compare") and "--quiet" not in argv:
        argv.append("--quiet")
    if argv[0] == "simulate" and check is _check_summary and "--no-figures" not in argv:
        argv.append("--no-figures")  # the figures cost seconds and these checks do not look at them
    assert main(argv) == 0, capsys.readouterr().err
    text = capsys.readouterr().out
    if argv[0] in ("simulate", "compare", "reproduce"):
        assert len([line for line in text.splitlines() if line.strip()]) <= 20  # a compact summary and the paths
    if check is _check_study:
        check(argv, folder, text, capsys)
    else:
        check(argv, folder, text)


def test_readme_commands_on_a_problem_file_a_log_a_sweep_and_a_folder(tmp_path, capsys, monkeypatch):
    """The tour commands that name a user's file, a saved run or a sweep file."""
    monkeypatch.chdir(ROOT)
    mine = tmp_path / "my_problem.py"
    mine.write_text((ROOT / "problems" / "examples" / "first_order.py").read_text()
                    .replace('name="two-tanks"', 'name="my-tanks"'))
    assert main(["compare", str(mine), "--steps", "2", "--no-jit", "--methods", "constrained/ipopt", "--quiet",
                 "--out", str(tmp_path / "mine")]) == 0
    assert "my-tanks" in capsys.readouterr().out
    assert main(["benchmark", "none", "--problems", str(mine), "--methods", "embedded/riccati-newton,constrained/fatrop,"
                 "constrained/ipopt", "--size", "tiny", "--quiet", "--out", str(tmp_path / "bench")]) == 0
    bench = json.loads((tmp_path / "bench" / "benchmark.json").read_text())
    assert [p["problem"] for p in bench["problems"]] == ["my-tanks"] and len(bench["rows"]) == 3
    run = tmp_path / "r3"
    assert main(["simulate", "robot3-pso-offline", "--duration", "0.3", "--iterations", "10", "--no-baselines",
                 "--no-figures", "--quiet", "--out", str(run)]) == 0
    assert main(["identify", "robot3", "--log", str(run), "--iterations", "10", "--samples", "40", "--quiet"]) == 0
    assert "identify" in capsys.readouterr().out
    sweep = tmp_path / "sweep.toml"
    sweep.write_text((ROOT / "sweeps" / "furuta-horizon.toml").read_text().replace("steps = [50]", "steps = [2]")
                     .replace('horizon = [4, 6, 8, 12]', 'horizon = [6]'))
    assert main(["sweep", str(sweep), "--workers", "1", "--out", str(tmp_path / "sw"), "--quiet"]) == 0
    assert "html report:" in capsys.readouterr().out
    (run / "report.md").unlink()
    assert main(["report", str(run)]) == 0 and (run / "report.md").is_file()


def test_every_relative_link_of_the_readme_resolves():
    """A README link to a file of the repository (docs/reproduce.md, notebooks/…) names a file that exists."""
    links = re.findall(r"\]\(([^)#:]+)\)", README)
    assert links, "the README links docs/reproduce.md"
    missing = [link for link in links if not (ROOT / link).exists()]
    assert not missing, f"README links to missing files: {missing}"


def test_ci_runs_the_readme_test_command_with_every_extra():
    """The README's two set-up commands; CI (.ci/run) runs exactly the second, the peers extra
    included, with CI=true so that a skipped test fails there (tests/conftest.py)."""
    setup = README.split("## Set-up", 1)[1].split("\n## ", 1)[0]
    commands = re.findall(r"```\n(.+?)\n```", setup)
    assert commands == ['pip install -e . && workbench compare furuta', 'pip install -e ".[test,peers]" && python -m pytest']
    ci = (ROOT / ".ci" / "run").read_text()
    assert commands[1].replace("pip install -e", "pip install -q -e") in ci and "export CI=true" in ci
