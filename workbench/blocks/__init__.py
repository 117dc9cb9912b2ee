"""Closed-loop building blocks: plant, sensors, kinematics, filters, control (FPI, CTC, PID,
anti-windup), identification.

This package is the public namespace of the building blocks a problem file wires together
(``from workbench.blocks import Plant, KinematicBlock, RFPT``); the names below are stable.
They are looked up lazily, so importing one block does not import every other (the UKF's
FilterPy, the identification's pyswarms):

* plant and sensors: :class:`Plant`, :class:`LuGreFriction` with its tables ``TABLE_3_3``
  (Furuta, §3.3.1.1) and ``TABLE_3_8`` (van der Pol, §3.5), :class:`Sensor`,
  :class:`NoiseModel`, ``NOISE_KINDS``, ``SCALE_READINGS``;
* kinematics: :class:`SerialChain` (a serial chain from axes, shifts and joint types);
* filters: :class:`ThirdOrderLowPass` (3.32), ``FILTERS`` (filters by name), :class:`FilterLoop`,
  :func:`make_filter`;
* control: :class:`KinematicBlock` (PID (3.3) / PD (3.4)), :class:`ComputedTorque`,
  the deformations :class:`RFPT` (3.14), :class:`Dineva` (3.20), :class:`AbstractRotation`
  (Algorithm 1), :class:`ContinuousFPI` (4.4) and :func:`make_deformation` (by name),
  :class:`AntiWindup` (§3.5) with ``DEFORMED_STATES`` (its readings of step 3), :class:`AdaptiveTracker`, :class:`ReferenceTracking`,
  :class:`WarmupTracking`.
"""
from __future__ import annotations

import importlib
from typing import Any

#: public name -> the module that defines it
_PUBLIC = {
    **dict.fromkeys(("Plant", "LuGreFriction", "TABLE_3_3", "TABLE_3_8"), "workbench.blocks.plant"),
    **dict.fromkeys(("Sensor", "NoiseModel", "NOISE_KINDS", "SCALE_READINGS"), "workbench.blocks.sensors"),
    "SerialChain": "workbench.blocks.kinematics",
    **dict.fromkeys(("ThirdOrderLowPass", "FILTERS", "FilterLoop", "make_filter"), "workbench.blocks.filters"),
    **dict.fromkeys(("KinematicBlock", "ComputedTorque", "RFPT", "Dineva", "AbstractRotation", "ContinuousFPI",
                     "make_deformation", "AntiWindup", "DEFORMED_STATES", "AdaptiveTracker", "ReferenceTracking",
                     "WarmupTracking"),
                    "workbench.blocks.control"),
}

__all__ = sorted(_PUBLIC)


def __getattr__(name: str) -> Any:
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'workbench.blocks' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # looked up once
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC))
