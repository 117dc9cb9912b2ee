"""The FPI-based adaptive tracker of Fig. 3.1: kinematic block → deformation → approximate model
(CTC) → optional anti-windup limits, and :class:`ReferenceTracking`, the controller that tracks a
known nominal trajectory q^N(t) in :func:`workbench.loop.simulate.simulate`.

One cycle of :meth:`AdaptiveTracker.step` (thesis §3.1, §3.5):

1. λ from the previous cycle's limited force (anti-windup step 5; λ = kind default otherwise)
2. q̈^Des = kinematic block (3.3)/(3.4), PID/PD-interpolated by λ, e_Int clamped (steps 1–2)
3. q̈^Def = deformation.step(q̈^Des, q̈^Real of the previous cycle)           (3.14/3.20/Alg. 1/4.4)
4. q̈̄^Def = q̈_max σ(q̈^Def/q̈_max)  (anti-windup step 3: the model's input only; the iteration
   keeps q̈^Def, clipped to ±q̈_max under the ``deformed_state="clip"`` reading)
5. Q = Ĥ q̈̄^Def + ĥ  (approximate model), Q_lim = Q_max σ(Q/Q_max), λ update (steps 4–5)

Non-adaptive CTC is the same tracker with ``deformation=None``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import casadi as ca
import numpy as np

from workbench.core.fastcall import BufferedFunction
from workbench.blocks.control.ctc import ComputedTorque
from workbench.blocks.control.fpi import Deformation, NoDeformation
from workbench.blocks.control.kinematic import KinematicBlock
from workbench.blocks.control.saturation import AntiWindup

__all__ = ["TrackerOutput", "AdaptiveTracker", "ReferenceTracking"]


@dataclass
class TrackerOutput:
    """Signals of one tracker cycle (arrays of length nq; ``weight`` is λ)."""

    force: np.ndarray            # Q exerted (Q_lim with the anti-windup scheme)
    force_computed: np.ndarray   # Q of the approximate model before the sigmoid torque limit
    qdd_desired: np.ndarray      # q̈^Des
    qdd_deformed: np.ndarray     # q̈^Def (before the step-3 limit)
    qdd_model_input: np.ndarray  # what the approximate model received (q̈̄^Def)
    error: np.ndarray
    error_integral: np.ndarray
    weight: np.ndarray
    adaptation: float            # the deformation's adaptation signal (e.g. rotation angle)

    def signals(self) -> dict[str, np.ndarray | float]:
        return {"force": self.force, "force_computed": self.force_computed, "qdd_desired": self.qdd_desired,
                "qdd_deformed": self.qdd_deformed, "qdd_model_input": self.qdd_model_input,
                "error": self.error, "error_integral": self.error_integral, "weight": self.weight,
                "adaptation": self.adaptation}


class AdaptiveTracker:
    """Kinematic block + deformation + approximate-model CTC (+ anti-windup).

    kinematic: :class:`KinematicBlock`; ctc: :class:`ComputedTorque` with the approximate
    parameters (swap them with ``tracker.ctc.set_parameters``); deformation: a
    :class:`~workbench.blocks.control.fpi.Deformation` or None (non-adaptive CTC);
    anti_windup: :class:`AntiWindup` or None (what step 3 does to the iteration's state is its
    ``deformed_state``, see :mod:`.saturation`).
    """

    def __init__(self, kinematic: KinematicBlock, ctc: ComputedTorque, deformation: Deformation | None = None,
                 anti_windup: AntiWindup | None = None, compiled: bool = True) -> None:
        if not isinstance(kinematic, KinematicBlock):
            raise ValueError("kinematic: expected a KinematicBlock")
        if not isinstance(ctc, ComputedTorque):
            raise ValueError("ctc: expected a ComputedTorque")
        ctc.model.require_full_actuation("the FPI adaptive tracker (q̈^Def → Q = Ĥq̈^Def + ĥ, Fig. 3.1)")
        if kinematic.nq != ctc.model.nq:
            raise ValueError(f"kinematic: nq = {kinematic.nq} but the model has {ctc.model.nq} coordinates")
        self.kinematic, self.ctc = kinematic, ctc
        self.deformation = deformation if deformation is not None else NoDeformation()
        self.anti_windup = anti_windup
        self.compiled = bool(compiled)
        self._fast: tuple | None = None  # (blocks it was built for, BufferedFunction)
        if anti_windup is not None and anti_windup.e_int_max is not None and kinematic.e_int_max is None:
            kinematic.e_int_max = anti_windup.e_int_max  # step 1 of the scheme
        self.reset()

    @property
    def adaptive(self) -> bool:
        return not isinstance(self.deformation, NoDeformation)

    def reset(self) -> None:
        self._fast = None  # block constants may have changed: rebuild on the next step
        self.kinematic.reset()
        self.deformation.reset()
        self.ctc.reset()
        if self.anti_windup is not None:
            self.anti_windup.reset()

    def _fast_step(self) -> BufferedFunction | None:
        """:meth:`symbolic_step` as one buffered Function (≈ 3 µs a cycle against ≈ 60 µs of
        NumPy calls for the 4-DOF SCARA tracker), or None where it does not apply (anti-windup,
        a deformation without a symbolic form, ``compiled=False``). Built for the current
        blocks and their constants; rebuilt when a block object is replaced or on reset()."""
        blocks = (self.kinematic, self.deformation, self.ctc, self.anti_windup)
        if self._fast is not None and all(a is b for a, b in zip(self._fast[0], blocks)):
            return self._fast[1]
        fn = None
        symbolic = type(self.deformation)._symbolic_update is not Deformation._symbolic_update
        if self.compiled and self.anti_windup is None and symbolic:
            nq = self.kinematic.nq
            v = [ca.SX.sym(n, nq) for n in ("qn", "qdn", "qddn", "q", "qd", "resp", "ei", "qdef")]
            started, par = ca.SX.sym("started"), ca.SX.sym("p", self.ctc.model.n_parameters)
            sig = self.symbolic_step(*v, started, par)
            fn = BufferedFunction(ca.Function("tracker_step", [*v, started, par],
                                              [sig[k] for k in ("force", "qdd_desired", "qdd_deformed", "error",
                                                                "error_integral", "adaptation")]))
        self._fast = (blocks, fn)
        return fn

    def step(self, q_nominal, qd_nominal, qdd_nominal, q, qd, qdd_response=None) -> TrackerOutput:
        """One control cycle; ``qdd_response`` is the realized (or estimated) q̈ caused by the
        previous cycle's model input (None at the first cycle). Runs :meth:`symbolic_step` as one
        Function call where it applies (:meth:`_fast_step`), the blocks' NumPy steps otherwise;
        the two agree to rounding (tests/test_control.py)."""
        fast = self._fast_step()
        if fast is not None:
            return self._step_compiled(fast, q_nominal, qd_nominal, qdd_nominal, q, qd, qdd_response)
        aw = self.anti_windup
        weight = None if aw is None else aw.weight
        kin = self.kinematic.step(q_nominal, qd_nominal, qdd_nominal, q, qd, weight=weight)
        qdd_def = self.deformation.step(kin.qdd_desired, qdd_response)
        qdd_in = qdd_def
        if aw is not None:
            bounded = aw.bound_state(qdd_def)
            if bounded is not None:  # the "clip" reading, only while |q̈^Def| > q̈_max
                self.deformation.overwrite(bounded)
                qdd_def = bounded
            qdd_in = aw.limit_deformed(qdd_def)  # step 3: the approximate model's input, not the state
        Q = self.ctc.force(q, qd, qdd_in)
        if aw is None:
            Q_out = Q
            lam = np.full(Q.shape, 1.0 if self.kinematic.kind == "PID" else 0.0)
        else:
            Q_out = aw.limit_force(Q)
            lam = np.broadcast_to(np.asarray(weight, float), Q.shape).copy()
            aw.update_weight(Q_out)
        return TrackerOutput(Q_out, Q, kin.qdd_desired, qdd_def, qdd_in, kin.error, kin.error_integral, lam,
                             float(self.deformation.signal))

    def _step_compiled(self, fast: BufferedFunction, q_nominal, qd_nominal, qdd_nominal, q, qd,
                       qdd_response) -> TrackerOutput:
        kin, dfm = self.kinematic, self.deformation
        started = dfm.qdd_deformed is not None and qdd_response is not None
        a = fast.args
        try:
            a[0][:], a[1][:], a[2][:], a[3][:], a[4][:] = q_nominal, qd_nominal, qdd_nominal, q, qd
            a[5][:] = qdd_response if started else 0.0
            a[7][:] = dfm.qdd_deformed if started else 0.0
        except ValueError:
            raise ValueError(f"q_nominal/qd_nominal/qdd_nominal/q/qd/qdd_response: expected {kin.nq} values each") from None
        ei = kin.error_integral
        a[6][:] = ei
        a[8][0] = float(started)
        a[9][:] = self.ctc.parameters
        fast._eval()
        force, des, qdd_def, err, ei_next, adapt = fast.outputs
        kin.error_integral = ei_next.copy()
        dfm.qdd_deformed, dfm.signal = qdd_def.copy(), float(adapt[0])
        Q = force.copy()
        lam = np.full(Q.shape, 1.0 if kin.kind == "PID" else 0.0)
        return TrackerOutput(Q, Q.copy(), des.copy(), dfm.qdd_deformed.copy(), dfm.qdd_deformed.copy(), err.copy(),
                             ei.copy(), lam, dfm.signal)

    def symbolic_step(self, q_nominal, qd_nominal, qdd_nominal, q, qd, qdd_response, error_integral,
                      qdd_deformed, started, parameters):
        """:meth:`step` as CasADi expressions for a compiled control cycle (no anti-windup):
        ``error_integral``, ``qdd_deformed`` are the blocks' stored states, ``started`` is 1 from
        the second cycle on, ``parameters`` the approximate model's vector. Returns a dict with
        force, qdd_desired, qdd_deformed, error, error_integral (the *next* integral) and
        adaptation."""
        if self.anti_windup is not None:
            raise NotImplementedError("AdaptiveTracker: the compiled control cycle has no anti-windup scheme")
        des, e, _, ei_next = self.kinematic.symbolic_step(q_nominal, qd_nominal, qdd_nominal, q, qd, error_integral)
        qdd_def, signal = self.deformation.symbolic_step(des, qdd_response, qdd_deformed, started)
        force = self.ctc.function(q, qd, qdd_def, parameters)
        return {"force": force, "qdd_desired": des, "qdd_deformed": qdd_def, "error": e,
                "error_integral": ei_next, "adaptation": signal}

    def config(self) -> dict:
        return {"kinematic": self.kinematic.config(), "ctc": self.ctc.config(),
                "deformation": self.deformation.config(),
                "anti_windup": None if self.anti_windup is None else self.anti_windup.config()}


class ReferenceTracking:
    """Controller for :func:`workbench.loop.simulate.simulate` that tracks a known nominal q^N(t).

    reference: t -> (q^N, q̇^N, q̈^N), each nq values (see :func:`finite_difference_reference`
    to derive q̇^N, q̈^N from q^N(t) alone).
    """

    def __init__(self, tracker: AdaptiveTracker, reference: Callable[[float], tuple]) -> None:
        self.tracker, self.reference = tracker, reference

    def reset(self) -> None:
        self.tracker.reset()

    def step(self, t: float, measurement) -> tuple[np.ndarray, dict]:
        qn, qdn, qddn = self.reference(t)
        out = self.tracker.step(qn, qdn, qddn, measurement.q, measurement.qd, measurement.qdd)
        sig = out.signals()
        sig.update({"q_nominal": np.asarray(qn, float), "qd_nominal": np.asarray(qdn, float),
                    "qdd_nominal": np.asarray(qddn, float)})
        return out.force, sig

    def config(self) -> dict:
        return {"type": "reference_tracking", **self.tracker.config()}


def finite_difference_reference(position: Callable[[float], Sequence[float]], h: float = 1e-5) -> Callable:
    """(q^N, q̇^N, q̈^N)(t) from q^N(t) by central differences of step h (for references given
    only as positions)."""
    def ref(t: float):
        q0 = np.asarray(position(t), float)
        qp, qm = np.asarray(position(t + h), float), np.asarray(position(t - h), float)
        return q0, (qp - qm) / (2 * h), (qp - 2 * q0 + qm) / h**2
    return ref
