"""`agile-wrist codegen`: the robot's inverse dynamics as self-contained C, or with
`--tracker` the tracker's whole re-plan (optimal.realtime) with a driver that times it."""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources

import numpy as np

from ..config import Config, Objective
from ..errors import ConfigError, MotionError
from ..model import C_FLAGS, NATIVE_FLAGS, WIDE_VECTORS, Model, euler_from_matrix, generate_c
from ..optimal import (
    ARENA_FLAGS,
    ARENA_LINK,
    qp_build_flags,
    replan_c,
    resolve_targets,
    wraps_malloc,
)
from ..tracker import Planner
from .base import CommandResult

REPLAN = "tracking_replan"


@dataclass(frozen=True, kw_only=True)
class CodegenResult(CommandResult):
    files: dict[str, str]  # file name -> text
    instructions: int

    def metrics(self) -> dict[str, float | None]:
        return {"instructions": float(self.instructions)}


def run(config: Config, *, model: Model | None = None, tracker: bool = False) -> CodegenResult:
    if tracker:
        return _tracker(config, model or Model(config.robot))
    f = (model or Model(config.robot)).inverse_dynamics_function()
    code, header = generate_c([f], "inverse_dynamics")
    return CodegenResult(
        source=str(config.source),
        files={"inverse_dynamics.c": code, "inverse_dynamics.h": header},
        instructions=f.n_instructions(),
        message=f"inverse dynamics of {config.source} as C: {f.n_instructions()} instructions; "
        "build with `cc -O3 -fPIC -shared inverse_dynamics.c -o libinverse_dynamics.so -lm`, "
        "load with casadi.external('inverse_dynamics', path) or call "
        "inverse_dynamics_batch() from C",
    )


@dataclass(frozen=True)
class ReplanInputs:
    """One re-plan's inputs (the driver's recorded call) and the plan the Python tracker
    computes from them."""

    guess: np.ndarray
    p: np.ndarray
    limit: int
    lam0: np.ndarray
    plan: np.ndarray


def first_replan_inputs(config: Config, planner: Planner) -> ReplanInputs:
    """The inputs of a tracking run's first re-plan, as `track` computes them with latency
    interval on the nominal plant: the start-up plan solved to convergence (Ipopt), then the
    re-plan for t = h from the state that plan reaches there, warm-started from it shifted
    (its DAQP from the start-up solve's active limits); and the plan the compiled re-plan
    returns."""
    task, tr = config.task, config.tracking
    h = tr.interval
    alpha0 = euler_from_matrix(resolve_targets(task)[0].orientation)
    start = planner.start_up(np.concatenate([alpha0, np.zeros(3)]))
    if not start.success:
        raise MotionError(
            "the start-up plan of the tracker has no solution: the target cannot be followed "
            "from the start pose within the limits"
        )
    _, a1, v1, _ = start.plan.at_times([h])
    guess, p = planner.replan_inputs(0.0, np.concatenate([a1[0], v1[0]]), h, start.plan)
    lam0 = planner.warm_multipliers(h)  # the start-up solve's active limits
    plan = np.asarray(planner.nlp.replan(guess, p, float(tr.max_iterations), lam0)[0], float)
    plan = plan.ravel()
    return ReplanInputs(guess, p, tr.max_iterations, lam0, plan)


