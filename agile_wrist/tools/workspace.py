"""Workspace and singularity maps over a tilt cone of the camera axis and a roll range.

For every orientation (camera axis at `tilt` from base z towards `azimuth`, rolled by `roll`
from the shortest rotation out of the home pose):

- reach of every leg, the inverse condition number of the wrist Jacobian K (w10 = K omega),
  the serial measure min_X |z1 . (z2 x z3)| and its leg, and the parallel measure
  |det| of K's rows normalised (0 where the platform gains a motion the motors do not see);
  a point is `serial` or `parallel` where that measure is below `singular_below`;
- the static motor torques against gravity;
- with torque limits, the largest angular acceleration the motors allow from rest in every
  direction: at rest tau = A eps + g, and for each unit direction n the largest s with
  |s (A n)_i + g_i| <= limit_i; the map shows the smallest over 500 directions.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

import numpy as np

from ..model import (
    call_mapped,
    euler_from_matrix,
    euler_rate_matrix,
    inverse_condition_numbers,
    pointing_matrix,
    split_mapped,
)

SINGULAR_BELOW = 1e-3


class PointKind(Enum):
    """What an orientation of the map is (the `kind` column of workspace.csv)."""

    UNREACHABLE = "unreachable"
    SERIAL = "serial"  # a leg folded or stretched flat
    PARALLEL = "parallel"  # the platform gains a motion the motors do not see
    REGULAR = "regular"


class MapQuantity(Enum):
    """The quantities drawn as polar maps, each with its file name and colour-bar label."""

    CONDITIONING = "conditioning"
    SERIAL = "serial"
    STATIC_TORQUE = "static_torque"
    MAX_ACCELERATION = "max_acceleration"

    @property
    def label(self) -> str:
        return {
            "conditioning": "inverse condition number of K",
            "serial": "min over legs of |z1 . (z2 x z3)|",
            "static_torque": "largest motor torque at rest [N m]",
            "max_acceleration": "acceleration in every direction [rad/s^2]",
        }[self.value]

    @property
    def title(self) -> str:
        return {
            "conditioning": "Conditioning (x: serial, +: parallel singularity)",
            "serial": "Serial measure (0: a leg folded or stretched flat)",
            "static_torque": "Torque to hold the pose against gravity",
            "max_acceleration": "Acceleration from rest",
        }[self.value]


@dataclass(frozen=True)
class WorkspaceMap:
    roll: np.ndarray  # (R,) [rad]
    tilt: np.ndarray  # (T,)
    azimuth: np.ndarray  # (Z,)
    alpha: np.ndarray  # (R, T, Z, 3)
    reachable: np.ndarray  # (R, T, Z) bool
    conditioning: np.ndarray
    serial: np.ndarray
    serial_leg: np.ndarray  # int 0..2
    parallel: np.ndarray
    static_torque: np.ndarray  # (R, T, Z, 3) [N m]
    max_acceleration: np.ndarray | None  # (R, T, Z) [rad/s^2]

    def kind(self) -> np.ndarray:
        """The PointKind value ('unreachable', 'serial', 'parallel', 'regular') per point."""
        out = np.full(self.reachable.shape, PointKind.REGULAR.value, dtype=object)
        out[self.parallel < SINGULAR_BELOW] = PointKind.PARALLEL.value
        out[self.serial < SINGULAR_BELOW] = PointKind.SERIAL.value
        out[~self.reachable] = PointKind.UNREACHABLE.value
        return out

    def values(self, quantity: MapQuantity) -> np.ndarray:
        """The map of one quantity, (R, T, Z); the static torque as its largest motor's."""
        if quantity is MapQuantity.STATIC_TORQUE:
            return self.static_torque.max(axis=-1)
        return {
            MapQuantity.CONDITIONING: self.conditioning,
            MapQuantity.SERIAL: self.serial,
            MapQuantity.MAX_ACCELERATION: self.max_acceleration,
        }[quantity]

    @property
    def quantities(self) -> list[MapQuantity]:
        """The quantities this map holds (the acceleration only with torque limits)."""
        return [q for q in MapQuantity if q is not MapQuantity.MAX_ACCELERATION] + (
            [MapQuantity.MAX_ACCELERATION] if self.max_acceleration is not None else []
        )


