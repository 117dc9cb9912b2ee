import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Under CI (``CI=true``, set by .ci/run, which installs every extra) a skipped test is a
    failure: a skip there means a peer, a compiler or a browser the suite relies on went missing,
    and a suite that silently skips tests proves less than it claims."""
    outcome = yield
    report = outcome.get_result()
    if report.skipped and os.environ.get("CI", "").lower() == "true" and not hasattr(report, "wasxfail"):
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        report.outcome = "failed"
        report.longrepr = f"skipped under CI=true (every skip is a failure in CI): {reason}"


@pytest.fixture
def user_permissions(monkeypatch):
    """File permissions as a user sees them, also when the suite runs as root (CI does): root may
    write into a read-only folder, so there ``os.access`` answers W_OK from the mode's owner bits —
    the refusal a user would get is tested, not skipped."""
    if not (hasattr(os, "geteuid") and os.geteuid() == 0):
        return
    real = os.access

    def access(path, mode, *args, **kwargs):
        if mode & os.W_OK:
            try:
                if not os.stat(path).st_mode & 0o200:
                    return False
            except OSError:
                pass
        return real(path, mode, *args, **kwargs)

    monkeypatch.setattr(os, "access", access)
