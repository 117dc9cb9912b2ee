"""Model: forward dynamics derived by AD from the inverse form, variants, bad input."""
import casadi as ca
import numpy as np
import pytest

from workbench import Model
from workbench_problems.furuta import make_model

PENDULUM = {"m": (1.3, "mass [kg]"), "l": (0.7, "length [m]"), "b": (0.05, "damping [N·m·s]"), "g": (9.81, "[m/s²]")}


def pendulum():
    return Model.from_inverse_dynamics(
        "pendulum", ["q"], PENDULUM,
        lambda q, qd, qdd, p: [p["m"] * p["l"] ** 2 * qdd[0] + p["b"] * qd[0] + p["m"] * p["g"] * p["l"] * ca.sin(q[0])])


def test_forward_dynamics_matches_hand_written_pendulum():
    model = pendulum()
    pv = model.parameter_values()
    m, l, b, g = pv
    rng = np.random.default_rng(0)
    for _ in range(5):
        q, qd, u = rng.normal(size=3)
        expected = (u - b * qd - m * g * l * np.sin(q)) / (m * l**2)
        assert float(model.forward_dynamics(q, qd, u, pv)) == pytest.approx(expected, rel=1e-12)
    assert float(model.mass_matrix(0.3, 0.0, pv)) == pytest.approx(m * l**2)


def test_two_link_arm_forward_dynamics_against_closed_form():
    """Planar 2-link arm with point masses: H and h by AD equal the textbook closed form."""
    pars = {"m1": 1.0, "m2": 0.5, "l1": 0.6, "l2": 0.4}

    def inv(q, qd, qdd, p):
        m1, m2, l1, l2 = p["m1"], p["m2"], p["l1"], p["l2"]
        c2, s2 = ca.cos(q[1]), ca.sin(q[1])
        H11 = (m1 + m2) * l1**2 + m2 * l2**2 + 2 * m2 * l1 * l2 * c2
        H12 = m2 * l2**2 + m2 * l1 * l2 * c2
        H22 = m2 * l2**2
        h1 = -m2 * l1 * l2 * s2 * (2 * qd[0] * qd[1] + qd[1] ** 2)
        h2 = m2 * l1 * l2 * s2 * qd[0] ** 2
        return [H11 * qdd[0] + H12 * qdd[1] + h1, H12 * qdd[0] + H22 * qdd[1] + h2]

    model = Model.from_inverse_dynamics("arm2", ["q1", "q2"], pars, inv)
    pv = model.parameter_values()
    q, qd, u = np.array([0.3, -0.7]), np.array([1.1, 0.4]), np.array([0.5, -0.2])
    m1, m2, l1, l2 = pv
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    H = np.array([[(m1 + m2) * l1**2 + m2 * l2**2 + 2 * m2 * l1 * l2 * c2, m2 * l2**2 + m2 * l1 * l2 * c2],
                  [m2 * l2**2 + m2 * l1 * l2 * c2, m2 * l2**2]])
    h = np.array([-m2 * l1 * l2 * s2 * (2 * qd[0] * qd[1] + qd[1] ** 2), m2 * l1 * l2 * s2 * qd[0] ** 2])
    np.testing.assert_allclose(np.asarray(model.forward_dynamics(q, qd, u, pv)).ravel(), np.linalg.solve(H, u - h),
                               rtol=1e-12)
    xdot = np.asarray(model.xdot(np.r_[q, qd], u, pv)).ravel()
    np.testing.assert_allclose(xdot[:2], qd)


def test_furuta_energy_consistent_mass_matrix_is_symmetric_positive_definite_and_round_trips():
    model = make_model()
    rng = np.random.default_rng(1)
    for variant in ("exact", "heavy", "tracking"):
        pv = model.parameter_values(variant)
        q, qd, qdd = rng.normal(size=(3, 2))
        H = np.asarray(model.mass_matrix(q, qd, pv))
        np.testing.assert_allclose(H, H.T, atol=1e-15)
        assert np.all(np.linalg.eigvalsh(H) > 0)
        u = model.inverse_dynamics(q, qd, qdd, pv)
        np.testing.assert_allclose(np.asarray(model.forward_dynamics(q, qd, u, pv)).ravel(), qdd, rtol=1e-10)
    as_printed = make_model("as-printed")
    H = np.asarray(as_printed.mass_matrix([0.1, 0.4], [0, 0], as_printed.parameter_values()))
    assert abs(H[1, 0]) < 1e-15 < abs(H[0, 1])  # the typeset (3.28) has no q̈1 term in row 2


def test_variants_scale_table_3_2():
    model = make_model()
    exact, heavy, tracking = (model.parameter_dict(v) for v in ("exact", "heavy", "tracking"))
    assert heavy["m1"] == pytest.approx(2 * exact["m1"]) and tracking["J2xx"] == pytest.approx(0.5 * exact["J2xx"])
    assert heavy["L1"] == exact["L1"] and heavy["g"] == exact["g"]


def test_first_order_model():
    vdp = Model.from_state_space("vdp", ["x", "v"], ["u"], {"mu": 1.0},
                                 lambda x, u, p: [x[1], p["mu"] * (1 - x[0] ** 2) * x[1] - x[0] + u[0]])
    assert vdp.order == 1 and vdp.nx == 2
    np.testing.assert_allclose(np.asarray(vdp.xdot([2.0, 1.0], [0.5], [1.0])).ravel(), [1.0, -3 - 2 + 0.5])
    with pytest.raises(ValueError, match="first order"):
        vdp.forward_dynamics


def test_bad_model_input_raises_value_error_naming_the_field():
    model = pendulum()
    with pytest.raises(ValueError, match="unknown variant 'nope'"):
        model.parameter_values("nope")
    with pytest.raises(ValueError, match="unknown parameter 'mass'"):
        model.add_variant("bad", {"mass": 2.0})
    with pytest.raises(ValueError, match="finite"):
        model.add_variant("bad", {"m": float("nan")})
    with pytest.raises(ValueError, match="finite"):
        Model.from_inverse_dynamics("p", ["q"], {"m": float("nan")}, lambda q, qd, qdd, p: [p["m"] * qdd[0]])
    with pytest.raises(ValueError, match="affine"):
        Model.from_inverse_dynamics("p", ["q"], {"m": 1.0}, lambda q, qd, qdd, p: [p["m"] * qdd[0] ** 3])
    with pytest.raises(ValueError, match="expected 2 generalized forces"):
        Model.from_inverse_dynamics("p", ["a", "b"], {"m": 1.0}, lambda q, qd, qdd, p: [qdd[0]])
    with pytest.raises(ValueError, match="x0: expected 2 values"):
        model.check_state([1.0, 2.0, 3.0], "x0")


def test_euler_step_is_one_explicit_euler_step_of_the_model():
    """x(k+1) = x(k) + Δt f(x(k), u(k)) — the grid the UKF's process model and every formulation share."""
    m = Model.from_state_space("decay", ["x", "y"], ["u"], {"a": 2.0}, lambda x, u, p: [-p["a"] * x[0] + u[0], x[0]])
    x1 = np.asarray(m.euler_step(np.array([1.0, 0.5]), np.array([3.0]), m.parameter_values(), 0.1), float).ravel()
    assert x1 == pytest.approx([1.0 + 0.1 * (-2.0 + 3.0), 0.5 + 0.1 * 1.0])
