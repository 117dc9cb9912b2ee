"""Problem collections for ``workbench benchmark``: which problem, at which scenario, horizon HL
and number of replayed steps (the full size; ``--size quick`` replays at most 10).

``standard``: the thesis' problems at their scenarios, the example problems (among them a
stirred-tank reactor, a point robot around an obstacle, a hanging chain), the planar quadrotor
and the equality-constrained Hock–Schittkowski NLPs. A new problem joins with one
line: ``CollectionEntry("name", "scenario", horizon=HL, steps=N, source="…")``. ``sizes`` says
which sizes include an entry: the longest horizons and half of the NLPs only at full size (the
dense embedded builds at HL 30–40 take minutes of gcc on a cold compile cache), the tiny size
— the tests' — three problems.
"""
from __future__ import annotations

from workbench import CollectionEntry, ProblemCollection

ALL = ("tiny", "quick", "full")
DENSE = "the dense whole-horizon Newton (newton-compiled) needs minutes of symbolic derivation and gcc at HL ≥ 25"
HS = "Hock & Schittkowski (1981), problem {}"
RG = ("constrained/reduced-gradient", "single-constraint/reduced-gradient")
SLOW_RG = ("at its default 20000 iterations the reduced gradient's Python loop is far beyond the time limit on SCARA, "
           "and a solve cannot be stopped once started (a quick run spent ≈ 16 min in this problem's untimed first solves)")

COLLECTIONS = [ProblemCollection("standard", "thesis problems, examples, quadrotor, Hock–Schittkowski NLPs", [
    # horizon problems: the thesis'
    CollectionEntry("furuta", "tradeoff", horizon=6, steps=50, source="thesis §3.3.1, eq. (3.28)-(3.29) + effort",
                    thesis=True),
    CollectionEntry("furuta", "penalized", horizon=6, steps=50, source="thesis §3.3.1, force penalty C_F = 1000",
                    thesis=True),
    CollectionEntry("furuta", "tradeoff", horizon=25, steps=50, source="thesis §3.3.1 model at an MPC horizon",
                    thesis=True, skip={"embedded/newton-compiled": DENSE}),
    CollectionEntry("scara", "default", horizon=12, steps=50, source="thesis §3.3.2, set 1", thesis=True,
                    skip=dict.fromkeys(RG, SLOW_RG)),
    CollectionEntry("scara", "limit-500", horizon=12, steps=50, source="thesis §3.3.2, |F| ≤ 500 N", thesis=True),
    CollectionEntry("vdp-rhc", "default", horizon=10, steps=20, thesis=True,
                    source="thesis §3.5 model (3.38), Table 3.7, |Q| ≤ Q_max = 300 N, as an RHC"),
    CollectionEntry("robot3-rhc", "default", horizon=8, steps=20, thesis=True,
                    source="thesis §5.2.1 arm (5.6)-(5.8), Table 5.1, |Q| ≤ 100 N·m, as an RHC"),
    # horizon problems: not from the thesis
    CollectionEntry("cartpole", "default", horizon=12, steps=20, sizes=ALL,
                    source="cart-pole, |F| ≤ 2 N (problems/examples)"),
    CollectionEntry("cartpole", "default", horizon=40, steps=20, source="cart-pole at a long horizon",
                    sizes=("full",), skip={"embedded/newton-compiled": DENSE}),
    CollectionEntry("two-link", "default", horizon=10, steps=20, source="two-link arm, |τ| ≤ 0.8 N·m (problems/examples)"),
    CollectionEntry("two-tanks", "default", horizon=15, steps=20, sizes=ALL,
                    source="two tanks, input and state bounds (problems/examples)"),
    CollectionEntry("quadrotor", "default", horizon=20, steps=20,
                    source="planar quadrotor (Tedrake, Underactuated Robotics), thrust bounds"),
    CollectionEntry("quadrotor", "tilt-limit", horizon=20, steps=20,
                    source="planar quadrotor with |θ| ≤ 0.15 rad as a path constraint"),
    CollectionEntry("cstr", "default", horizon=20, steps=10,
                    source="van de Vusse CSTR (Klatt & Engell 1998, do-mpc's parameters), state and input bounds, scaled"),
    CollectionEntry("point-robot", "default", horizon=20, steps=10,
                    source="point robot around a circular obstacle: path constraint, input bounds, terminal cost"),
    CollectionEntry("point-robot", "terminal", horizon=20, steps=10,
                    source="the point robot with terminal constraints (arrive within 0.1 m at ≤ 0.25 m/s)"),
    CollectionEntry("chain", "default", horizon=20, steps=10, sizes=("full",), skip={"embedded/newton-compiled": DENSE},
                    source="hanging chain of 4 masses, nx = 21 (Wirsching, Bock & Diehl 2006), wall and input bounds"),
    CollectionEntry("two-link", "unbounded", horizon=30, steps=20, source="two-link arm without limits, long horizon",
                    sizes=("full",), skip={"embedded/newton-compiled": DENSE}),
    # static NLPs
    CollectionEntry("toy", "default", source="thesis eq. (2.4), Table 2.1", thesis=True),
    CollectionEntry("hock-schittkowski", "hs006", source=HS.format(6)),
    CollectionEntry("hock-schittkowski", "hs007", source=HS.format(7)),
    CollectionEntry("hock-schittkowski", "hs027", source=HS.format(27), sizes=("full",)),
    CollectionEntry("hock-schittkowski", "hs028", source=HS.format(28), sizes=ALL),
    CollectionEntry("hock-schittkowski", "hs039", source=HS.format(39), sizes=("full",)),
    CollectionEntry("hock-schittkowski", "hs040", source=HS.format(40)),
    CollectionEntry("hock-schittkowski", "hs048", source=HS.format(48), sizes=("full",)),
    CollectionEntry("hock-schittkowski", "hs077", source=HS.format(77), sizes=("full",)),
    CollectionEntry("hock-schittkowski", "hs078", source=HS.format(78)),
    CollectionEntry("hock-schittkowski", "hs079", source=HS.format(79), sizes=("full",)),
])]
