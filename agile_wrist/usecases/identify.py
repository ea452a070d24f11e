"""`agile-wrist identify`: the robot's bodies and motor friction from its own logs, the
identified config written for every other command to run on."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

from ..config import LEG_NAMES, Config, IdentifySettings, load_yaml
from ..identification import (
    Identification,
    body_mapping,
    identified_bodies,
    identified_config,
    identify,
)
from ..model import BODIES, PARAMETER_NAMES, body_from_vector
from .base import CommandResult

N_BODY = 9


@dataclass(frozen=True, kw_only=True)
class IdentifyResult(CommandResult):
    json_name = "identification.json"

    identification: Identification
    config_text: str  # identified.yaml
    logs: tuple[str, ...]
    settings: dict

    def metrics(self) -> dict[str, float | None]:
        r = self.identification
        out = {"condition_number": r.condition_number, "samples": float(r.samples)}
        for i, leg in enumerate(LEG_NAMES):
            out[f"residual_rms_{leg}"] = r.residual_rms[i]
            v = r.validation.get("motors", {}).get(leg)
            if v is not None:
                out[f"validation_error_{leg}"] = v["error_rms_relative"]
        return out

    def to_json(self) -> dict:
        r = self.identification
        beta_est, beta_prior = r.beta(r.estimate), r.beta(r.prior)
        base = [
            {
                "name": name,
                "least_squares": float(r.beta_ls[i]),
                "std": float(r.beta_std[i]),
                "estimate": float(beta_est[i]),
                "prior": float(beta_prior[i]),
            }
            for i, name in enumerate(r.base.names)
        ]
        bodies = {}
        estimated = identified_bodies(r)
        for i, name in enumerate(BODIES):
            prior = body_from_vector(r.prior[N_BODY * i : N_BODY * (i + 1)], r.prior_masses[i])
            bodies[name] = {**body_mapping(estimated[name]), "prior": body_mapping(prior)}
        motors = {}
        est = r.estimate[N_BODY * len(BODIES) :].reshape(3, 3)
        pri = r.prior[N_BODY * len(BODIES) :].reshape(3, 3)
        for i, leg in enumerate(LEG_NAMES):
            motors[leg] = {
                "armature": float(est[i, 0]),
                "damping": float(est[i, 1]),
                "coulomb": float(est[i, 2]),
                "prior": {
                    "armature": float(pri[i, 0]),
                    "damping": float(pri[i, 1]),
                    "coulomb": float(pri[i, 2]),
                },
            }
        validation = {k: v for k, v in r.validation.items() if k in ("source", "samples", "motors")}
        return {
            "status": "identified",
            "message": self.message,
            "logs": list(self.logs),
            "samples": r.samples,
            "settings": self.settings,
            # the low-pass each log went through (cutoff_hz auto: by its own noise)
            "filter_hz": {d.source: d.cutoff_hz for d, _ in r.fits},
            "base_parameters": base,
            "regressor_condition_number": r.condition_number,
            "residual_rms": {leg: float(r.residual_rms[i]) for i, leg in enumerate(LEG_NAMES)},
            "drive_rms": {leg: float(r.drive_rms[i]) for i, leg in enumerate(LEG_NAMES)},
            "validation": validation or None,
            "bodies": bodies,
            "motors": motors,
            "not_identified": {
                "vanish": list(r.base.vanished),
                "kept_at_prior": "every combination of the parameters that is not a base "
                "parameter: the logs cannot tell it, so the estimate keeps the config's value "
                "there; the masses too, moved only as far as physical consistency needed",
            },
            "estimate": r.solver_status,
            "parameters": {
                name: {"estimate": float(r.estimate[i]), "prior": float(r.prior[i])}
                for i, name in enumerate(PARAMETER_NAMES)
            },
            "config": self.source,
        }


def run(config: Config, *, logs, validate=None) -> IdentifyResult:
    """Identify from `logs` (paths), check on `validate` (a held-out log path)."""
    result = identify(config, [Path(p) for p in logs], None if validate is None else Path(validate))
    data = load_yaml(config.source) if config.source is not None else {}
    text = yaml.safe_dump(identified_config(data, config, result), sort_keys=False)
    s = config.identify or IdentifySettings()
    val = result.validation.get("motors")
    worst = max(v["error_rms_relative"] for v in val.values()) if val else None
    message = (
        f"{result.base.count} base parameters from {result.samples} samples; condition "
        f"number {result.condition_number:.3g}"
        + (f"; held-out drive error at most {100 * worst:.3g} % RMS" if worst is not None else "")
    )
    return IdentifyResult(
        source=str(config.source),
        message=message,
        identification=result,
        config_text=text,
        logs=tuple(str(p) for p in logs),
        settings={
            "bodies": list(s.bodies),
            "motor_terms": list(s.motor_terms),
            "cutoff_hz": s.cutoff_hz,
            "prior_weight": s.prior_weight,
        },
    )
