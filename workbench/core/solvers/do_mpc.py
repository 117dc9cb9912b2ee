"""Peer "do-mpc": the same model and cost as a do-mpc MPC (orthogonal collocation + IPOPT).

What a user who does not use the workbench would pick: do-mpc (Lucia et al., JPC 2017) builds
its own transcription of the continuous-time model ẋ = f(x, u; p) — Radau collocation of degree
``collocation_deg`` on each of the M = HL − order control intervals of length Δt, controls
piecewise constant — and solves it with IPOPT. The adapter hands it the workbench's pieces
(:mod:`workbench.core.stagewise`): the lterm is the stage cost L(x_k, u_k, q^N_k; a_k, b_k) and the
mterm the terminal cost T(x_M, q^N_{M..}) of the embedded formulation, with q^N_k, a_k, b_k as
do-mpc time-varying parameters, so the objective is the workbench's J term for term and only
the dynamics differ (collocation of ẋ = f instead of explicit Euler). The result is reported on
the workbench's terms: do-mpc's control sequence U, the states by the workbench's Euler
roll-out (so the true defects are those of U), the workbench's J at U; the cost gap against the
Euler-optimal methods is therefore the price of the other discretisation, honestly shown.

do-mpc keeps its own warm start (its previous solution), so the workbench's shifted guess is not
used. Model parameters are fixed when the MPC is built (the problem's variant); an instance with
other parameters is refused (ValueError). do-mpc is optional (``pip install ocp-workbench[peers]``);
without it this solver is "not applicable" with that reason, and comparisons list it so.
"""
from __future__ import annotations

import contextlib
import importlib.util
import io
import time
import warnings

import casadi as ca
import numpy as np

from workbench.core.formulations.base import NLP
from workbench.core.problem import HorizonProblem
from workbench.core.solvers.base import SOLVERS, Solver, SolveResult, finish
from workbench.core.stagewise import stage_functions


def do_mpc_available() -> bool:
    return importlib.util.find_spec("do_mpc") is not None


@SOLVERS.register("do-mpc")
class DoMpc(Solver):
    """do-mpc's MPC on the problem of a constrained NLP (see the module docstring).

    Options: collocation_deg (Radau degree, do-mpc's default 2), collocation_ni (finite elements
    per interval, 1), tol / acceptable_tol / max_iter (IPOPT's, as the workbench's IPOPT).
    Success: IPOPT's own success flag in do-mpc's solver stats AND the true violation ≤ the problem's feasibility_tol."""

    options = {"collocation_deg": 2, "collocation_ni": 1, "tol": 1e-10, "acceptable_tol": 1e-8, "max_iter": 3000}
    #: a peer: it solves its own discretisation, not this NLP, so it is not part of the default
    #: formulation × solver product of a comparison; a problem lists it (furuta's methods do)
    peer = True

    @classmethod
    def applies_to(cls, nlp: NLP) -> tuple[bool, str]:
        if not do_mpc_available():
            return False, "do-mpc is not installed (pip install 'ocp-workbench[peers]')"
        if not nlp.dynamics_defects or not nlp.is_horizon:
            return False, "a peer of the whole horizon problem: offered once, on the constrained formulation"
        prob = nlp.problem
        missing = [what for what, has in (("path constraints", prob.path_constraints is not None),
                                          ("terminal constraints", prob.terminal_constraints is not None),
                                          ("control rates (its rterm is a quadratic penalty on Δu only)",
                                           prob.has_control_rates)) if has]
        if missing:
            return False, f"the adapter does not hand {', '.join(missing)} to do-mpc"
        return True, ""

    def prepare(self, nlp: NLP) -> None:
        self._mpc = nlp.function(f"do-mpc:{sorted(self.opts.items())}", lambda: _build(nlp.problem, self.opts))

    def run(self, nlp: NLP, w0, p) -> SolveResult:
        mpc, window, pm_fixed = self._mpc
        prob: HorizonProblem = nlp.problem
        m = prob.model
        nq, HL, M = m.nq, prob.horizon, prob.n_controls
        sl = prob.parameter_slices
        x1 = p[sl["x1"]]
        pm = p[sl["model"]]
        if not np.allclose(pm, pm_fixed, rtol=0, atol=0):
            raise ValueError("p: do-mpc's MPC is built for the problem's own model parameters; this instance has others")
        window[:] = p[sl["reference"]].reshape(nq, HL, order="F")
        tic = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
            warnings.simplefilter("ignore", FutureWarning)  # do-mpc calls numpy on CasADi values (CasADi 3.8 warns)
            if not getattr(mpc, "_workbench_started", False):  # its first guess: every state at x(1), not 0
                mpc.x0 = x1.reshape(-1, 1)
                mpc.set_initial_guess()
                mpc._workbench_started = True
            mpc.make_step(x1.reshape(-1, 1))
        wall = time.perf_counter() - tic
        stats = getattr(mpc, "solver_stats", None) or {}
        U = np.hstack([np.asarray(mpc.opt_x_num["_u", k, 0]).reshape(-1, 1) for k in range(M)])
        w = nlp.guess_from_controls(U, p)
        status = str(stats.get("return_status", "missing status"))
        res = finish(nlp, self.name, w, p, success=stats.get("success") is True, status=status, message=status,
                     iterations=int(stats.get("iter_count", 0)), wall_time=wall,
                     solver_time=float(stats.get("t_wall_total", wall)))
        if res.success and not res.max_violation <= nlp.feasibility_tol:
            res.success, res.status = False, "infeasible"
        return res


