"""Control blocks: deformations on static response functions, kinematic block, anti-windup,
CTC, LuGre friction, the third-order smoother and the plant."""
from __future__ import annotations

import numpy as np
import pytest

from workbench.blocks.control import (AbstractRotation, AdaptiveTracker, AntiWindup, ComputedTorque, ContinuousFPI, Dineva,
                               KinematicBlock, NoDeformation, RFPT, iterate_static)
from workbench.blocks.filters import ThirdOrderLowPass
from workbench.blocks.plant import TABLE_3_3, TABLE_3_8, ActuatorLimit, LuGreFriction, Plant


def linear_response(M, c):
    M, c = np.atleast_2d(M), np.atleast_1d(c)
    return lambda x: M @ np.atleast_1d(x) + c


# (deformation, response Jacobian, converging?)  — the thesis' contraction conditions:
# RFPT (3.17) 1 + K_c A_c B_c f'; Dineva (3.25) I + F'(x*) A J; abstract rotation ≈ I − λ_a J;
# continuous FPI (4.3c) 1 + (A/w) f'.
CASES = [
    (lambda: RFPT(2e3, -1.0, 0.125 / 2e3), [[0.3]], True),     # 1 − 0.125·0.3 = 0.96
    (lambda: RFPT(2e3, -1.0, 10.0 / 2e3), [[0.3]], False),     # 1 − 10·0.3 = −2
    (lambda: Dineva(A=-2.0, D=0.3), [[0.5, 0.1], [0.0, 0.6]], True),
    (lambda: Dineva(A=-10.0, D=0.3), [[0.5, 0.1], [0.0, 0.6]], False),
    (lambda: AbstractRotation(1e6, 1.0, qdd_max=1e4), [[0.5, 0.1], [0.0, 0.6]], True),
    (lambda: AbstractRotation(1e6, 1.0, qdd_max=1e4), [[2.5, 0.0], [0.0, 2.8]], False),
    (lambda: ContinuousFPI(A=-1.0, w=6.0, tau=1e-3), [[0.5]], True),
    (lambda: ContinuousFPI(A=-40.0, w=6.0, tau=1e-3), [[0.5]], False),
]


@pytest.mark.parametrize("make, J, converges", CASES)
def test_deformation_contraction_on_static_response(make, J, converges):
    deformation = make()
    J = np.array(J, float)
    n = J.shape[0]
    c = np.linspace(1.0, 2.0, n)
    desired = np.linspace(3.0, 4.0, n)
    rho = deformation.contraction_factor(J)
    assert (rho < 1) == converges
    # the abstract rotation works on vectors of norm R_a = 1e6: its floor is ~1e-7 in absolute terms
    tol = 1e-7 if isinstance(deformation, AbstractRotation) else 1e-9
    res = iterate_static(deformation, linear_response(J, c), desired, iterations=3000, tol=tol)
    if converges:
        assert res["converged"], res["status"]
        np.testing.assert_allclose(J @ res["qdd_deformed"] + c, desired, rtol=1e-6, atol=1e-6)
    else:
        assert res["diverged"] and not res["converged"]


def test_deformations_keep_the_fixed_point_and_start_at_desired():
    for deformation in (RFPT(1e6, -1.0, 0.1 / 1e6), Dineva(-2.0, 0.3), AbstractRotation(1e6), ContinuousFPI(-1, 6, 1e-3)):
        first = deformation.step([1.0, 2.0], None)
        np.testing.assert_allclose(first, [1.0, 2.0])  # (4.2a)
        again = deformation.step([1.0, 2.0], [1.0, 2.0])  # response = desired: fixed point
        np.testing.assert_allclose(again, first, atol=1e-9)


def test_deformations_are_made_by_name():
    """make_deformation looks the name up in DEFORMATIONS; the block made is the one named."""
    from workbench.blocks.control.fpi import DEFORMATIONS, make_deformation
    made = {"none": make_deformation("none"), "rfpt": make_deformation("rfpt", K_c=1e6, B_c=-1.0, A_c=0.1 / 1e6),
            "dineva": make_deformation("dineva", A=-2.0, D=0.3),
            "abstract-rotation": make_deformation("abstract-rotation", R_a=1e6),
            "continuous": make_deformation("continuous", A=-1, w=6, tau=1e-3)}
    assert sorted(made) == sorted(DEFORMATIONS.names())
    for name, block in made.items():
        assert type(block) is DEFORMATIONS.get(name) and block.name == name
    assert isinstance(made["rfpt"], RFPT) and isinstance(made["none"], NoDeformation)
    with pytest.raises(ValueError, match=r"deformation: expected one of \['abstract-rotation', 'continuous', "
                                         r"'dineva', 'none', 'rfpt'\], got 'rfp'"):
        make_deformation("rfp")


