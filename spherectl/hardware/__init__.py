"""Real sensing and actuation: encoder, velocity estimation, transport delay, coil drive.

Each is a sampled python-control block (a :class:`~spherectl.blocks.KernelSystem`),
wired by :func:`spherectl.closed_loop` through its keywords::

    closed_loop(plant, ref, ctrl, sensor=..., estimator=..., delay=..., drive=...)

* :func:`sensor`: ``q -> q_meas`` (quantisation, counter-based white noise, latency);
* :func:`velocity_estimator`: ``q_meas -> qdot_est`` (``"difference"``, ``"levant"``, ``"kalman"``);
* :func:`transport_delay`: ``tau_cmd -> tau_delayed`` (whole samples);
* :func:`coil_drive`: ``(tau_cmd, q_meas, q, qdot) -> (tau, i, v, v_sat)`` (R-L coils,
  back-EMF from ``K(q)``, supply limit, current PI, current limit).

With a sensor and an estimator the controller's blocks read ``q_meas`` and
``qdot_est`` instead of the plant's ``q`` and ``qdot`` (the FIS then sees the
estimated ``edot``); the plant's outputs stay the true state.
:func:`realistic` returns the documented bundle of defaults.
"""
from .bundle import Hardware, realistic, measured_block
from .delay import DelayKernel, transport_delay
from .drive import DRIVE_DEFAULTS, CoilDriveKernel, coil_drive, current_loop_radius, pi_gains
from .estimators import (ESTIMATORS, DifferenceKernel, KalmanKernel, LevantKernel, kalman_gain,
                         velocity_estimator)
from .sensor import SensorKernel, quantize, resolution_from_bits, sensor

__all__ = ["sensor", "velocity_estimator", "transport_delay", "coil_drive", "realistic", "Hardware",
           "measured_block", "SensorKernel", "DifferenceKernel", "LevantKernel", "KalmanKernel", "DelayKernel",
           "CoilDriveKernel", "kalman_gain", "quantize", "resolution_from_bits", "pi_gains", "current_loop_radius",
           "DRIVE_DEFAULTS", "ESTIMATORS"]