def _build(prob: HorizonProblem, o: dict):
    """The do-mpc MPC of ``prob`` → (mpc, the reference window it reads, the fixed parameters)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # do-mpc warns about its optional extras at import
        import do_mpc
    st = stage_functions(prob, scaled=False)  # do-mpc's model is in the user's units, scaled by do-mpc
    m = prob.model
    nx, nu, nq, M, order = m.nx, m.nu, m.nq, prob.n_controls, prob.order
    pm = np.asarray(prob.default_parameters, float)
    model = do_mpc.model.Model("continuous", "SX")
    x = model.set_variable("_x", "x", shape=(nx, 1))
    u = model.set_variable("_u", "u", shape=(nu, 1))
    r = model.set_variable("_tvp", "r", shape=(nq, 1))
    r_next = model.set_variable("_tvp", "r_next", shape=(nq, 1))
    a = model.set_variable("_tvp", "a")
    b = model.set_variable("_tvp", "b")
    model.set_rhs("x", m.xdot(x, u, pm))
    model.setup()
    mpc = do_mpc.controller.MPC(model)
    nlpsol_opts = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": 0, "ipopt.tol": float(o["tol"]),
                   "ipopt.acceptable_tol": float(o["acceptable_tol"]), "ipopt.max_iter": int(o["max_iter"])}
    mpc.set_param(n_horizon=M, t_step=prob.dt, state_discretization="collocation", collocation_type="radau",
                  collocation_deg=int(o["collocation_deg"]), collocation_ni=int(o["collocation_ni"]),
                  store_full_solution=False, nlpsol_opts=nlpsol_opts)
    lterm = st.stage_cost(x, u, ca.vertcat(r, r_next), pm, a, b)
    R_last = ca.horzcat(r, r_next)[:, :order]
    mterm = st.terminal_cost(x, R_last, pm, st.a_terminal)
    mpc.set_objective(lterm=lterm, mterm=mterm)
    mpc.set_rterm(u=0.0)
    if prob.has_bounds:  # ±inf entries are "no bound" to do-mpc too
        mpc.bounds["lower", "_u", "u"] = prob.lbu
        mpc.bounds["upper", "_u", "u"] = prob.ubu
    if prob.has_state_bounds:
        mpc.bounds["lower", "_x", "x"] = prob.lbx
        mpc.bounds["upper", "_x", "x"] = prob.ubx
    if prob.is_scaled:
        mpc.scaling["_x", "x"] = prob.state_scales
        mpc.scaling["_u", "u"] = prob.control_scales
    window = np.zeros((nq, prob.horizon))
    template = mpc.get_tvp_template()
    a_k = np.concatenate([st.a, [st.a_terminal]])
    b_k = np.concatenate([st.b, [0.0]])

    def tvp_fun(t_now):
        for k in range(M + 1):  # do-mpc's tvp index k = stage k; the terminal stage reads r, r_next at M
            template["_tvp", k, "r"] = window[:, k]
            template["_tvp", k, "r_next"] = window[:, min(k + 1, prob.horizon - 1)]
            template["_tvp", k, "a"] = a_k[k]
            template["_tvp", k, "b"] = b_k[k]
        return template

    mpc.set_tvp_fun(tvp_fun)
    with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        mpc.setup()
    return mpc, window, pm