def test_abstract_rotation_as_printed_reading_is_selectable():
    with pytest.raises(ValueError, match="perp"):
        AbstractRotation(1e6, perp="other")
    d = AbstractRotation(1e6, perp="as-printed")
    d.step([1.0], None)
    assert np.all(np.isfinite(d.step([1.0], [0.5])))


def test_kinematic_block_pid_pd_and_clamp():
    kin = KinematicBlock(2.0, 0.1, 1, "PID", e_int_max=0.05)
    out = kin.step([1.0], [0.5], [0.2], [0.0], [0.0])
    # e = 1, ė = 0.5, e_Int = 0 at the first step
    np.testing.assert_allclose(out.qdd_pid, 0.2 + 3 * 4 * 1.0 + 3 * 2 * 0.5)
    np.testing.assert_allclose(out.qdd_pd, 0.2 + 4 * 1.0 + 2 * 2 * 0.5)
    out = kin.step([1.0], [0.5], [0.2], [0.0], [0.0], weight=0.25)
    np.testing.assert_allclose(kin.error_integral, [0.05])  # 0.1 + 0.1 clamped at 0.05
    np.testing.assert_allclose(out.qdd_desired, 0.25 * out.qdd_pid + 0.75 * out.qdd_pd)
    with pytest.raises(ValueError, match="weight"):
        kin.step([1.0], [0.5], [0.2], [0.0], [0.0], weight=1.5)
    with pytest.raises(ValueError, match="Lambda"):
        KinematicBlock(-1.0, 0.1, 1)


def test_anti_windup_limits_and_weight():
    aw = AntiWindup(300.0, 1e3, 0.05)
    Q = np.array([1e6, -150.0])
    Q_lim = aw.limit_force(Q)
    assert np.all(np.abs(Q_lim) < 300.0)
    np.testing.assert_allclose(Q_lim[1], 300 * (-0.5) / 1.5)
    lam = aw.update_weight(Q_lim)
    assert np.all((lam > 0.5) & (lam <= 1.0))  # λ = 1 − σ(|Q_lim|/Q_max), σ < 1/2 here
    assert np.all(np.abs(aw.limit_deformed([1e9, -1e9])) < 1e3)
    with pytest.raises(ValueError, match="Q_max"):
        AntiWindup(0.0, 1.0)


def _static_antiwindup_loop(deformed_state: str, desired: float, J: float, c: float, qdd_max: float = 1e3,
                            cycles: int = 1500):
    """The RFPT tracker with the §3.5 scheme on a static response q̈^Real = J·(model input) + c
    (no tracking error, so q̈^Des = q̈^N; Q_max so large that steps 4–5 are inert)."""
    model = _vdp_model()
    aw = AntiWindup(Q_max=1e12, qdd_max=qdd_max, e_int_max=0.05, deformed_state=deformed_state)
    tr = AdaptiveTracker(KinematicBlock(2.5, 1e-3, 1), ComputedTorque(model, "approximate"),
                         RFPT(2e3, -1.0, 0.125 / 2e3), aw)
    response, outs = None, []
    for _ in range(cycles):
        out = tr.step([0.0], [0.0], [desired], [0.0], [0.0], response)
        response = J * out.qdd_model_input + c
        outs.append(out)
    return tr, outs, response


def test_antiwindup_limits_the_model_input_only_and_the_iteration_reaches_its_fixed_point():
    # §3.5 step 3: "use this limited q̈̄^Def value as the input of the approximate dynamic model" — the
    # iteration keeps its own q̈^Def. Written back every cycle, σ(x) = x/(1+|x|) would leak ≈ |x|/q̈_max per
    # cycle and leave f(q̈̄^Def) at −6.8 instead of −20 m/s² although every value is inside the limit.
    tr, outs, response = _static_antiwindup_loop("free", desired=-20.0, J=0.3, c=5.0)
    last = outs[-1]
    np.testing.assert_allclose(response, [-20.0], atol=1e-6)       # the fixed point f(q̈̄^Def) = q̈^Des
    assert np.all(np.abs(last.qdd_deformed) < 1e3)                 # inside the limit: no clip reading can act
    np.testing.assert_allclose(tr.deformation.qdd_deformed, last.qdd_deformed)   # the state is not overwritten
    np.testing.assert_allclose(last.qdd_model_input, 1e3 * last.qdd_deformed / (1e3 + np.abs(last.qdd_deformed)))
    assert not np.allclose(last.qdd_model_input, last.qdd_deformed)


