"""workbench reproduce: every experiment of EXPERIMENTS.md judged claim by claim, reading by
reading, from runs made now (the tiny size here), each row with a command that the CLI accepts;
the tiny-size verdicts equal the stored table (a changed verdict is a visible diff)."""
import json
import os
import shlex
from pathlib import Path

from workbench.cli.main import build_parser, main
from workbench.experiments.problems import all_experiments
from workbench.experiments.thesis.reproduce import CLAIMS, RUNS, VERDICTS, claim_verdicts

TINY_TABLE = Path(__file__).parent / "data" / "reproduce_tiny.json"
UPDATE = "WORKBENCH_UPDATE_TINY_TABLE"


def test_every_experiment_has_claims_and_every_claim_a_valid_command():
    assert {c.experiment for c in CLAIMS} == set(all_experiments())
    parser = build_parser()
    for size in ("tiny", "quick", "full"):
        for run in RUNS.values():
            for part in run.command(size).split(" && "):
                argv = shlex.split(part)
                assert argv[0] == "workbench"
                parser.parse_args(argv[1:])  # SystemExit on a flag the CLI does not know


def _table(rows):
    timing = {(c.experiment, c.claim, r.name) for c in CLAIMS for r in c.readings if r.timing}
    out = []
    for row in rows:
        name = row["reading"].split(" — ")[0]
        key = (row["experiment"], row["claim"], name)
        out.append({"experiment": key[0], "claim": key[1], "reading": name,
                    "verdict": "timing" if key in timing else row["verdict"]})
    return out


def test_reproduce_tiny_writes_one_row_per_reading_and_the_stored_verdicts(tmp_path, capsys):
    out, js = tmp_path / "rep", tmp_path / "rep.json"
    assert main(["reproduce", "--size", "tiny", "--out", str(out), "--json", str(js), "--quiet"]) == 0
    rows = json.loads(js.read_text())["rows"]
    assert len(rows) == sum(len(c.readings) for c in CLAIMS)
    assert {r["experiment"] for r in rows} == set(all_experiments())
    for r in rows:
        assert set(r) == {"experiment", "claim", "thesis", "ours", "verdict", "reading", "command"}
        assert r["verdict"] in VERDICTS and r["verdict"] != "depends on reading"   # a reading is one verdict
        assert r["ours"] and r["command"].startswith("workbench ")
        assert not r["ours"].startswith(("run failed", "could not judge")), r
    assert len(claim_verdicts(rows)) == len(CLAIMS)
    table = _table(rows)
    if os.environ.get(UPDATE):
        TINY_TABLE.parent.mkdir(exist_ok=True)
        TINY_TABLE.write_text(json.dumps(table, indent=1, ensure_ascii=False) + "\n")
    stored = json.loads(TINY_TABLE.read_text())
    assert table == stored, f"the tiny-size verdicts changed; if that is intended, rerun with {UPDATE}=1 and commit " \
                            f"the diff of {TINY_TABLE.name}"
    md = (out / "report.md").read_text()
    assert "claims judged under" in md and rows[0]["claim"] in md and "verdict over its readings" in md
    assert "did not record its machine" not in md  # the timing claims say where they were measured
    assert json.loads((out / "config.json").read_text())["machine"]["cpu_count"] >= 1
    printed = capsys.readouterr().out
    assert "hold" in printed and str(out / "report.html") in printed
