"""The wrist model: frames, orientations, bodies, kinematics and virtual-power dynamics as
CasADi graphs, the `Model` that builds them once, compiled code, the `Trajectory` type.
Imports `config` and `errors` only.
"""

from ..config import LEG_NAMES
from .compiled import FLAGS as C_FLAGS
from .compiled import (
    NATIVE_FLAGS,
    WIDE_VECTORS,
    BufferedCall,
    CompiledFunction,
    CompilerUnavailable,
    build,
    generate_c,
    native_flags,
    with_compiler,
)
from .frames import leg_constants, platform_rotation
from .inertia import Body, RobotBodies, combine, robot_bodies
from .kernels import (
    C_PRELUDE,
    CKernel,
    arrays_c,
    c_ints,
    dense_sparsities_c,
    external_api,
    kernel_sources,
    sparsity_array,
)
from .kinematics import euler_rate_matrix, inverse_3x3_rows, leg_inverse_kinematics
from .limits import LimitSeries, LimitSet, SingularityMargin, TiltCone, limit_series
from .motors import MotorLaw, shaft_side
from .orientation import (
    angle_between,
    angle_difference,
    axis_angle_matrix,
    euler_from_matrix,
    euler_to_matrices,
    euler_to_matrix,
    matrix_to_euler,
    matrix_to_rotvec,
    orthonormal_complement,
    pointing_matrix,
    rotation_angle,
)
from .regressor import BODIES, body_from_vector, body_vector, parameters
from .regressor import NAMES as PARAMETER_NAMES
from .singularity import NEAR_SINGULAR, inverse_condition_numbers, near_singular_warning
from .trajectory import Trajectory, rms
from .wrist import Model, call_mapped, load, split_mapped

__all__ = [
    "BufferedCall",
    "C_PRELUDE",
    "CKernel",
    "arrays_c",
    "c_ints",
    "dense_sparsities_c",
    "external_api",
    "kernel_sources",
    "sparsity_array",
    "C_FLAGS",
    "build",
    "NATIVE_FLAGS",
    "WIDE_VECTORS",
    "native_flags",
    "leg_constants",
    "platform_rotation",
    "euler_rate_matrix",
    "inverse_3x3_rows",
    "leg_inverse_kinematics",
    "angle_between",
    "angle_difference",
    "axis_angle_matrix",
    "euler_from_matrix",
    "euler_to_matrices",
    "euler_to_matrix",
    "matrix_to_euler",
    "matrix_to_rotvec",
    "orthonormal_complement",
    "pointing_matrix",
    "rotation_angle",
    "LEG_NAMES",
    "NEAR_SINGULAR",
    "SingularityMargin",
    "TiltCone",
    "Body",
    "CompiledFunction",
    "CompilerUnavailable",
    "LimitSeries",
    "LimitSet",
    "BODIES",
    "Model",
    "PARAMETER_NAMES",
    "MotorLaw",
    "RobotBodies",
    "Trajectory",
    "body_from_vector",
    "body_vector",
    "call_mapped",
    "combine",
    "generate_c",
    "inverse_condition_numbers",
    "limit_series",
    "load",
    "near_singular_warning",
    "parameters",
    "rms",
    "shaft_side",
    "robot_bodies",
    "split_mapped",
    "with_compiler",
]