def fibonacci_sphere(n: int) -> np.ndarray:
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = math.pi * (1 + 5**0.5) * k
    r = np.sqrt(1 - z**2)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


DEFAULT_TILT = math.radians(60)
DEFAULT_ROLLS = (-math.radians(30), 0.0, math.radians(30))


CHUNK = 4096  # orientations per mapped call: a progress report every few milliseconds


def workspace_map(
    model,
    *,
    tilt_max: float = DEFAULT_TILT,
    tilt_steps: int = 13,
    azimuth_steps: int = 36,
    rolls=DEFAULT_ROLLS,
    camera_axis=(0.0, 0.0, 1.0),
    torque_limits=None,
    progress: Callable[[int, int], None] | None = None,
) -> WorkspaceMap:
    """The map over tilt x azimuth x roll; `progress(done, total)` is told the model
    evaluations done (in chunks of CHUNK orientations)."""
    tilt = np.linspace(0.0, tilt_max, tilt_steps)
    azimuth = np.linspace(0.0, 2 * math.pi, azimuth_steps, endpoint=False)
    rolls = np.asarray(rolls, float)
    alpha = _orientations(tilt, azimuth, rolls, camera_axis)
    n = alpha.shape[0]
    zero = np.zeros_like(alpha)
    mapped = _Chunked(alpha, n * (5 if torque_limits is not None else 1), progress)
    val = mapped(model.evaluation_function(), zero)
    reach = val["reach"].T
    leg_det = np.abs(val["leg_det"].T)
    jac = split_mapped(val["jacobian"], n)
    finite = np.isfinite(jac).all(axis=(1, 2))
    jac_safe = np.where(finite[:, None, None], jac, 0.0)
    conditioning = inverse_condition_numbers(jac, leg_det)
    with np.errstate(invalid="ignore", divide="ignore"):
        rows = jac_safe / np.linalg.norm(jac_safe, axis=2, keepdims=True)
        parallel = np.where(finite, np.abs(np.linalg.det(np.nan_to_num(rows))), 0.0)
    reachable = reach.min(axis=1) >= 0
    static = np.abs(val["tau"].T)
    max_acc = None
    if torque_limits is not None:
        max_acc = _max_acceleration(model, alpha, mapped, torque_limits)
        max_acc = np.where(reachable & finite, max_acc, 0.0)

    shape = (rolls.size, tilt.size, azimuth.size)
    return WorkspaceMap(
        rolls,
        tilt,
        azimuth,
        alpha.reshape(*shape, 3),
        reachable.reshape(shape),
        np.where(reachable, conditioning, 0.0).reshape(shape),
        np.where(reachable, leg_det.min(axis=1), 0.0).reshape(shape),
        leg_det.argmin(axis=1).reshape(shape),
        np.where(reachable, parallel, 0.0).reshape(shape),
        static.reshape(*shape, 3),
        None if max_acc is None else max_acc.reshape(shape),
    )


def _orientations(tilt, azimuth, rolls, camera_axis) -> np.ndarray:
    """Euler angles (n, 3) pointing the camera at every (roll, tilt, azimuth), roll
    outermost."""
    cam = np.asarray(camera_axis, float) / np.linalg.norm(camera_axis)
    alphas = []
    for roll in rolls:
        for t in tilt:
            for z in azimuth:
                d = np.array([math.sin(t) * math.cos(z), math.sin(t) * math.sin(z), math.cos(t)])
                alphas.append(euler_from_matrix(pointing_matrix(cam, d, roll)))
    return np.array(alphas)


