"""Mutation checks, run on demand (not part of the default suite): apply each deliberate breakage of
:mod:`catalogue` to a temporary copy of the repository, run the tests that should catch it, and
report which breakages *survived* (the tests still passed: a claim no test binds).

    python tests/mutations/run_mutations.py              # every breakage
    python tests/mutations/run_mutations.py --only riccati-full-step,ukf-process-noise-sigma
    python tests/mutations/run_mutations.py --list

A breakage is a text replacement that must match exactly once in its file (so a refactor that moves
the code makes the breakage fail loudly as "not applicable" instead of silently testing nothing).
Exit code: 0 when every breakage was caught, 1 when one survived or could not be applied.
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))

from catalogue import MUTATIONS, Mutation  # noqa: E402


def copy_repository(dest: Path) -> None:
    """The tracked files of the repository (as they are in the work tree) into ``dest``."""
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, check=True, capture_output=True).stdout.split(b"\0")
    for name in filter(None, files):
        src = ROOT / name.decode()
        if src.is_file():
            target = dest / name.decode()
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, target)
    dev = dest / ".dev"  # the built-in problems import as workbench_problems (setup.py maps the folder)
    dev.mkdir(exist_ok=True)
    (dev / "workbench_problems").symlink_to(dest / "problems")


def apply(mutation: Mutation, tree: Path) -> str | None:
    """Apply the breakage in ``tree``; the reason it cannot be applied, or None."""
    path = tree / mutation.file
    if not path.is_file():
        return f"no file {mutation.file}"
    text = path.read_text(encoding="utf-8")
    count = text.count(mutation.find)
    if count != 1:
        return f"the text to break occurs {count} times in {mutation.file} (expected once)"
    path.write_text(text.replace(mutation.find, mutation.replace), encoding="utf-8")
    return None


def run_tests(mutation: Mutation, tree: Path, timeout: float) -> tuple[str, float]:
    env = {**os.environ, "PYTHONPATH": f"{tree}{os.pathsep}{tree / '.dev'}", "MPLBACKEND": "Agg"}
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *mutation.tests]
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "killed (timeout)", time.perf_counter() - t0
    elapsed = time.perf_counter() - t0
    if proc.returncode == 0:
        return "SURVIVED", elapsed
    if proc.returncode in (1,):
        return "killed", elapsed
    return f"error (pytest exit {proc.returncode}: {proc.stdout.strip().splitlines()[-1:] or proc.stderr[-200:]})", elapsed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Apply deliberate breakages and report which the tests miss.")
    parser.add_argument("--only", default=None, help="comma-separated breakage names")
    parser.add_argument("--list", action="store_true", help="list the breakages and exit")
    parser.add_argument("--timeout", type=float, default=900.0, help="seconds per breakage")
    args = parser.parse_args(argv)
    chosen = MUTATIONS
    if args.only:
        names = [n.strip() for n in args.only.split(",") if n.strip()]
        unknown = sorted(set(names) - {m.name for m in MUTATIONS})
        if unknown:
            parser.error(f"unknown breakage(s) {', '.join(unknown)}; known: {', '.join(m.name for m in MUTATIONS)}")
        chosen = [m for m in MUTATIONS if m.name in names]
    if args.list:
        for m in chosen:
            print(f"{m.name:34s} {m.file}: {m.why}")
        return 0
    outcome: dict[str, str] = {}
    with tempfile.TemporaryDirectory(prefix="workbench-mutations-") as tmp:
        pristine = Path(tmp) / "pristine"
        copy_repository(pristine)
        for m in chosen:
            tree = Path(tmp) / "tree"
            if tree.exists():
                shutil.rmtree(tree)
            shutil.copytree(pristine, tree, symlinks=True)
            (tree / ".dev" / "workbench_problems").unlink()
            (tree / ".dev" / "workbench_problems").symlink_to(tree / "problems")
            reason = apply(m, tree)
            if reason is not None:
                outcome[m.name] = f"NOT APPLICABLE ({reason})"
                print(f"{m.name:34s} NOT APPLICABLE: {reason}", flush=True)
                continue
            state, elapsed = run_tests(m, tree, args.timeout)
            outcome[m.name] = state
            print(f"{m.name:34s} {state:10s} {elapsed:6.1f} s  ({' '.join(m.tests)})", flush=True)
    bad = [n for n, s in outcome.items() if not s.startswith("killed")]
    print(f"\n{len(outcome) - len(bad)} of {len(outcome)} breakages caught" +
          (f"; not caught: {', '.join(bad)}" if bad else ""))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
