"""Control blocks of the FPI-based adaptive controller (Fig. 3.1), each with reset() and step():

- :mod:`.kinematic`  — PID (3.3) / PD (3.4) desired acceleration from Λ
- :mod:`.fpi`        — deformations: RFPT (3.14), Dineva (3.20), abstract rotation (Alg. 1),
                       continuous FPI (4.2/4.4), and none (plain CTC)
- :mod:`.ctc`        — computed torque with the approximate model (parameters swappable)
- :mod:`.saturation` — the anti-windup scheme of §3.5
- :mod:`.tracker`    — the whole tracker, and a controller that tracks a known q^N(t)
- :mod:`.warmup`     — the same with adaptation switched on at t = warmup (chapter 4)
"""
from workbench.blocks.control.ctc import ComputedTorque
from workbench.blocks.control.fpi import (SIGMOIDS, AbstractRotation, ContinuousFPI, Deformation, Dineva, NoDeformation, RFPT,
                  iterate_static, make_deformation)
from workbench.blocks.control.kinematic import KinematicBlock, KinematicOutput
from workbench.blocks.control.saturation import DEFORMED_STATES, AntiWindup
from workbench.blocks.control.tracker import AdaptiveTracker, ReferenceTracking, TrackerOutput, finite_difference_reference
from workbench.blocks.control.warmup import WarmupTracking

__all__ = ["ComputedTorque", "SIGMOIDS", "AbstractRotation", "ContinuousFPI", "Deformation", "Dineva",
           "NoDeformation", "RFPT", "iterate_static", "make_deformation", "KinematicBlock", "KinematicOutput",
           "AntiWindup", "DEFORMED_STATES", "AdaptiveTracker", "ReferenceTracking", "TrackerOutput", "finite_difference_reference",
           "WarmupTracking"]
