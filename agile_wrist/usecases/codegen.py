"""`agile-wrist codegen`: the robot's inverse dynamics as self-contained C."""

from __future__ import annotations

from dataclasses import dataclass

from ..config import Config
from ..model import Model, generate_c
from .base import CommandResult


@dataclass(frozen=True, kw_only=True)
class CodegenResult(CommandResult):
    files: dict[str, str]  # file name -> text
    instructions: int

    def metrics(self) -> dict[str, float | None]:
        return {"instructions": float(self.instructions)}


def run(config: Config, *, model: Model | None = None) -> CodegenResult:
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
