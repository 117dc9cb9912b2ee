"""Chapter 4 of the thesis: noise filtering with FPI-based adaptive control, and the UKF.

* :mod:`.models` — §4.4: the modified van der Pol oscillator with quadratic drag (3.38), Table 4.1
  (two readings of the table); §4.5: the van der Pol oscillator (4.21), Table 4.3.
* :mod:`.methods` — the named methods (FPI-1, FPI-2, the UKFs, §4.4's pair), the typed case
  (:class:`NoiseCase`) and its wiring (:func:`build_loop`).
* :mod:`.tables` — §4.5's noise conditions, the thesis' Tables 4.4/4.5 and its three claims.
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
from workbench_problems.vdp_noise.methods import (DT, METHODS, T_END, TRANSIENT, UKF_METHODS, NoiseCase, NoiseMethod,
                                                  build_loop, nominal_sine)
from workbench_problems.vdp_noise.tables import CLAIMS, CONDITIONS, THESIS_TABLES, thesis_family, verdicts
from workbench_problems.vdp_noise.filters_vs_ukf import FILTERS_VS_UKF, MAIN_METHODS
from workbench_problems.vdp_noise.noise_affine import MOTIONS, NOISE_AFFINE, affine_verdicts

__all__ = ["DRAG_READINGS", "TABLE_4_1", "TABLE_4_1_APPROXIMATE", "TABLE_4_3", "TABLE_4_3_APPROXIMATE",
           "build_drag_model", "build_vdp_model", "drag_inverse_dynamics", "DT", "METHODS", "T_END", "TRANSIENT",
           "UKF_METHODS", "NoiseCase", "NoiseMethod", "build_loop", "nominal_sine", "CLAIMS", "CONDITIONS",
           "THESIS_TABLES", "thesis_family", "verdicts", "FILTERS_VS_UKF", "MAIN_METHODS", "MOTIONS", "NOISE_AFFINE",
           "affine_verdicts"]
