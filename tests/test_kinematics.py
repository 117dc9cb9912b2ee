"""Serial chains from data (workbench.blocks.kinematics): homogeneous matrices (2.7)/(2.9), Rodrigues
(2.8), the (2.11) Jacobian by AD against finite differences, (2.14), (3.37), indicators."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from workbench_problems.arm7_ik import KINEMATICS, make_chain
from workbench.blocks.kinematics import SerialChain, orientation_error, rodrigues, twist_to_goal

RNG = np.random.default_rng(7)


@pytest.fixture(scope="module")
def arm():
    return make_chain()


def test_home_position_of_the_arm(arm):
    r, O = arm.pose(np.zeros(7))
    k = KINEMATICS
    # TCP at S + l + L + 1 along x and h + l high (shifts (2.16) plus r̃ = [1, 0, 0, 1]).
    np.testing.assert_allclose(r, [k["S"] + k["l"] + k["L"] + 1.0, 0.0, k["h"] + k["l"]], atol=1e-12)
    np.testing.assert_allclose(O, np.eye(3), atol=1e-12)
    assert arm.smallest_singular_value(np.zeros(7)) > 0.5  # home is not singular


def test_rodrigues_is_a_rotation_about_its_axis():
    e = np.array([1.0, 2.0, -2.0]) / 3.0
    O = np.asarray(ca.evalf(rodrigues(0.7, ca.DM(e))))
    np.testing.assert_allclose(O @ O.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(O) == pytest.approx(1.0)
    np.testing.assert_allclose(O @ e, e, atol=1e-12)
    assert np.trace(O) == pytest.approx(1 + 2 * np.cos(0.7))


def test_jacobian_matches_finite_differences_of_forward_kinematics(arm):
    """[ṙ; 0] = (Σ ξ̇_i G^(i))[r; 1] (2.6) and the rotational block Ȯ Oᵀ, with J from (2.11) by AD,
    against central differences of the forward kinematics."""
    eps = 1e-6
    for _ in range(5):
        q = RNG.uniform(-1.0, 1.0, 7)
        v = RNG.normal(size=7)
        r_plus, O_plus = arm.pose(q + eps * v)
        r_minus, O_minus = arm.pose(q - eps * v)
        rdot_fd = (r_plus - r_minus) / (2 * eps)
        np.testing.assert_allclose(arm.tcp_velocity(q, v), rdot_fd, rtol=1e-6, atol=1e-7)
        Omega_fd = (O_plus - O_minus) / (2 * eps) @ arm.pose(q)[1].T
        x = arm.twist(q, v)
        np.testing.assert_allclose(x[:3], [Omega_fd[0, 1], Omega_fd[0, 2], Omega_fd[1, 2]], rtol=1e-6, atol=1e-7)
        T_fd = (np.asarray(arm.transform_function(q + eps * v)) - np.asarray(arm.transform_function(q - eps * v))) / (2 * eps)
        G_fd = T_fd @ np.linalg.inv(np.asarray(arm.transform_function(q)))
        np.testing.assert_allclose(x[3:], G_fd[:3, 3], rtol=1e-6, atol=1e-7)
        # ∂F/∂q of (3.37) too
        F_fd = (arm.forward(q + eps * v) - arm.forward(q - eps * v)) / (2 * eps)
        np.testing.assert_allclose(arm.task_jacobian(q) @ v, F_fd, rtol=1e-6, atol=1e-7)


def test_any_chain_planar_two_link_with_a_slide():
    """A chain given only as data: rotation about z, rotation about z at l1, a slide along x."""
    l1, l2 = 0.7, 0.4
    E = np.array([[0, 0, 1], [0, 0, 0], [1, 1, 0]], float)
    R = np.array([[0, l1, 0], [0, 0, 0], [0, 0, 0]], float)
    chain = SerialChain(E, R, "rrs", tcp=(l2, 0, 0, 1), name="planar")
    q1, q2, s = 0.3, -0.8, 0.25
    r = chain.position([q1, q2, s])
    expected = [l1 * np.cos(q1) + (l2 + s) * np.cos(q1 + q2), l1 * np.sin(q1) + (l2 + s) * np.sin(q1 + q2), 0.0]
    np.testing.assert_allclose(r, expected, atol=1e-12)
    J = chain.jacobian([q1, q2, s])
    assert J.shape == (6, 3)
    # a 3-joint chain cannot span the 6-D twist space: √det(JJᵀ) = 0
    assert chain.manipulability([q1, q2, s]) == pytest.approx(0.0, abs=1e-9)


def test_indicators_are_consistent(arm):
    q = RNG.uniform(-0.8, 0.8, 7)
    sv = np.linalg.svd(arm.jacobian(q), compute_uv=False)
    assert arm.manipulability(q) == pytest.approx(np.prod(sv), rel=1e-9)
    assert arm.smallest_singular_value(q) == pytest.approx(sv[-1])


def test_orientation_error_and_twist_to_goal(arm):
    q = RNG.uniform(-0.5, 0.5, 7)
    r, O = arm.pose(q)
    eps = 1e-4
    Oz = np.array([[np.cos(eps), -np.sin(eps), 0], [np.sin(eps), np.cos(eps), 0], [0, 0, 1]])
    err = orientation_error(Oz @ O, O)  # (2.14): rotation ε about z → G12 = −ε
    np.testing.assert_allclose(err, [-eps, 0, 0], atol=1e-10)
    # the twist that reaches a nearby pose is realised by the Jacobian to first order
    v = RNG.normal(size=7) * 1e-2
    dt = 1e-3
    r1, O1 = arm.pose(q + dt * v)
    np.testing.assert_allclose(twist_to_goal(r, O, r1, O1, dt), arm.twist(q, v), atol=1e-4)


@pytest.mark.parametrize("kwargs, field", [
    ({"axes": np.zeros((2, 3))}, "axes"),
    ({"shifts": np.zeros((3, 2))}, "shifts"),
    ({"joint_types": "rrx"}, "joint_types"),
    ({"tcp": (1, 0, 0, 0)}, "tcp"),
    ({"axes": np.ones((3, 3))}, "axes"),
])
def test_bad_chain_data_names_the_field(kwargs, field):
    base = {"axes": np.eye(3), "shifts": np.zeros((3, 3)), "joint_types": "rrr", "tcp": (1, 0, 0, 1)}
    with pytest.raises(ValueError, match=field):
        SerialChain(**{**base, **kwargs})


def test_bad_joint_vector(arm):
    with pytest.raises(ValueError, match="q"):
        arm.pose(np.zeros(6))
    with pytest.raises(ValueError, match="kinematics"):
        make_chain(H=1.0)
