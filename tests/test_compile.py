"""workbench.core.compile (on-disk cache, VM fallback) and the "newton-compiled" whole-solve solver.

Compilation here uses -O0 on small Functions only, so the file stays fast. Timings are never tested.
"""
from __future__ import annotations

import os

import casadi as ca
import numpy as np
import pytest

from workbench.core import compile as wc
from workbench.core.fastcall import BufferedFunction
from workbench.core.formulations import build_nlp
from workbench.core.problem import StaticProblem
from workbench.core.solvers import prepared, solve

needs_cc = pytest.mark.skipif(wc.find_compiler() is None, reason="no C compiler on this machine")


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("WORKBENCH_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


def _tiny(name: str = "tiny", c: float = 2.0) -> ca.Function:
    x, p = ca.SX.sym("x", 3), ca.SX.sym("p", 2)
    return ca.Function(name, [x, p], [ca.sin(x) * p[0] + c, ca.dot(x, x) * p[1]])


@needs_cc
def test_second_build_hits_the_disk_cache_and_matches_the_vm(cache, monkeypatch):
    fn = _tiny()
    compiled, info = wc.compile_function(fn, ("-O0",))
    assert info.mode == "compiled" and os.path.exists(info.path)
    assert os.path.dirname(info.path) == str(cache)
    mtime = os.path.getmtime(info.path)
    # a "second run": forget what this process loaded, build again
    monkeypatch.setattr(wc, "_LOADED", {})
    again, info2 = wc.compile_function(_tiny(), ("-O0",))
    assert info2.mode == "cached" and info2.key == info.key and info2.compile_time == 0.0
    assert os.path.getmtime(info2.path) == mtime
    x, p = np.array([0.3, -1.2, 2.0]), np.array([1.5, -0.7])
    for a, b, c in zip(fn(x, p), compiled(x, p), again(x, p)):
        np.testing.assert_allclose(np.array(b), np.array(a), rtol=1e-15, atol=0)
        np.testing.assert_allclose(np.array(c), np.array(a), rtol=1e-15, atol=0)
    buffered = BufferedFunction(again)(x, p)
    np.testing.assert_allclose(buffered[0], np.array(fn(x, p)[0]).ravel(), rtol=1e-15)
    assert not list(cache.glob("*.tmp")), "temporary files must be renamed or removed"


@needs_cc
def test_key_changes_with_the_expression_and_the_flags(cache):
    _, a = wc.compile_function(_tiny(c=2.0), ("-O0",))
    _, b = wc.compile_function(_tiny(c=3.0), ("-O0",))
    _, c = wc.compile_function(_tiny(c=2.0), ("-O1",))
    assert len({a.key, b.key, c.key}) == 3


def test_no_compiler_falls_back_to_the_vm_with_a_warning(cache, monkeypatch):
    monkeypatch.setattr(wc, "find_compiler", lambda: None)
    fn = _tiny()
    with pytest.warns(RuntimeWarning, match="no C compiler"):
        out, info = wc.compile_function(fn, ("-O0",))
    assert out is fn and info.mode == "vm"
    assert not cache.exists() or not list(cache.iterdir())


def test_bad_input_raises_value_error(cache):
    with pytest.raises(ValueError, match="fn"):
        wc.compile_function("not a function")
    with pytest.raises(ValueError, match="flags"):
        wc.compile_function(_tiny(), ("O2",))


@needs_cc
def test_compiler_errors_are_raised_not_hidden(cache, monkeypatch):
    monkeypatch.setattr(wc, "find_compiler", lambda: "gcc")
    with pytest.raises(RuntimeError, match="failed"):
        wc.compile_function(_tiny(), ("-fno-such-flag-exists",))


# ---------------------------------------------------------------------- newton-compiled
@pytest.fixture(scope="module")
def furuta_penalized():
    from workbench_problems.furuta import build
    problem = build(penalty=1000.0)
    nlp = build_nlp(problem, "embedded")
    ps, x1 = [], problem.start_state(0.0)
    for k in range(3):  # three RHC instances along the reference
        ps.append(problem.pack(x1, problem.reference_window(None, 0.01 * k)))
    return problem, nlp, ps


@needs_cc
def test_newton_compiled_reaches_the_gradient_newton_optimum(furuta_penalized, tmp_path_factory, monkeypatch):
    monkeypatch.setenv("WORKBENCH_CACHE", str(tmp_path_factory.mktemp("cache")))
    problem, nlp, ps = furuta_penalized
    compiled = prepared(nlp, "newton-compiled", flags=("-O0",))
    vm = prepared(nlp, "newton-compiled", jit=False)
    reference = prepared(nlp, "gradient-newton")
    U = None
    for p in ps:
        w0 = nlp.default_guess(p) if U is None else nlp.guess_from_controls(np.concatenate([U[:, 1:], U[:, -1:]], 1), p)
        a, b, r = compiled(w0, p), vm(w0, p), reference(w0, p)
        assert a.success and a.status == "converged" and r.success
        assert abs(a.cost - r.cost) <= 1e-9 * max(abs(r.cost), 1e-300)
        np.testing.assert_allclose(a.w, r.w, rtol=1e-7, atol=1e-12)
        assert b.cost == pytest.approx(a.cost, rel=1e-12) and b.iterations == a.iterations
        assert a.extra["compile"]["mode"] in ("compiled", "cached", "memory")
        # a warm start within xtol of the optimum ends before its (tiny) step: 0 steps taken
        assert a.extra["criterion"] in ("gtol", "xtol") and (a.iterations >= 1 or a.extra["criterion"] == "xtol")
        assert a.extra["criterion"] == "xtol" or a.extra["gradient_norm"] <= 1e-9
        U = a.u


def test_chord_steps_reach_the_same_optimum(furuta_penalized):
    # hessian="once-per-solve": ∇²J at the first step only; the gradient stays exact, so the
    # warm-started RHC solves reach the optimum of the Newton solves.
    problem, nlp, ps = furuta_penalized
    U = None
    for p in ps:
        w0 = nlp.default_guess(p) if U is None else nlp.guess_from_controls(np.concatenate([U[:, 1:], U[:, -1:]], 1), p)
        chord = solve(nlp, "newton-compiled", w0=w0, p=p, jit=False, hessian="once-per-solve")
        newton = solve(nlp, "newton-compiled", w0=w0, p=p, jit=False)
        assert chord.success and newton.success
        assert abs(chord.cost - newton.cost) <= 1e-9 * abs(newton.cost)
        U = newton.u
    with pytest.raises(ValueError, match="hessian"):
        prepared(nlp, "newton-compiled", hessian="sometimes")


def test_non_convergence_is_reported(furuta_penalized):
    problem, nlp, ps = furuta_penalized
    far = np.full(nlp.n_w, 50.0)  # far out on the |F| penalty: one step cannot converge
    res = solve(nlp, "newton-compiled", w0=far, p=ps[0], jit=False, max_iter=1)
    assert not res.success and res.status == "max_iter" and res.iterations == 1
    start_cost = float(ca.Function("J", [nlp.w, nlp.p], [nlp.f])(far, ps[0]))
    assert "not converged" in res.message and res.cost < start_cost  # progress, but reported as failure


def test_indefinite_hessian_takes_the_cauchy_fallback():
    # f = x⁴ − x²: ∇²f < 0 at x = 0.1, so the first steps are Cauchy/gradient steps.
    prob = StaticProblem("double-well", ["x"], lambda x, th: x[0] ** 4 - x[0] ** 2, lambda x, th: [], [0.1])
    nlp = build_nlp(prob, "constrained")
    res = solve(nlp, "newton-compiled", jit=False)
    assert res.success and res.x[0] == pytest.approx(1 / np.sqrt(2), rel=1e-12)
    assert res.cost == pytest.approx(-0.25, rel=1e-12)


def test_newton_compiled_refuses_constraints_and_bad_options(furuta_penalized):
    from workbench_problems.furuta import build
    nlp_c = build_nlp(build(), "constrained")
    with pytest.raises(ValueError, match="unconstrained"):
        prepared(nlp_c, "newton-compiled")
    _, nlp, _ = furuta_penalized
    with pytest.raises(ValueError, match="max_iter"):
        prepared(nlp, "newton-compiled", max_iter=0)
    with pytest.raises(ValueError, match="unknown option"):
        prepared(nlp, "newton-compiled", steps=3)


def test_newton_decrement_certifies_an_optimum_on_the_force_kink():
    # Far from the reference the C_F = 1000 |F| penalty holds the forces on its smoothed kink,
    # where ‖∇J‖∞ cannot reach gtol in floating point; the Newton decrement certifies it.
    from workbench_problems.furuta import build
    problem = build(penalty=1000.0)
    nlp = build_nlp(problem, "embedded")
    p = problem.pack(np.array([1.0, 1.0, 0.0, 0.0]), problem.reference_window(None, 0.0))
    res = solve(nlp, "newton-compiled", p=p, jit=False)
    ref = solve(nlp, "ipopt", p=p)
    assert res.success and res.extra["criterion"] == "decrement" and res.extra["gradient_norm"] > 1e-9
    assert ref.success and res.cost == pytest.approx(ref.cost, rel=1e-12)


def test_non_finite_solve_is_reported():
    # log(x) at x = -1 is NaN: the solve must say so, not return a number.
    prob = StaticProblem("nan", ["x"], lambda x, th: ca.log(x[0]) + x[0] ** 2, lambda x, th: [], [-1.0])
    res = solve(build_nlp(prob, "constrained"), "newton-compiled", jit=False)
    assert not res.success and res.status == "non_finite"


@needs_cc
def test_python_loop_solver_jit_is_compiled_once_and_cached_on_disk(furuta_penalized, cache, monkeypatch):
    """gradient-newton's jit: J, ∇J, ∇²J compiled through the disk cache; a fresh process (here:
    an emptied in-memory table and a fresh NLP) loads them instead of compiling again."""
    problem, _, ps = furuta_penalized
    nlp = build_nlp(problem, "embedded")
    start = len(wc.COMPILE_LOG)
    compiled = prepared(nlp, "gradient-newton", jit=True)
    modes = [i.mode for i in wc.COMPILE_LOG[start:]]
    assert modes == ["compiled"] * 3
    monkeypatch.setattr(wc, "_LOADED", {})
    again = prepared(build_nlp(problem, "embedded"), "gradient-newton", jit=True)
    assert [i.mode for i in wc.COMPILE_LOG[start + 3:]] == ["cached"] * 3
    vm = prepared(nlp, "gradient-newton")
    w0 = nlp.default_guess(ps[0])
    a, b, r = compiled(w0, ps[0]), again(w0, ps[0]), vm(w0, ps[0])
    assert a.success and a.cost == b.cost
    assert a.cost == pytest.approx(r.cost, rel=1e-9)


@needs_cc
@pytest.mark.parametrize("solver", ["ipopt", "sqp-osqp"])
def test_nlpsol_jit_goes_through_the_disk_cache(furuta_penalized, cache, monkeypatch, solver):
    """IPOPT's / sqpmethod's NLP Functions: generate_dependencies → compiled once → loaded from
    the cache by the next build; the same optimum as the virtual machine."""
    from workbench_problems.furuta import build
    problem = build()
    nlp = build_nlp(problem, "constrained")
    p = problem.pack(problem.start_state(0.0), problem.reference_window(None, 0.0))
    start = len(wc.COMPILE_LOG)
    a = prepared(nlp, solver, jit=True)(nlp.default_guess(p), p)
    monkeypatch.setattr(wc, "_LOADED", {})
    b = prepared(build_nlp(problem, "constrained"), solver, jit=True)(nlp.default_guess(p), p)
    assert [i.mode for i in wc.COMPILE_LOG[start:]] == ["compiled", "cached"]
    r = prepared(nlp, solver)(nlp.default_guess(p), p)
    assert a.max_violation < 1e-8 and a.cost == b.cost
    np.testing.assert_allclose(a.w, r.w, rtol=1e-6, atol=1e-9)


def test_the_symbolic_lock_admits_one_builder_at_a_time_except_while_it_compiles():
    """The comparison's parallel builds run under SYMBOLIC_LOCK (CasADi's symbolics are not
    thread-safe); only the compiler's time (``released``) overlaps; ``held`` is re-entrant."""
    import time

    from workbench.core.compile import SYMBOLIC_LOCK
    from workbench.experiments.compare.builds import _parallel

    active, most, events = [0], [0], []

    def build(name: str, compile_s: float = 0.0):  # the lock comes from _parallel's task wrapper
        active[0] += 1
        most[0] = max(most[0], active[0])
        time.sleep(0.02)
        active[0] -= 1
        if compile_s:
            with SYMBOLIC_LOCK.released():
                events.append((name, time.perf_counter()))
                time.sleep(compile_s)
                events.append((name, time.perf_counter()))
        return name

    assert _parallel([lambda i=i: build(f"m{i}") for i in range(4)], "t", str, False) == ["m0", "m1", "m2", "m3"]
    assert most[0] == 1  # never two builders in the symbolics at once
    _parallel([lambda: build("a", 0.3), lambda: build("b", 0.3)], "t", str, False)
    (sa, ea), (sb, eb) = ([t for n, t in events if n == x] for x in ("a", "b"))
    assert max(sa, sb) < min(ea, eb)  # the two compilations overlapped
    with SYMBOLIC_LOCK.held(), SYMBOLIC_LOCK.held():  # re-entrant: no deadlock
        pass


@needs_cc
@pytest.mark.skipif(__import__("shutil").which("objdump") is None, reason="no objdump (binutils) on this machine")
def test_generated_helpers_are_called_directly_not_through_the_plt(cache):
    """CODE_FLAGS: in -fPIC code CasADi's global helpers (casadi_sq, casadi_copy, …) may be
    interposed, so gcc calls each x² through the PLT unless -fno-semantic-interposition says they
    may not — the compiled library must call none of its own functions that way."""
    import subprocess
    x = ca.SX.sym("x", 6)
    fn = ca.Function("plt_probe", [x], [ca.sumsqr(x) + ca.sqrt(x[0] ** 2 + 1)])
    compiled, info = wc.compile_function(fn, ("-O2",))
    assert info.mode == "compiled"
    np.testing.assert_allclose(float(compiled(np.arange(6.0))), 55 + 1.0, rtol=1e-15)
    dis = subprocess.run(["objdump", "-d", info.path], capture_output=True, text=True, check=True).stdout
    own = [ln for ln in dis.splitlines() if "@plt>" in ln and "call" in ln and "plt_probe" in ln]
    assert not own, f"calls of its own helpers through the PLT: {own[:3]}"
    assert "sqrt@plt" not in dis  # -fno-math-errno: the instruction, not libm's errno-setting call
