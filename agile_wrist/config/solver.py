"""The `solver` section of `agile-wrist optimize`: transcription size, Ipopt, re-check."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from .schema import Section


class CompileMode(Enum):
    """Whether the model Functions the NLP calls are compiled to C with their derivatives."""

    AUTO = "auto"  # compile where a C compiler works, else the CasADi virtual machine
    ON = "true"  # compile, and fail without a compiler
    OFF = "false"  # always the CasADi virtual machine
    # as auto, and the derivatives Ipopt calls built at -O1 (model.compiled: about 8 s a robot
    # instead of 2 s; the free path's solves 1.5x faster)
    OPTIMIZED = "optimized"


BACKOFF_NLP = 2e-3
BACKOFF_EXACT = 1e-4


@dataclass(frozen=True)
class SolverConfig:
    nodes: int = 60
    max_iter: int = 1000
    tol: float = 1e-8
    check_factor: int = 8  # the dense re-check grid is this many times finer than the nodes
    refinements: int = 4
    verbose: bool = False
    backoff: float | None = None  # limits tightened by this fraction; None: auto
    compile: CompileMode = CompileMode.AUTO
    reachability_factor: int = 4  # geodesic minimum time: intervals per node

    def backoff_for(self, exact: bool) -> float:
        """The fraction the solve sees every limit tightened by: `backoff` where given; auto,
        BACKOFF_NLP for an Ipopt transcription (its motion strays between nodes by up to about
        a tenth of a percent of a limit) and BACKOFF_EXACT for the reachability solve
        (`exact`: every solve point holds its limit exactly, and the motion between them
        strays by a few millionths)."""
        if self.backoff is not None:
            return self.backoff
        return BACKOFF_EXACT if exact else BACKOFF_NLP


def read_solver(sec: Section | None) -> SolverConfig:
    d = SolverConfig()
    if sec is None:
        return d
    nodes = sec.integer(
        "nodes",
        d.nodes,
        minimum=4,
        maximum=2000,
        why="solve time grows about as nodes^1.1 (200 nodes: seconds; 2000: minutes)",
    )
    max_iter = sec.integer("max_iter", d.max_iter, minimum=1, maximum=100_000)
    tol = sec.number("tol", d.tol, minimum=0.0, strict_min=True)
    check_factor = sec.integer(
        "check_factor",
        d.check_factor,
        minimum=1,
        maximum=64,
        why="the re-check grid has nodes x check_factor rows",
    )
    refinements = sec.integer("refinements", d.refinements, minimum=0, maximum=50)
    backoff = sec.raw("backoff", "auto")
    if backoff != "auto":
        if not (isinstance(backoff, int | float) and not isinstance(backoff, bool)):
            raise sec.error("backoff", "auto or a number in [0, 0.1]", backoff)
        backoff = sec.number("backoff", minimum=0.0, maximum=0.1)
    else:
        backoff = None
    reachability_factor = sec.integer(
        "reachability_factor",
        d.reachability_factor,
        minimum=1,
        maximum=64,
        why="the geodesic minimum time solves on nodes x reachability_factor intervals",
    )
    compile_ = sec.raw("compile", d.compile.value)
    if compile_ not in ("auto", True, False, "optimized"):
        raise sec.error("compile", "auto, true, false or optimized", compile_)
    verbose = sec.raw("verbose", d.verbose)
    if not isinstance(verbose, bool):
        raise sec.error("verbose", "true or false", verbose)
    sec.finish()
    return SolverConfig(
        nodes,
        max_iter,
        tol,
        check_factor,
        refinements,
        verbose,
        backoff,
        CompileMode(str(compile_).lower()),
        reachability_factor,
    )