def _tracker(config: Config, model: Model) -> CodegenResult:
    task, tr = config.task, config.tracking
    if task is None or task.objective is not Objective.MIN_TRACKING:
        raise ConfigError(
            "task.objective",
            "min_tracking (codegen --tracker writes the re-plan of agile-wrist track)",
            None if task is None else task.objective.value,
        )
    planner = Planner(config, model)
    nlp = planner.nlp
    f = nlp.replan_graph
    code, header = replan_c(f)
    inputs = first_replan_inputs(config, planner)
    flags, link = qp_build_flags("daqp")
    include = next(x[2:] for x in flags if x.startswith("-I"))
    files = {
        f"{REPLAN}.c": code,
        f"{REPLAN}.h": header,
        "tracking_inputs.h": _inputs_header(f, tr, inputs),
        "tracker_driver.c": resources.files(__package__).joinpath("tracker_driver.c").read_text(),
        "Makefile": _makefile(include, link[0], wraps_malloc()),
        "expected_plan.txt": "".join(f"{x:.17g}\n" for x in inputs.plan),
    }
    return CodegenResult(
        source=str(config.source),
        files=files,
        instructions=f.n_instructions(),
        message=f"the tracker's re-plan of {config.source} as C (horizon {tr.horizon}, nodes "
        f"{tr.spacing:g} s apart, re-planned every {tr.interval:g} s, at most "
        f"{tr.max_iterations} iterations, {nlp.n_qp_constraints} limits per QP, DAQP linked "
        "statically); `make` builds tracker_driver, "
        "`./tracker_driver` times the recorded re-plan, `./tracker_driver --plan` prints its "
        "plan (expected_plan.txt is the Python tracker's)",
    )


def _array(name: str, values: np.ndarray) -> str:
    body = ",\n  ".join(
        ", ".join(f"{x:.17g}" for x in values[i : i + 4]) for i in range(0, values.size, 4)
    )
    return f"static const casadi_real {name}[{values.size}] = {{\n  {body}\n}};\n"


def _inputs_header(f, tr, inputs: ReplanInputs) -> str:
    return (
        "/* agile-wrist: the work sizes of tracking_replan() and one recorded call of it (the\n"
        " * first re-plan of a tracking run of the config's task), for tracker_driver.c. */\n"
        "#ifndef TRACKING_INPUTS_H\n#define TRACKING_INPUTS_H\n"
        f"#define TRACKING_SZ_ARG {f.sz_arg()}\n#define TRACKING_SZ_RES {f.sz_res()}\n"
        f"#define TRACKING_SZ_IW {f.sz_iw()}\n#define TRACKING_SZ_W {f.sz_w()}\n"
        f"#define TRACKING_NU {inputs.guess.size}\n#define TRACKING_HORIZON {tr.horizon}\n"
        f"#define TRACKING_MAX_ITERATIONS {inputs.limit}\n"
        f"#define TRACKING_NQ {inputs.lam0.size}\n"
        + _array("TRACKING_GUESS", inputs.guess)
        + _array("TRACKING_P", inputs.p)
        + _array("TRACKING_LAM0", inputs.lam0)
        + "#endif\n"
    )


# what the Python tracker's re-plan is built with, where the compiler takes it (optimal.realtime)
TRACKER_CFLAGS = " ".join((C_FLAGS[0], *NATIVE_FLAGS, *WIDE_VECTORS))


def _makefile(include: str, static: str, arena: bool) -> str:
    flags = " ".join((*ARENA_FLAGS, *ARENA_LINK)) if arena else ""
    return (
        "# agile-wrist: the re-plan and its driver. CASADI_INCLUDE and DAQP_LIB point into the\n"
        "# casadi Python package that generated this code (its DAQP headers and static library).\n"
        f"# The Python tracker builds with CFLAGS='{TRACKER_CFLAGS}' (for\n"
        "# the CPU it runs on, the same numbers; the last flag on x86); the default below builds\n"
        "# for any CPU of the target.\n"
        "# ARENA: DAQP's workspace from a preallocated arena instead of malloc in each QP (the\n"
        "# linker's --wrap, GNU ld or lld); empty, DAQP allocates in each QP.\n"
        f"CASADI_INCLUDE ?= {include}\nDAQP_LIB ?= {static}\nCC ?= cc\nCFLAGS ?= -O3\n"
        f"ARENA ?= {flags}\n\n"
        "tracker_driver: tracker_driver.c tracking_replan.c tracking_replan.h tracking_inputs.h\n"
        "\t$(CC) $(CFLAGS) $(ARENA) -I$(CASADI_INCLUDE) -I. tracker_driver.c tracking_replan.c "
        "$(DAQP_LIB) -lm -o $@\n"
    )
