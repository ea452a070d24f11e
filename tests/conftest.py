"""Shared fixtures: the paper's robot, an asymmetric robot, seeded random poses, and the
helpers every test folder uses (as fixtures: a test names what it needs)."""

from __future__ import annotations

import copy
import math
import os
from pathlib import Path

import numpy as np
import pytest

from agile_wrist.config import LineDict, parse_config
from agile_wrist.model import Model

ROOT = Path(__file__).resolve().parent.parent

ASYMMETRIC = {
    "robot": {
        "radius": 0.09,
        "theta_deg": 25.0,
        "delta_deg": 20.0,
        "beta_deg": 80.0,
        "gamma_deg": 100.0,
        "leg_azimuths_deg": [5.0, 118.0, -125.0],
        "gravity": [1.2, -0.8, -9.7],
        "proximal": {"mass": 0.2},
        "distal": {
            "mass": 0.11,
            "com": [0.02, -0.01, 0.05],
            "inertia": [[3e-4, 1e-5, -2e-5], [1e-5, 2.5e-4, 3e-5], [-2e-5, 3e-5, 1e-4]],
        },
        "platform": {"mass": 0.5},
        "payload": {
            "mass": 0.3,
            "com": [0.01, 0.02, 0.04],
            "inertia": [[2e-4, 0, 1e-5], [0, 3e-4, 0], [1e-5, 0, 1.5e-4]],
        },
        "legs": {
            "B": {
                "proximal": {
                    "mass": 0.17,
                    "com": [-0.03, 0.005, 0.06],
                    "inertia": [[1e-4, 0, 2e-5], [0, 1.2e-4, 0], [2e-5, 0, 5e-5]],
                }
            },
            "C": {"distal": {"mass": 0.09}},
        },
    }
}


def _robot_from(data: dict):
    return parse_config(data).robot


@pytest.fixture(scope="session", autouse=True)
def _compile_cache(tmp_path_factory):
    """Compiled libraries go to a folder of this test session, not the user's cache."""
    old = os.environ.get("AGILE_WRIST_CACHE")
    os.environ["AGILE_WRIST_CACHE"] = str(tmp_path_factory.mktemp("compile-cache"))
    yield
    if old is None:
        os.environ.pop("AGILE_WRIST_CACHE", None)
    else:
        os.environ["AGILE_WRIST_CACHE"] = old


@pytest.fixture(scope="session")
def paper_robot():
    return _robot_from({"robot": LineDict()})


@pytest.fixture(scope="session")
def paper_model(paper_robot):
    return Model(paper_robot)


@pytest.fixture(scope="session")
def asym_robot():
    return _robot_from(ASYMMETRIC)


@pytest.fixture(scope="session")
def asym_model(asym_robot):
    return Model(asym_robot)


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


def _cone_poses(rng, n, *, tilt_deg=30.0, roll_deg=30.0):
    """n Euler-angle triples whose platform z axis is within tilt_deg of the base z axis.

    With a = rz(a3) ry(a2) rx(a1), the platform z axis makes angle acos(cos a1 cos a2) with z.
    """
    out = []
    limit = math.radians(tilt_deg)
    while len(out) < n:
        a1, a2 = rng.uniform(-limit, limit, 2)
        if math.acos(math.cos(a1) * math.cos(a2)) <= limit:
            out.append([a1, a2, rng.uniform(-1, 1) * math.radians(roll_deg)])
    return np.array(out)


def _well_conditioned(model, alphas, min_conditioning=0.1):
    """The poses among `alphas` where the wrist Jacobian's inverse condition number and every
    leg's |z1 . (z2 x z3)| are at least `min_conditioning` (away from singularities)."""
    f = model.evaluation_function()
    keep = []
    for al in alphas:
        out = f.call({"alpha": al, "dalpha": np.zeros(3), "ddalpha": np.zeros(3)})
        sv = np.linalg.svd(np.asarray(out["jacobian"]), compute_uv=False)
        if (
            np.asarray(out["reach"]).min() > 0
            and np.abs(np.asarray(out["leg_det"])).min() >= min_conditioning
            and sv[2] / sv[0] >= min_conditioning
        ):
            keep.append(al)
    return np.array(keep)


def _assert_close(got, ref, rtol, what=""):
    """|got - ref| <= rtol * max(1, max|ref|): relative to the size of the quantity."""
    got, ref = np.asarray(got, float).ravel(), np.asarray(ref, float).ravel()
    scale = max(1.0, float(np.abs(ref).max()))
    err = float(np.abs(got - ref).max())
    assert err <= rtol * scale, f"{what}: error {err:.3g} > {rtol:g} * {scale:.3g}"


@pytest.fixture
def asymmetric_data():
    """The asymmetric robot's config mapping (a fresh copy: tests may change it)."""
    return copy.deepcopy(ASYMMETRIC)


@pytest.fixture(scope="session")
def robot_from():
    """robot_from(mapping) -> the RobotConfig of a config mapping."""
    return _robot_from


@pytest.fixture(scope="session")
def cone_poses():
    """cone_poses(rng, n, tilt_deg=30, roll_deg=30) -> (n, 3) Euler angles inside a cone."""
    return _cone_poses


@pytest.fixture(scope="session")
def well_conditioned():
    """well_conditioned(model, alphas, min_conditioning=0.1) -> the poses away from
    singularities."""
    return _well_conditioned


@pytest.fixture(scope="session")
def assert_close():
    """assert_close(got, ref, rtol, what): |got - ref| <= rtol * max(1, max |ref|)."""
    return _assert_close
