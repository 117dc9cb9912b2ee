"""Helpers of the command-line trust tests (not a test module): run ``main(argv)`` in a folder and
check that a refusal is exactly one ``error:`` line with exit code 2."""
from __future__ import annotations

from workbench.cli.main import main


def run_cli(argv, capsys, monkeypatch, cwd) -> tuple[int, str, str]:
    """(exit code, stdout, stderr) of ``workbench ARGV`` run in ``cwd``."""
    monkeypatch.chdir(cwd)
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def one_error_line(rc: int, err: str, word: str) -> None:
    """Exit 2, one ``error:`` line on stderr (progress bars aside) naming ``word``, no traceback."""
    lines = [line for line in err.splitlines() if line.strip() and "%|" not in line]
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("error:"), (rc, err)
    assert word in lines[0] and "Traceback" not in err, err
