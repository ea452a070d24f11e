"""agile-wrist: inverse dynamics, optimal reorientation and feasibility reports for spherical
parallel wrists (the Agile Wrist / Agile Eye family of 3-RRR robots), after S. Staicu's
recursive matrix method, as CasADi graphs.

    import agile_wrist
    model = agile_wrist.load("configs/staicu_example.yaml")
    tau = model.inverse_dynamics_function()          # (alpha, dalpha, ddalpha) -> tau
    config = agile_wrist.load_config("configs/reorient_example.yaml")
    result = agile_wrist.optimize(agile_wrist.Model(config.robot), config)

    result = agile_wrist.simulate(config)            # the closed loop on the plant as built

The subpackages follow the flow config -> model -> motion -> optimal -> simulation ->
tracker -> reports, with tools (forward kinematics, workspace maps, MuJoCo export) and the
sweep engine beside; above them the use cases (one module per command), the rendering room
and the command line. The public functions (simulate, track, report) are named apart from
the subpackages that hold them. See the README's Layout section.
"""

from __future__ import annotations

__version__ = "0.1.0"

from .config import Config, RobotConfig, load_config  # noqa: E402
from .errors import AgileWristError, ConfigError, MotionError  # noqa: E402
from .model import Model, Trajectory, load  # noqa: E402
from .optimal import OptimizationResult, SolveStatus, optimize  # noqa: E402
from .reports import ReportData, report  # noqa: E402
from .simulation import SimulationResult, SimulationStatus, simulate  # noqa: E402
from .sweeps import SweepResult  # noqa: E402
from .tools import ForwardKinematics, workspace_map  # noqa: E402
from .tracker import TrackResult, track  # noqa: E402
from .usecases import sweep_cases as sweep  # noqa: E402

__all__ = [
    "AgileWristError",
    "Config",
    "ConfigError",
    "ForwardKinematics",
    "Model",
    "MotionError",
    "OptimizationResult",
    "ReportData",
    "RobotConfig",
    "SimulationResult",
    "SimulationStatus",
    "SolveStatus",
    "SweepResult",
    "TrackResult",
    "Trajectory",
    "load",
    "load_config",
    "optimize",
    "report",
    "simulate",
    "sweep",
    "track",
    "workspace_map",
]
