"""HorizonProblem / StaticProblem / formulation / solver: bad input gets a clear ValueError."""
import numpy as np
import pytest

import workbench as wb
from workbench import costs
from workbench_problems.furuta import build, make_model, nominal


def test_horizon_problem_bad_input():
    model = make_model()
    cost = lambda q, qr: costs.quadratic(qr - q, 1e-3)  # noqa: E731
    with pytest.raises(ValueError, match="dt: must be a finite number > 0"):
        wb.HorizonProblem(model, 6, 0.0, cost)
    with pytest.raises(ValueError, match="dt"):
        wb.HorizonProblem(model, 6, -1e-3, cost)
    with pytest.raises(ValueError, match="horizon: HL must be >= 3"):
        wb.HorizonProblem(model, 2, 1e-3, cost)
    with pytest.raises(ValueError, match="unknown variant"):
        wb.HorizonProblem(model, 6, 1e-3, cost, variant="superheavy")
    with pytest.raises(ValueError, match="does not depend on the decision variables"):
        wb.HorizonProblem(model, 6, 1e-3, lambda q, qr: costs.quadratic(qr, 1.0))
    with pytest.raises(ValueError, match="control_bounds"):
        wb.HorizonProblem(model, 6, 1e-3, cost, control_bounds=([0, 0, 0], [1, 1, 1]))
    with pytest.raises(ValueError, match="state_cost: must return a scalar"):
        wb.HorizonProblem(model, 6, 1e-3, lambda q, qr: qr - q)


def test_pack_validates_shapes_and_values():
    prob = build()
    ref = prob.reference_window(nominal, 0.0)
    x0 = prob.start_state()
    assert prob.pack(x0, ref).shape == (prob.n_parameters,)
    with pytest.raises(ValueError, match=r"q_ref: expected shape \(2, 6\)"):
        prob.pack(x0, ref[:, :5])
    with pytest.raises(ValueError, match="x0: expected 4 values"):
        prob.pack(x0[:3], ref)
    with pytest.raises(ValueError, match="x0: values must be finite"):
        prob.pack(np.array([np.nan, 0, 0, 0]), ref)
    with pytest.raises(ValueError, match="parameters: expected 13 values"):
        prob.pack(x0, ref, np.ones(3))
    with pytest.raises(ValueError, match="unknown parameter 'mass'"):
        prob.pack(x0, ref, {"mass": 1.0})


def test_formulation_and_solver_names_and_options_are_checked():
    prob = build()
    with pytest.raises(ValueError, match="unknown formulation 'shooting'"):
        wb.build_nlp(prob, "shooting")
    with pytest.raises(ValueError, match="unknown option"):
        wb.build_nlp(prob, "single-constraint", gamma=2)
    with pytest.raises(ValueError, match="beta"):
        wb.build_nlp(prob, "single-constraint", beta=3.0)
    nlp = wb.build_nlp(prob, "embedded")
    p = prob.pack(prob.start_state(), prob.reference_window(None, 0.0))
    with pytest.raises(ValueError, match="unknown solver 'newton'"):
        wb.solve(nlp, "newton", p=p)
    with pytest.raises(ValueError, match="unknown option"):
        wb.solve(nlp, "gradient-newton", p=p, step=3)
    with pytest.raises(ValueError, match="w0: expected 8 values"):
        wb.solve(nlp, "gradient-newton", p=p, w0=np.zeros(3))
    with pytest.raises(ValueError, match="p: this NLP has parameters"):
        wb.solve(nlp, "gradient-newton")
    with pytest.raises(ValueError, match="does not apply"):
        wb.solve(nlp, "reduced-gradient", p=p)


def test_static_problem_bad_input():
    with pytest.raises(ValueError, match="does not depend on the decision variables"):
        wb.StaticProblem("s", ["x"], lambda x, th: 1.0 + 0 * th.numel(), lambda x, th: [x[0]], x0=[0.0])
    with pytest.raises(ValueError, match="x0: expected 2 values"):
        wb.StaticProblem("s", ["x", "y"], lambda x, th: x[0] ** 2, lambda x, th: [x[1]], x0=[0.0])
    with pytest.raises(ValueError, match="embedded.*does not apply"):
        from workbench_problems.toy import build as toy
        wb.build_nlp(toy(), "embedded")
