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


@dataclass(frozen=True)
class SolverConfig:
    nodes: int = 60
    max_iter: int = 1000
    tol: float = 1e-8
    check_factor: int = 8  # the dense re-check grid is this many times finer than the nodes
    refinements: int = 4
    verbose: bool = False
    backoff: float = 2e-3  # limits tightened by this fraction in the NLP
    compile: CompileMode = CompileMode.AUTO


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
    backoff = sec.number("backoff", d.backoff, minimum=0.0, maximum=0.1)
    compile_ = sec.raw("compile", d.compile.value)
    if compile_ not in ("auto", True, False):
        raise sec.error("compile", "auto, true or false", compile_)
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
    )
