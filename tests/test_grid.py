"""The grid runner under studies and sweeps: executors agree, resume recomputes nothing, a dead
worker is replaced, Ctrl-C stops within ≈ 2 s with one line, SIGKILL of the driver leaves no
worker behind."""
import dataclasses
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import psutil
import pytest

from workbench.experiments.grid.runner import GridInterrupted, Task, make_executor, run_grid

WORK = textwrap.dedent('''
    import os, time

    def work(p):
        """x², slowly; dies once (os._exit) where p["die"] names a marker not yet written."""
        if p.get("die") and not os.path.exists(p["die"]):
            open(p["die"], "w").write(str(os.getpid()))
            os._exit(3)
        time.sleep(p.get("sleep", 0.0))
        return {"x": p["x"], "square": p["x"] ** 2, "pid": os.getpid()}

    def stubborn(p):
        """Swallows the first KeyboardInterrupt (as CasADi does inside a solve), then computes on."""
        try:
            time.sleep(30)
        except KeyboardInterrupt:
            pass
        end = time.monotonic() + 30
        while time.monotonic() < end:
            sum(range(1000))
        return {"x": p["x"]}
''')

DRIVER = textwrap.dedent('''
    import sys
    sys.path.insert(0, {folder!r})
    from gridwork import {fn} as work
    from workbench.experiments.grid.runner import Task, make_executor, run_grid
    tasks = [Task(f"t{{i:02d}}", {{"x": i, "sleep": {sleep}}}) for i in range({n})]
    out = run_grid(tasks, work, {out!r}, executor=make_executor({executor!r}, workers={workers}), progress=False)
    print(out.resume_hint() if out.interrupted else "done", flush=True)
    sys.exit(130 if out.interrupted else 0)
''')


