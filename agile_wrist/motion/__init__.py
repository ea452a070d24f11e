"""Platform motions: the prescribed laws, the spline, the optimiser's exact plans, and the
trajectory tables (CSV in and out). Imports `config`, `model` and `errors`.
"""

from .laws import SampledMotion, cosine_law, refine_table, sample_motion, table_at
from .plans import GeodesicPath, PathPlan, PiecewiseQuadratic, dense_fractions
from .spline import cubic_spline
from .tables import (
    CSV_COLUMNS,
    MotionTable,
    csv_text,
    read_direction_csv,
    read_motion_csv,
    trajectory_csv,
    trajectory_rows,
)

__all__ = [
    "cubic_spline",
    "read_direction_csv",
    "CSV_COLUMNS",
    "GeodesicPath",
    "MotionTable",
    "PathPlan",
    "PiecewiseQuadratic",
    "SampledMotion",
    "cosine_law",
    "csv_text",
    "dense_fractions",
    "read_motion_csv",
    "refine_table",
    "sample_motion",
    "table_at",
    "trajectory_csv",
    "trajectory_rows",
]
