"""workbench reproduce: every experiment of EXPERIMENTS.md judged claim by claim from runs made
now (the tiny size here), each row with a command that the CLI accepts."""
import json
import shlex

from workbench.cli.main import build_parser, main
from workbench.experiments.problems import all_experiments
from workbench.experiments.thesis.reproduce import CLAIMS, RUNS, VERDICTS


def test_every_experiment_has_claims_and_every_claim_a_valid_command():
    assert {c.experiment for c in CLAIMS} == set(all_experiments())
    parser = build_parser()
    for size in ("tiny", "quick", "full"):
        for run in RUNS.values():
            for part in run.command(size).split(" && "):
                argv = shlex.split(part)
                assert argv[0] == "workbench"
                parser.parse_args(argv[1:])  # SystemExit on a flag the CLI does not know


def test_reproduce_tiny_writes_one_row_per_claim(tmp_path, capsys):
    out, js = tmp_path / "rep", tmp_path / "rep.json"
    assert main(["reproduce", "--size", "tiny", "--out", str(out), "--json", str(js), "--quiet"]) == 0
    rows = json.loads(js.read_text())["rows"]
    assert len(rows) == len(CLAIMS)
    assert {r["experiment"] for r in rows} == set(all_experiments())
    for r in rows:
        assert set(r) == {"experiment", "claim", "thesis", "ours", "verdict", "reading", "command"}
        assert r["verdict"] in VERDICTS and r["ours"] and r["command"].startswith("workbench ")
        assert not r["ours"].startswith(("run failed", "could not judge")), r
    md = (out / "report.md").read_text()
    assert "claims" in md and rows[0]["claim"] in md
    assert "did not record its machine" not in md  # the timing claims say where they were measured
    assert json.loads((out / "config.json").read_text())["machine"]["cpu_count"] >= 1
    printed = capsys.readouterr().out
    assert "hold" in printed and str(out / "report.html") in printed
