"""What a newcomer reads in the terminal: help as plain text that exits 0, every
experiment's options in its --help, and short run summaries with the report paths."""
from __future__ import annotations

import re

import pytest

from workbench.cli.main import main
from workbench.experiments.problems import all_experiments, find_experiment
from workbench.experiments.grid.study import all_studies, find_study

RST = re.compile(r"``|:(mod|class|func|data|attr):`")


def _help(argv, capsys) -> str:
    assert main([*argv, "--help"]) == 0, f"{argv} --help must exit 0"
    text = capsys.readouterr().out
    assert not RST.search(text), f"{argv} --help prints reStructuredText markup"
    return text


@pytest.mark.parametrize("argv", [[], ["list"], ["compare"], ["simulate"], ["report"], ["study"], ["identify"],
                                  ["sweep"], ["reproduce"]])
def test_help_is_plain_text_and_exits_0(argv, capsys):
    text = _help(argv, capsys)
    assert text.startswith("usage: workbench")
    if argv == ["simulate"]:
        assert all(name in text for name in all_experiments()), "simulate --help lists the experiments"


@pytest.mark.parametrize("name", sorted(all_experiments()))
def test_every_experiment_help_lists_its_options_with_defaults(name, capsys):
    text = " ".join(_help(["simulate", name], capsys).split())  # argparse wraps lines
    for info in find_experiment(name).options.fields():
        if info.cli:
            assert info.cli_flag in text, f"{name} --help misses {info.cli_flag}"
    assert "(default:" in text


@pytest.mark.parametrize("name", sorted(all_studies()))
def test_every_study_help_lists_its_options(name, capsys):
    text = " ".join(_help(["study", name], capsys).split())
    for info in find_study(name).options.fields():
        if info.cli:
            assert info.cli_flag in text, f"study {name} --help misses {info.cli_flag}"


def test_a_run_ends_with_a_short_summary_and_the_report_paths(tmp_path, capsys):
    """The terminal gets ≤ 15 lines of numbers, then the paths; the JSON stays in the folder."""
    out = tmp_path / "run"
    assert main(["simulate", "vdp-noise-affine", "--t-end", "0.3", "--transient", "0.1", "--workers", "1",
                 "--no-figures", "--out", str(out)]) == 0
    lines = [ln for ln in capsys.readouterr().out.splitlines() if ln.strip()]
    paths = [i for i, ln in enumerate(lines) if ln.startswith(("html report:", "md   report:", "data:"))]
    assert len(paths) == 3, lines
    assert paths[0] <= 15, f"{paths[0]} summary lines before the paths"
    assert not any(ln.lstrip().startswith(("{", '"')) for ln in lines), "JSON printed to the terminal"
    assert str(out / "report.html") in lines[paths[0]]