def _as_from_a_terminal() -> None:
    """In the child before exec: SIGINT back to its default. A command started in the background
    by a non-interactive shell (CI launched with `&`) inherits SIGINT ignored, and Python keeps an
    ignored SIGINT ignored, so a Ctrl-C test would test the launcher, not the workbench."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)



@pytest.fixture()
def gridwork(tmp_path, monkeypatch):
    (tmp_path / "gridwork.py").write_text(WORK)
    monkeypatch.syspath_prepend(str(tmp_path))
    import importlib
    import gridwork
    return importlib.reload(gridwork)


def _runs(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted((folder / "runs").glob("*.json"))} if (folder / "runs").is_dir() else {}


def _start(tmp_path: Path, fn: str = "work", executor: str = "processes", workers: int = 2, n: int = 40,
           sleep: float = 0.25) -> tuple[subprocess.Popen, Path]:
    out = tmp_path / "out"
    script = DRIVER.format(folder=str(tmp_path), fn=fn, sleep=sleep, n=n, out=str(out), executor=executor,
                           workers=workers)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True,
                            preexec_fn=_as_from_a_terminal)  # its own process group, as a shell gives a command
    return proc, out


def _wait_for(cond, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.02)


def test_serial_and_processes_store_the_same_runs_and_a_resume_recomputes_nothing(tmp_path, gridwork):
    tasks = [Task(f"t{i}", {"x": i}) for i in range(6)]
    a = run_grid(tasks, gridwork.work, tmp_path / "a", executor=make_executor(workers=1), progress=False)
    b = run_grid(tasks, gridwork.work, tmp_path / "b", executor=make_executor(workers=2), progress=False)
    assert (a.computed, b.computed, a.lost, b.lost) == (6, 6, 0, 0)
    assert {k: r["square"] for k, r in a.records.items()} == {k: r["square"] for k, r in b.records.items()}
    assert {r["pid"] for r in a.records.values()} == {os.getpid()}
    assert os.getpid() not in {r["pid"] for r in b.records.values()}
    before = _runs(tmp_path / "b")
    again = run_grid(tasks, gridwork.work, tmp_path / "b", executor=make_executor(workers=2), progress=False)
    assert (again.computed, again.reused) == (0, 6) and _runs(tmp_path / "b") == before
    # a stored run that no longer stands for its task (reuse says no) is recomputed, the others are not
    third = run_grid(tasks, gridwork.work, tmp_path / "b", executor=make_executor(workers=1), progress=False,
                     reuse=lambda task, rec: task.key != "t3")
    assert (third.computed, third.reused) == (1, 5)


def test_a_worker_that_dies_is_replaced_and_its_run_retried(tmp_path, gridwork):
    marker = tmp_path / "died"
    tasks = [Task(f"t{i}", {"x": i, "die": str(marker)}) for i in range(4)]
    out = run_grid(tasks, gridwork.work, tmp_path / "o", executor=make_executor("processes", workers=2), progress=False)
    assert marker.exists(), "no worker died"
    assert (out.computed, out.lost) == (4, 0) and len(_runs(tmp_path / "o")) == 4
    assert int(marker.read_text()) not in {r["pid"] for r in out.records.values()}


def test_bad_executor_settings_name_the_field(tmp_path):
    with pytest.raises(ValueError, match="workers"):
        make_executor(workers=0)
    with pytest.raises(ValueError, match="executor"):
        make_executor("threads")
    with pytest.raises(ValueError, match="scheduler"):
        make_executor("processes", scheduler="tcp://localhost:8786")
    with pytest.raises(ValueError, match="tasks"):
        run_grid([Task("a", 1), Task("a", 2)], len, tmp_path)


def test_ctrl_c_stops_within_two_seconds_with_one_line_and_resumes_exactly(tmp_path, gridwork):
    proc, out = _start(tmp_path)
    _wait_for(lambda: len(_runs(out)) >= 2)
    tic = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal does: the driver and its workers get it
    stdout, stderr = proc.communicate(timeout=30)
    stopped = time.monotonic() - tic
    assert proc.returncode == 130 and stopped < 2.0, (proc.returncode, stopped, stderr)
    assert "Traceback" not in stderr and stdout.strip().count("\n") == 0
    assert "interrupted:" in stdout and "to resume" in stdout
    before = _runs(out)
    assert 2 <= len(before) < 40 and not list((out / "runs").glob(".*"))  # no half-written file
    seen = []
    res = run_grid([Task(f"t{i:02d}", {"x": i}) for i in range(40)], gridwork.work, out, progress=False,
                   executor=make_executor(workers=2), on_result=lambda task, rec: seen.append(task.key))
    assert (res.reused, res.computed) == (len(before), 40 - len(before))
    assert not set(seen) & {Path(k).stem for k in before}  # nothing finished is recomputed …
    after = _runs(out)
    assert len(after) == 40 and all(after[k] == v for k, v in before.items())  # … or lost


def test_sigkill_of_the_driver_leaves_no_worker_behind(tmp_path, gridwork):
    proc, out = _start(tmp_path)
    _wait_for(lambda: len(_runs(out)) >= 1)
    children = psutil.Process(proc.pid).children(recursive=True)
    assert len(children) == 2
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=30)

    def gone(p: psutil.Process) -> bool:
        try:
            return p.status() == psutil.STATUS_ZOMBIE
        except psutil.NoSuchProcess:
            return True
    _wait_for(lambda: all(gone(p) for p in children), timeout=3.0)
    for rec in map(json.loads, _runs(out).values()):
        assert rec["square"] == rec["x"] ** 2  # complete files only


def test_ctrl_c_in_this_process_discards_a_run_that_swallowed_it(tmp_path, gridwork):
    """A solver that turns Ctrl-C into a failed solve and carries on (CasADi) must not leave a
    wrong result behind: the serial executor repeats the interrupt and stores nothing of that run."""
    proc, out = _start(tmp_path, fn="stubborn", executor="serial", workers=1, n=3)
    _wait_for(lambda: (out / "runs").is_dir())
    time.sleep(0.5)
    tic = time.monotonic()
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 130 and time.monotonic() - tic < 2.0, stderr
    assert "Traceback" not in stderr and _runs(out) == {}


def test_a_study_interrupted_raises_with_the_resume_line(tmp_path, monkeypatch):
    """The study caller turns an interrupted grid into GridInterrupted (a KeyboardInterrupt) whose
    message is the one line the CLI prints; nothing but the finished runs is written."""
    from workbench.experiments.grid import study as study_module

    def interrupted(tasks, work, folder, **kw):
        from workbench.experiments.grid.runner import GridOutcome
        return GridOutcome(Path(folder), len(tasks), interrupted=True)
    monkeypatch.setattr(study_module, "run_grid", interrupted)
    with pytest.raises(GridInterrupted, match=r"interrupted: 0 of 2 runs are stored in .*run the same command again"):
        study_module.run_study(study_module.find_study("vdp-filters-vs-ukf"), tmp_path, methods=["fpi-2"],
                               conditions=["gaussian 1e-5"], seeds=2, workers=1, progress=False)
    assert not (tmp_path / "study.json").exists()


# ---------------------------------------------------------------- the same through `workbench study`
STUDY = ["study", "vdp-filters-vs-ukf", "--t-end", "0.4", "--transient", "0.2", "--seeds", "3", "--methods", "fpi-2",
         "--workers", "2", "--quiet"]  # 10 short cases


def _study(tmp_path: Path) -> tuple[subprocess.Popen, Path]:
    out = tmp_path / "study"
    cli = "import sys; from workbench.cli import main; sys.exit(main(sys.argv[1:]))"  # the `workbench` script
    proc = subprocess.Popen([sys.executable, "-c", cli, *STUDY, "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=_as_from_a_terminal)
    return proc, out


def test_study_ctrl_c_stops_at_once_and_resumes_without_recomputing(tmp_path):
    from workbench.experiments.grid.study import find_study, run_study

    proc, out = _study(tmp_path)
    _wait_for(lambda: len(_runs(out)) >= 1)
    tic = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)
    _, stderr = proc.communicate(timeout=30)
    stopped = time.monotonic() - tic
    before = _runs(out)
    assert proc.returncode == 130 and stopped < 2.0, (proc.returncode, stopped, stderr)
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    assert lines[0].startswith(f"interrupted: {len(before)} of 10 runs are stored") and "to resume" in lines[0]
    assert not (out / "study.json").exists() and 1 <= len(before) < 10
    # resume with the same case options as the command (figures off: they take longer than the runs)
    study = dataclasses.replace(find_study("vdp-filters-vs-ukf"), figures=())
    opts = study.options.create({"t_end": 0.4, "transient": 0.2})
    res = run_study(study, out, methods=["fpi-2"], seeds=3, workers=2, options=study.case_options(opts), progress=False)
    assert (res["reused"], res["computed"]) == (len(before), 10 - len(before))
    after = _runs(out)
    assert len(after) == 10 and all(after[k] == v for k, v in before.items())


def test_study_killed_with_sigkill_leaves_no_worker_behind(tmp_path):
    proc, out = _study(tmp_path)
    _wait_for(lambda: len(_runs(out)) >= 1)
    children = psutil.Process(proc.pid).children(recursive=True)
    assert len(children) == 2
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=30)

    def gone(p: psutil.Process) -> bool:
        try:
            return p.status() == psutil.STATUS_ZOMBIE
        except psutil.NoSuchProcess:
            return True
    _wait_for(lambda: all(gone(p) for p in children), timeout=3.0)