class _Chunked:
    """A model Function mapped over the orientations at rest, CHUNK at a time, counting the
    evaluations for `progress(done, total)`."""

    def __init__(self, alpha, total: int, progress):
        self.alpha, self.total, self.progress, self.done = alpha, total, progress, 0

    def __call__(self, f, ddalpha) -> dict:
        alpha = self.alpha
        n = alpha.shape[0]
        zero = np.zeros_like(alpha)
        parts = []
        for a in range(0, n, CHUNK):
            b = min(a + CHUNK, n)
            parts.append(call_mapped(f, alpha[a:b], zero[a:b], ddalpha[a:b]))
            self.done += b - a
            if self.progress is not None:
                self.progress(self.done, self.total)
        return {k: np.concatenate([p[k] for p in parts], axis=1) for k in parts[0]}


def _max_acceleration(model, alpha, mapped: _Chunked, torque_limits) -> np.ndarray:
    """At rest at each orientation, the largest platform angular acceleration the torque
    limits allow in every direction (500 directions on the sphere): tau = A eps + g."""
    n = alpha.shape[0]
    zero = np.zeros_like(alpha)
    f = model.inverse_dynamics_function()
    g = mapped(f, zero)["tau"].T  # (n, 3) holding torques
    m_cols = [mapped(f, np.tile(e, (n, 1)))["tau"].T - g for e in np.eye(3)]
    m_alpha = np.stack(m_cols, axis=2)  # tau = m_alpha ddalpha + g
    e_mat = np.array([np.asarray(euler_rate_matrix(a), float) for a in alpha])
    a_mat = m_alpha @ np.linalg.inv(e_mat)  # tau = A eps + g at rest
    dirs = fibonacci_sphere(500)
    an = np.einsum("nij,dj->ndi", a_mat, dirs)  # (n, dirs, 3)
    lim = np.asarray(torque_limits, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        room = lim - np.sign(an) * g[:, None, :]
        s = np.where(np.abs(an) > 1e-300, room / np.abs(an), np.inf)
    s = np.where(room < 0, 0.0, s)
    return np.maximum(s.min(axis=2).min(axis=1), 0.0)


def workspace_csv(ws: WorkspaceMap) -> str:
    """One row per orientation; cells are empty where a value does not exist (no NaN)."""
    cols = [
        "roll_deg",
        "tilt_deg",
        "azimuth_deg",
        "alpha1",
        "alpha2",
        "alpha3",
        "reachable",
        "kind",
        "conditioning",
        "serial_measure",
        "serial_leg",
        "parallel_measure",
        "static_torque_A",
        "static_torque_B",
        "static_torque_C",
    ]
    if ws.max_acceleration is not None:
        cols.append("max_acceleration")
    lines = [",".join(cols)]
    kind = ws.kind()
    for i, roll in enumerate(ws.roll):
        for j, tilt in enumerate(ws.tilt):
            for k, az in enumerate(ws.azimuth):
                ok = bool(ws.reachable[i, j, k])

                def cell(x, ok=ok):
                    return repr(float(x)) if ok and math.isfinite(float(x)) else ""

                row = [
                    repr(math.degrees(roll)),
                    repr(math.degrees(tilt)),
                    repr(math.degrees(az)),
                    *(repr(float(a)) for a in ws.alpha[i, j, k]),
                    str(int(ok)),
                    kind[i, j, k],
                    cell(ws.conditioning[i, j, k]),
                    cell(ws.serial[i, j, k]),
                    "ABC"[int(ws.serial_leg[i, j, k])] if ok else "",
                    cell(ws.parallel[i, j, k]),
                    *(cell(x) for x in ws.static_torque[i, j, k]),
                ]
                if ws.max_acceleration is not None:
                    row.append(cell(ws.max_acceleration[i, j, k]))
                lines.append(",".join(row))
    return "\n".join(lines) + "\n"
