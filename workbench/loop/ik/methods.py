"""The IK methods by name: :data:`IK_METHODS` maps a name to a factory

    factory(chain, trajectory, dt, *, target=, limit_width=, lower_factor=, cost=, rhc=, rg=, jit=, polish=) -> IKMethod

that builds the method with its thesis settings (a factory takes every keyword and uses the
ones that concern it), and :func:`make_ik_method` looks one up. A new IK method is one
registration here; a problem names the methods it offers, never their classes.

``jit`` (None: where a C compiler exists) only changes the speed of the CasADi functions, never
the numbers; ``rhc`` / ``rg`` (the method's settings) take precedence over it.
"""
from __future__ import annotations

from typing import Any, Callable

from workbench.blocks.kinematics import SerialChain
from workbench.core.registry import Registry
from workbench.loop.ik.base import IKMethod, JointLimitCost, PseudoinverseIK
from workbench.loop.ik.receding_horizon import RecedingHorizonIK, RHCSettings
from workbench.loop.ik.reduced_gradient import ReducedGradientIK, ReducedGradientSettings

__all__ = ["IK_METHODS", "make_ik_method"]

IK_METHODS: Registry[Callable[..., IKMethod]] = Registry("IK method", home=__name__)  # registered below


def _pseudoinverse(chain: SerialChain, trajectory, dt: float, *, target: str = "next-pose", **_: Any) -> IKMethod:
    """The Moore–Penrose baseline (2.5)."""
    return PseudoinverseIK(chain, trajectory, dt, target=target)


def _reduced_gradient(chain: SerialChain, trajectory, dt: float, *, target: str = "next-pose",
                      limit_width: float | None = None, lower_factor: str = "symmetric",
                      cost: JointLimitCost | None = None, rg: ReducedGradientSettings | None = None,
                      jit: bool | None = None, polish: bool = True, **_: Any) -> IKMethod:
    """§2.2: the joint-limit cost (§2.2.2; ``cost``, else Table 2.2's with δ = ``limit_width``
    and the reading ``lower_factor``) under the single constraint, Table 2.2 (``polish=False``:
    the step stops at G ≤ μ, as printed)."""
    return ReducedGradientIK(chain, trajectory, dt, cost or JointLimitCost(limit_width=limit_width,
                                                                           lower_factor=lower_factor),
                             rg or ReducedGradientSettings(jit=jit, polish=polish), target=target)


def _receding_horizon(chain: SerialChain, trajectory, dt: float, *, rhc: RHCSettings | None = None,
                      jit: bool | None = None, **_: Any) -> IKMethod:
    """§3.4: the receding-horizon IK, Table 3.6 (``rhc``: basic or relaxed settings)."""
    return RecedingHorizonIK(chain, trajectory, dt, rhc or RHCSettings(jit=jit))


for _cls, _factory in ((PseudoinverseIK, _pseudoinverse), (ReducedGradientIK, _reduced_gradient),
                       (RecedingHorizonIK, _receding_horizon)):
    IK_METHODS.add(_cls.name, _factory)


def make_ik_method(name: str, chain: SerialChain, trajectory, dt: float, **settings: Any) -> IKMethod:
    """The IK method ``name`` (a :data:`IK_METHODS` name) on ``chain`` along ``trajectory``."""
    if name not in IK_METHODS:
        raise ValueError(f"methods: unknown IK method {name!r}; known: {', '.join(IK_METHODS.names())}")
    return IK_METHODS.get(name)(chain, trajectory, dt, **settings)
