"""Chapter 4 of the thesis: noise filtering with FPI-based adaptive control, and the UKF.

* :mod:`.models` — §4.4: the modified van der Pol oscillator with quadratic drag (3.38), Table 4.1
  (two readings of the table); §4.5: the van der Pol oscillator (4.21), Table 4.3.
* :mod:`.controllers` — the named controllers (FPI-1, FPI-2, the UKFs, §4.4's pair; a case's
  "method"), the typed case (:class:`NoiseCase`) and its wiring (:func:`build_loop`).
* :mod:`.tables` — §4.5's noise conditions, the thesis' Tables 4.4/4.5 and its three claims (data).
* :mod:`.filters_vs_ukf` — ``vdp-filters-vs-ukf`` (§4.5): the study and the one-run experiment.
* :mod:`.noise_affine` — ``vdp-noise-affine`` (§4.2–4.4): the study and the experiment.

The blocks are the workbench's public ones (:mod:`workbench.blocks`): filters by name
(``FILTERS``), deformations (``make_deformation``), the warm-up tracker (``WarmupTracking``). The
runs, their metrics and figures are the framework's (:class:`workbench.TrackingStudy`,
:class:`workbench.TrackingCaseExperiment`, :class:`workbench.StudyExperiment`), the judges of the
claims :mod:`workbench.verdicts`.
"""
from workbench_problems.vdp_noise.models import (DRAG_READINGS, TABLE_4_1, TABLE_4_1_APPROXIMATE, TABLE_4_3,
                                                 TABLE_4_3_APPROXIMATE, build_drag_model, build_vdp_model,
                                                 drag_inverse_dynamics)
from workbench_problems.vdp_noise.controllers import (CONTROLLERS, DT, T_END, TRANSIENT, UKF_CONTROLLERS, NoiseCase,
                                                      NoiseController, build_loop, nominal_sine)
from workbench_problems.vdp_noise.tables import CLAIM_TEXTS, CLAIMS, CONDITIONS, THESIS_TABLES, thesis_family
from workbench_problems.vdp_noise.filters_vs_ukf import FILTERS_VS_UKF, MAIN_CONTROLLERS
from workbench_problems.vdp_noise.noise_affine import AFFINE_CLAIMS, MOTIONS, NOISE_AFFINE

__all__ = ["DRAG_READINGS", "TABLE_4_1", "TABLE_4_1_APPROXIMATE", "TABLE_4_3", "TABLE_4_3_APPROXIMATE",
           "build_drag_model", "build_vdp_model", "drag_inverse_dynamics", "DT", "CONTROLLERS", "T_END", "TRANSIENT",
           "UKF_CONTROLLERS", "NoiseCase", "NoiseController", "build_loop", "nominal_sine", "CLAIM_TEXTS", "CLAIMS",
           "CONDITIONS", "THESIS_TABLES", "thesis_family", "FILTERS_VS_UKF", "MAIN_CONTROLLERS", "MOTIONS",
           "NOISE_AFFINE", "AFFINE_CLAIMS"]
