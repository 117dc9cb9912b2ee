"""Figures are made one way: a registered figure set draws them from the data a result saves.

For every result kind that has figures, a small run is saved, its PNG files are deleted and
``workbench report FOLDER`` brings every one of them back, drawn from the folder's data files
alone; the figures of the result in memory (``result.figures``, drawn by the same functions from
the data in memory) are the same ones, by name.
"""
from __future__ import annotations

import json

import pytest

import workbench as wb
from workbench.cli.main import main
from workbench.report.figures.data import ResultData
from workbench.report.figures.registry import FIGURES, draw_figures

PNG = b"\x89PNG\r\n\x1a\n"


def _regenerated(folder, expected=None) -> list[str]:
    """Delete the folder's PNGs, run ``workbench report FOLDER``, return the PNGs it wrote back."""
    before = sorted(p.name for p in folder.glob("*.png"))
    assert before, f"{folder}: no figures were saved"
    if expected is not None:
        assert before == sorted(f"{n}.png" for n in expected)
    for p in folder.glob("*.png"):
        p.unlink()
    assert main(["report", str(folder)]) == 0
    after = sorted(p.name for p in folder.glob("*.png"))
    assert after == before
    assert all((folder / n).read_bytes()[:8] == PNG and (folder / n).stat().st_size > 2000 for n in after)
    md = (folder / "report.md").read_text()
    assert all(f"({n})" in md for n in after), "every figure is embedded in the report"
    return after


def test_comparison_figures_come_back(tmp_path):
    comp = wb.compare("toy", steps=2, progress=False, jit=False, out=tmp_path / "c")
    _regenerated(tmp_path / "c", comp.figures)
    assert set(comp.figures) == {"solve_time", "cost_violation"}


def test_closed_loop_figures_come_back(tmp_path):
    res = wb.run_experiment("vdp-saturation", steps=300, compare_adaptive=True, progress=False, out=tmp_path / "s")
    names = _regenerated(tmp_path / "s", res.figures)
    assert "adaptive_tracking.png" in names and "non_adaptive_integral_weight.png" in names
    assert json.loads((tmp_path / "s" / "config.json").read_text())["figures"] == ["closed-loop"]


def test_identification_figures_come_back(tmp_path):
    off = wb.run_experiment("robot3-pso-offline", duration=0.2, iterations=5, samples=30, particles=6,
                            baselines=False, progress=False, out=tmp_path / "off")
    assert _regenerated(tmp_path / "off", off.figures) == ["pso_convergence.png", "tracking_errors.png"]
    on = wb.run_experiment("vdp-pso-online", duration=0.25, settle=0.1, baselines=False, progress=False,
                           out=tmp_path / "on")
    assert _regenerated(tmp_path / "on", on.figures) == ["vdp_pso_online.png"]


def test_experiment_figures_come_back(tmp_path):
    """The generic experiment kind: a reduction (from history.csv), an IK run (from its npz logs),
    a tracking case (from its log) and a study run as one experiment (from its runs.json)."""
    runs = {"toy": ("toy-gram-schmidt", {"rounds": 1}),
            "ik": ("arm-ik-reduced-gradient", {"steps": 15, "jit": False}),
            "case": ("vdp-filters-vs-ukf", {"t_end": 0.3, "transient": 0.1}),
            "grid": ("vdp-noise-affine", {"t_end": 0.3, "transient": 0.1, "workers": 1})}
    found = {}
    for key, (name, options) in runs.items():
        res = wb.run_experiment(name, progress=False, out=tmp_path / key, **options)
        found[key] = _regenerated(tmp_path / key, res.figures)
    assert found["toy"] == ["toy_gram_schmidt.png"] and found["ik"] == ["arm-ik-reduced-gradient-simple.png"]
    assert found["case"] == ["run.png"] and "errors-fast_uniform.png" in found["grid"]


def test_study_figures_come_back(tmp_path):
    study = wb.run_study("vdp-filters-vs-ukf", out=tmp_path / "st", methods=("fpi-2",), conditions=("no noise",),
                         seeds=1, workers=1, t_end=0.3, transient=0.1, progress=False)
    assert _regenerated(tmp_path / "st", study.figures) == ["errors-no_noise.png"]


def test_sweep_figures_come_back(tmp_path):
    text = ("[sweep]\nname='h'\njit=false\n[grid]\nproblem=['cartpole']\nmethod=['embedded/gradient-newton']\n"
            "horizon=[4, 6]\nsteps=[2]\n")
    res = wb.run_sweep(text, out=tmp_path / "sw", serial=True, progress=False)
    assert _regenerated(tmp_path / "sw", res.figures) == ["sweep_gap.png", "sweep_time.png"]


def test_a_run_without_figures_draws_none_and_a_figure_set_is_a_function_of_data(tmp_path):
    res = wb.run_experiment("vdp-saturation", steps=200, progress=False, figures=False, out=tmp_path / "n")
    assert res.figures == {} and not list((tmp_path / "n").glob("*.png"))
    assert main(["report", str(tmp_path / "n")]) == 0 and not list((tmp_path / "n").glob("*.png"))
    # the same figure set on the same data, in memory or read back from the folder: the same figures
    again = wb.run_experiment("vdp-saturation", steps=200, progress=False, out=tmp_path / "y")
    from workbench.report.figures.data import read_result_data
    assert set(draw_figures(["closed-loop"], read_result_data(tmp_path / "y"))) == set(again.figures)
    assert draw_figures(["closed-loop"], ResultData()) == {}  # no logs, no figures
    with pytest.raises(ValueError, match="unknown figure set 'nope'"):
        draw_figures(["nope"], ResultData())
    assert {"closed-loop", "comparison", "ik", "reduction", "pso-offline", "pso-online", "tracking-run",
            "condition-errors", "sweep"} <= set(FIGURES.names())