def test_antiwindup_clip_reading_bounds_the_state_only_above_the_limit():
    free = _static_antiwindup_loop("free", desired=-20.0, J=0.3, c=5.0, cycles=300)[1]
    clip = _static_antiwindup_loop("clip", desired=-20.0, J=0.3, c=5.0, cycles=300)[1]
    np.testing.assert_array_equal([o.force for o in free], [o.force for o in clip])   # never above q̈_max
    # unreachable target (J·q̈̄ + c with |q̈̄| < q̈_max can't reach it): the free state winds up, the clip holds
    _, free, _ = _static_antiwindup_loop("free", desired=-1500.0, J=0.3, c=5.0, qdd_max=1e3, cycles=600)
    tr, clip, _ = _static_antiwindup_loop("clip", desired=-1500.0, J=0.3, c=5.0, qdd_max=1e3, cycles=600)
    assert max(abs(o.qdd_deformed[0]) for o in free) > 1.9e3   # RFPT (3.14) runs towards −K_c
    assert max(abs(o.qdd_deformed[0]) for o in clip) == pytest.approx(1e3)
    assert max(abs(o.qdd_model_input[0]) for o in clip) == pytest.approx(500.0)       # q̈_max σ(1) = q̈_max/2
    assert abs(tr.deformation.qdd_deformed[0]) <= 1e3
    with pytest.raises(ValueError, match="deformed_state"):
        AntiWindup(1.0, 1.0, deformed_state="fed-back")


def _vdp_model():
    from workbench_problems.vdp import make_model
    return make_model()


def test_ctc_exact_parameters_realise_the_deformed_acceleration_and_swap():
    from workbench_problems.furuta import make_model
    model = make_model()
    ctc = ComputedTorque(model, "exact")
    plant = Plant(model, 1e-3, "exact", x0=[0.1, 0.2, 0.3, -0.1])
    qdd = np.array([1.5, -0.7])
    plant.step(ctc.force(plant.q, plant.qd, qdd))
    np.testing.assert_allclose(plant.qdd_real, qdd, atol=1e-10)
    heavy = ctc.force([0.1, 0.2], [0.3, -0.1], qdd, parameters="heavy")
    ctc.set_parameters(model.parameter_values("heavy"))
    np.testing.assert_allclose(ctc.force([0.1, 0.2], [0.3, -0.1], qdd), heavy)
    with pytest.raises(ValueError, match="parameters"):
        ctc.set_parameters([1.0, 2.0])


def test_lugre_bristle_state_saturates_at_constant_velocity():
    for table, v in ((TABLE_3_3, 5.0), (TABLE_3_8, 10.0)):
        fr = LuGreFriction.from_table(table)
        fr.reset(1)
        for _ in range(500):
            fr.advance([v], 1e-2)
        z_ss = (table["F_C"] + table["F_S"] * np.exp(-v / table["v_s"])) / table["sigma0"]
        np.testing.assert_allclose(fr.z, [z_ss], rtol=1e-6)
        assert abs(fr.z[0] - table["F_C"] / table["sigma0"]) < 0.01 * table["F_C"] / table["sigma0"] + 1e-12
        F = fr.evaluate([v])
        np.testing.assert_allclose(F, table["sigma0"] * z_ss + table["F_v"] * v, rtol=1e-5)  # ż → 0
        z_neg = LuGreFriction.from_table(table)
        z_neg.reset(1)
        for _ in range(500):
            z_neg.advance([-v], 1e-2)
        np.testing.assert_allclose(z_neg.z, -fr.z, rtol=1e-9)  # sign follows the velocity


def test_lugre_sticking_keeps_the_bristle_memory():
    """At v = 0 the bristles hold their deflection (stick): z stays, F = σ0·z resists."""
    fr = LuGreFriction.from_table(TABLE_3_3)
    fr.reset(1)
    for _ in range(1000):
        fr.advance([1.0], 1e-3)
    z = fr.z.copy()
    for _ in range(100):
        fr.advance([0.0], 1e-3)
    np.testing.assert_allclose(fr.z, z)
    np.testing.assert_allclose(fr.evaluate([0.0]), TABLE_3_3["sigma0"] * z)
    euler = LuGreFriction.from_table(TABLE_3_3, integrator="euler")
    euler.reset(1)
    for _ in range(1000):
        euler.advance([1.0], 1e-3)
    np.testing.assert_allclose(euler.z, z, rtol=1e-3)  # both integrators agree where Euler is stable


