"""Identification of the robot as built from its own logs (motor angles and drive torques):
`log` (the log format), `signals` (zero-phase filtering, differentiation), `base` (base
parameters), `estimate` (least squares and the physically consistent estimate), `pipeline`
(the pipeline, `identify`). Imports `config`, `model`, `tools` (forward kinematics) and
`errors`.
"""

from .base import BaseParameters, base_parameters, pivoted_qr
from .estimate import least_squares
from .excitation import design_excitation, fourier_basis, motion_of
from .log import MotorLog, read_log
from .pipeline import Identification, Samples, identify, motion_from_log, structural_base
from .signals import LowPass, derivatives, held_at_samples
from .written import body_mapping, identified_bodies, identified_config, identified_motors

__all__ = [
    "BaseParameters",
    "Identification",
    "LowPass",
    "MotorLog",
    "Samples",
    "base_parameters",
    "body_mapping",
    "derivatives",
    "design_excitation",
    "fourier_basis",
    "held_at_samples",
    "identified_bodies",
    "identified_config",
    "identified_motors",
    "identify",
    "least_squares",
    "motion_of",
    "motion_from_log",
    "pivoted_qr",
    "read_log",
    "structural_base",
]
