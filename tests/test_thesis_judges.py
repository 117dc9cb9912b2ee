"""The judges of the thesis' claims on synthetic numbers, on both sides of every threshold."""
import pytest

from workbench.experiments.thesis import judges as J
from workbench.experiments.thesis.claims import CLAIMS, RUNS

H, F, D, N = J.HOLDS, J.FAILS, J.DEPENDS, J.NOT_TESTABLE


def test_claim_outcome_combines_the_readings_of_one_claim():
    assert J.claim_outcome({"a": H, "b": H}) == H
    assert J.claim_outcome({"a": F, "b": F}) == F
    assert J.claim_outcome({"a": H, "b": F}) == D
    assert J.claim_outcome({"a": H, "b": N}) == H           # a reading that cannot show it does not vote
    assert J.claim_outcome({"a": N, "b": N}) == N
    assert J.claim_outcome([F, J.MISSING]) == F            # nor does one whose runs are missing


def test_all_of_joins_the_conditions_of_one_reading():
    v = J.Verdict
    both = J.all_of([v(H, "x"), v(H, "y")])
    assert isinstance(both, v) and both.outcome == H and both.reason == "x; y"
    assert J.all_of([v(H, "x"), v(F, "y")]).outcome == F
    assert J.all_of([v(F, "x"), v.not_testable("y")]).outcome == N   # not testable stays not testable
    assert J.all_of([v(F, "x"), v.missing("y")]).outcome == J.MISSING
    with pytest.raises(ValueError):
        J.all_of([])


def test_within_below_above_and_ratio():
    assert J.within([130, 150], 120, 160, "f").outcome == H and J.within([130, 161], 120, 160, "f").outcome == F
    assert J.within([], 0, 1, "f").outcome == F
    assert J.below(0.99, 1.0, "r").outcome == H and J.below(1.0, 1.0, "r").outcome == F
    assert J.below(1.0, 1.0, "r", strict=False).outcome == H and J.below(float("nan"), 1.0, "r").outcome == F
    assert J.above(1.06, 1.05, "r").outcome == H and J.above(1.05, 1.05, "r").outcome == F
    assert J.ratio_at_least(2.0, 1.0, 2.0, "t").outcome == H and J.ratio_at_least(1.9, 1.0, 2.0, "t").outcome == F
    assert J.ratio_at_least(1.0, 0.0, 2.0, "t").outcome == F


def test_fractions_and_comparable():
    assert J.each_at_most_fraction([1e-3, 2e-3], [1e-2, 3e-2], 0.1, "rms").outcome == H
    assert J.each_at_most_fraction([1e-3, 4e-3], [1e-2, 3e-2], 0.1, "rms").outcome == F
    assert J.each_at_most_fraction([0.0, 0.0], [0.0, 0.0], 0.1, "rms").outcome == N    # nothing to compare
    with pytest.raises(ValueError):
        J.each_at_most_fraction([1.0], [1.0, 2.0], 0.1, "rms")
    assert J.comparable([1.19, 0.81], [1.0, 1.0], 0.2, "rms").outcome == H
    assert J.comparable([1.21, 1.0], [1.0, 1.0], 0.2, "rms").outcome == F


def test_jump_at_lower_limit():
    events = [{"step": 157, "joint": 2, "limit": "lower"}, {"step": 650, "joint": 2, "limit": "upper"}]
    assert J.jump_at_lower_limit(events, [{"step": 160, "joint": 3}], window=3).outcome == H
    assert J.jump_at_lower_limit(events, [{"step": 161, "joint": 3}], window=3).outcome == F     # one step too late
    assert J.jump_at_lower_limit(events, [{"step": 156, "joint": 2}], window=3).outcome == F     # before the event
    assert J.jump_at_lower_limit(events, [{"step": 651, "joint": 2}], window=3).outcome == F     # at the upper limit only
    assert J.jump_at_lower_limit(events[1:], [{"step": 651, "joint": 2}]).outcome == N          # no lower limit reached


def test_windup_and_the_scheme_bounds():
    assert J.windup(0.26, 0.05, 1001.0, 1e3).outcome == H
    assert J.windup(0.24, 0.05, 2000.0, 1e3).outcome == F          # the integral stays below 5 × its clamp
    assert J.windup(0.60, 0.05, 999.0, 1e3).outcome == F           # the deformation stays inside q̈_max
    assert J.bounded_by_limits(0.05, 0.05, 999.0, 1e3, 299.0, 300.0).outcome == H
    assert J.bounded_by_limits(0.05, 0.05, 1001.0, 1e3, 299.0, 300.0).outcome == F
    assert J.bounded_by_limits(0.0501, 0.05, 10.0, 1e3, 1.0, 300.0).outcome == F
    assert J.bounded_by_limits(0.01, 0.05, 10.0, 1e3, 300.1, 300.0).outcome == F


def test_distortion_by_threshold_per_joint():
    scale = [0.1, 0.1]
    assert J.distortion_by_threshold([1e-5, 1e-5], [2e-3, 1e-3], [1e-3, 4e-4], scale).outcome == H
    assert J.distortion_by_threshold([1e-5, 1e-5], [2e-3, 1e-3], [1e-3, 6e-4], scale).outcome == F   # joint 2 not far less
    assert J.distortion_by_threshold([1e-5, 1e-5], [2e-3, 9e-4], [1e-4, 1e-4], scale).outcome == F   # joint 2 not considerable
    assert J.distortion_by_threshold([3e-3, 1e-5], [2e-3, 2e-3], [1e-4, 1e-4], scale).outcome == F   # no worse than unpenalised
    with pytest.raises(ValueError):
        J.distortion_by_threshold([1.0], [1.0, 2.0], [1.0], [1.0])


def test_better_everywhere_has_a_margin_and_knows_missing_runs():
    assert J.better_everywhere({"mae": 1.0, "mse": 1.0}, {"b": {"mae": 1.06, "mse": 2.0}}).outcome == H
    assert J.better_everywhere({"mae": 1.0, "mse": 1.0}, {"b": {"mae": 1.04, "mse": 2.0}}).outcome == F   # a tie
    assert J.better_everywhere({"mae": None}, {"b": {"mae": 1.0}}).outcome == N
    assert J.better_everywhere({"mae": 1.0}, {}).outcome == N


def test_deformation_little_and_ordering():
    assert J.deformation_little([0.2, 0.3, 0.9], [0.8, 0.8, 0.8]).outcome == H     # median ratio 0.375
    assert J.deformation_little([0.2, 0.5, 0.9], [0.8, 0.8, 0.8]).outcome == F     # median ratio 0.625
    assert J.deformation_little([0.2, float("nan")], [0.8, 0.8]).outcome == N
    assert J.ordering(1.0, 2.0, "x").outcome == H and J.ordering(2.0, 2.0, "x").outcome == F
    assert J.ordering(None, 2.0, "x").outcome == N


def test_every_reading_quotes_its_passage_and_names_declared_runs():
    assert len({(c.experiment, c.claim) for c in CLAIMS}) == len(CLAIMS)
    for c in CLAIMS:
        names = [r.name for r in c.readings]
        assert len(set(names)) == len(names), c.claim
        for r in c.readings:
            assert "“" in r.passage and "§" in r.passage, (c.claim, r.name)   # a quotation with its section
            assert r.criterion and set(r.runs) <= set(RUNS), (c.claim, r.name)