def test_third_order_lowpass_unity_gain_and_ramp_lag():
    for method in ("euler", "exact"):
        f = ThirdOrderLowPass(100.0, 1e-3, 2, method=method)
        for _ in range(2000):
            y, yd, ydd = f.step([1.0, -2.0])
        np.testing.assert_allclose(y, [1.0, -2.0], atol=1e-8)
        f.reset()
        t = 1e-3 * np.arange(3000)
        for ti in t:
            y, yd, _ = f.step(ti)
        np.testing.assert_allclose(yd, 1.0, atol=1e-6)
        assert abs((t[-1] - y[0]) - 3 / 100.0) < 2e-3  # group delay 3/Λ
    with pytest.raises(ValueError, match="Lambda"):
        ThirdOrderLowPass(0.0, 1e-3)


def test_plant_actuator_limit_and_bad_input():
    model = _vdp_model()
    plant = Plant(model, 1e-3, "exact", actuator_limit=300.0)
    plant.step([1e4])
    np.testing.assert_allclose(plant.applied_force, [300.0])
    with pytest.raises(ValueError, match="Q"):
        plant.step([1.0, 2.0])
    with pytest.raises(ValueError, match="dt"):
        Plant(model, 0.0)
    with pytest.raises(ValueError, match="limit"):
        ActuatorLimit(-1.0)


def test_tracker_nondeformation_is_plain_ctc():
    model = _vdp_model()
    tr = AdaptiveTracker(KinematicBlock(2.5, 1e-3, 1), ComputedTorque(model, "approximate"), None)
    assert isinstance(tr.deformation, NoDeformation) and not tr.adaptive
    out = tr.step([0.1], [0.0], [0.0], [0.0], [0.0], [5.0])
    np.testing.assert_allclose(out.qdd_deformed, out.qdd_desired)
    with pytest.raises(ValueError, match="kinematic"):
        AdaptiveTracker(KinematicBlock(2.5, 1e-3, 2), ComputedTorque(model, "approximate"))


@pytest.mark.parametrize("make", [
    lambda: None,
    lambda: RFPT(2e3, -1.0, 0.125 / 2e3),
    lambda: RFPT(2e3, -1.0, 0.125 / 2e3, sigmoid="algebraic"),
    lambda: Dineva(A=-2.0, D=0.3),
    lambda: AbstractRotation(1e4, 0.7, qdd_max=1e3),
    lambda: AbstractRotation(1e4, 1.0, qdd_max=1e3, perp="as-printed"),
])
def test_tracker_compiled_step_equals_the_numpy_blocks(make):
    """AdaptiveTracker.step runs symbolic_step as one Function; compiled=False runs the NumPy
    blocks. Same signals over a closed loop on the SCARA model (4 joints, 3×3 mass block)."""
    from workbench_problems.scara import make_model
    model = make_model()
    outs = []
    for compiled in (True, False):
        tr = AdaptiveTracker(KinematicBlock(36.0, 1e-3, 4, "PID", qdd_max=1e3), ComputedTorque(model, "approximate"),
                             make(), compiled=compiled)
        assert (tr._fast_step() is not None) == compiled
        plant = Plant(model, 1e-3, "exact", x0=np.zeros(8))
        rows = []
        for k in range(200):
            t = 1e-3 * k
            qn = np.array([0.05 * np.sin(4 * t), 0.1 * np.sin(3 * t), 0.1 * np.sin(4 * t), 0.2 * np.sin(5 * t)])
            qdn = np.array([0.2 * np.cos(4 * t), 0.3 * np.cos(3 * t), 0.4 * np.cos(4 * t), np.cos(5 * t)])
            out = tr.step(qn, qdn, -np.array([16, 9, 16, 25]) * qn, plant.q, plant.qd, plant.qdd_real if k else None)
            plant.step(out.force)
            rows.append(np.concatenate([out.force, out.qdd_desired, out.qdd_deformed, out.error, out.error_integral,
                                        [out.adaptation], plant.x]))
        outs.append(np.array(rows))
    a, b = outs
    assert np.all(np.isfinite(a))
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.max(np.abs(b)))


def test_tracker_compiled_step_checks_shapes_and_falls_back_where_it_must():
    model = _vdp_model()
    tr = AdaptiveTracker(KinematicBlock(2.5, 1e-3, 1), ComputedTorque(model, "approximate"), Dineva(A=-2.0, D=0.3))
    with pytest.raises(ValueError, match="expected 1 values"):
        tr.step([0.1, 0.2], [0.0], [0.0], [0.0], [0.0])
    tr.deformation = ContinuousFPI(A=-1.0, w=6.0, tau=1e-3)  # no symbolic form: the NumPy blocks
    assert tr._fast_step() is None
    tr.step([0.1], [0.0], [0.0], [0.0], [0.0])
    aw = AdaptiveTracker(KinematicBlock(2.5, 1e-3, 1), ComputedTorque(model, "approximate"), Dineva(A=-2.0, D=0.3),
                         AntiWindup(Q_max=1.0, qdd_max=10.0))
    assert aw._fast_step() is None
