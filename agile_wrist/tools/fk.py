"""Forward (direct) kinematics: platform orientations for three motor angles.

With the motor angles known, each leg's middle axis z2 is known (base coordinates), and the
platform must put its joint axes z3_X = Q p_X (p_X: the axis in the platform frame, Q active
platform -> base) at the link angle gamma from z2_X: z2_X . Q p_X = cos(gamma), X = A, B, C.

All solutions (assembly modes, up to eight): z3_A runs over the cone of half-angle gamma about
z2_A, parametrised by psi; z3_B is then one of the two intersections of the cone about z2_B
with the cone about z3_A of the platform's angle between p_A and p_B; the rigid platform fixes
z3_C, and the residual z2_C . z3_C - cos(gamma) is scanned in psi for sign changes and each
root refined by bisection, then polished by Newton on the three equations.

Tracking (per control cycle): Newton on phi10(alpha) = motors from the previous orientation,
with the model's closed-form IK and its Jacobian.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import MotionError
from ..model import (
    CompiledFunction,
    angle_difference,
    euler_from_matrix,
    euler_to_matrix,
    frames,
    leg_inverse_kinematics,
    orthonormal_complement,
    with_compiler,
)


@dataclass(frozen=True)
class FkSolution:
    """One assembly mode: Euler angles of eq. (4), the nine joint angles, each leg's working
    mode (elbow sign) and the closure residual of eq. (5)."""

    euler: np.ndarray
    phi: np.ndarray
    elbows: tuple[int, int, int]
    residual: float
    home: bool = False

    def to_json(self) -> dict:
        return {
            "euler": [float(x) for x in self.euler],
            "phi": [float(x) for x in self.phi],
            "mode": {"elbows": list(self.elbows), "home_assembly": self.home},
            "closure_residual": self.residual,
        }


class ForwardKinematics:
    """Forward kinematics of a RobotConfig (numpy; the tracking Newton uses the model's IK)."""

    def __init__(self, model):
        self.model = model
        r = model.robot
        self.r = r
        self.consts = [
            frames.leg_constants(r.theta, r.delta, r.beta, r.gamma, leg.azimuth) for leg in r.legs
        ]
        self.p = np.array([np.asarray(c3 @ c2 @ c1, float)[2] for c1, c2, c3 in self.consts])
        self.cos_g = np.cos(r.gamma)
        frame = np.column_stack([self.p[0], self.p[1], np.cross(self.p[0], self.p[1])])
        self._frame_inv = np.linalg.inv(frame)
        a = ca.SX.sym("a", 3)
        phi10 = model.inverse_kinematics_function().call({"alpha": a})["phi"][0::3]
        track = ca.Function("fk_newton", [a], [phi10, ca.jacobian(phi10, a)])
        self._track = track
        self._newton = self._compiled_newton(track)

    @staticmethod
    def _compiled_newton(track: ca.Function):
        """phi10(alpha) and its Jacobian as numpy, from compiled C where a compiler works
        (about 10x less per call than the CasADi VM), else from the VM."""

        def vm(alpha):
            phi10, jac = track(alpha)
            return np.asarray(phi10, float).ravel(), np.asarray(jac, float)

        compiled, failed = with_compiler(
            lambda: CompiledFunction(track), lambda: None, what="forward kinematics"
        )
        if failed is not None:
            return vm

        def fast(alpha):
            phi10, jac = compiled.batch(np.asarray(alpha, float).reshape(1, 3))
            return phi10[0], jac[0].reshape(3, 3, order="F")  # CasADi stores column-major

        return fast

    def middle_axes(self, motors) -> np.ndarray:
        """z2 of each leg in base coordinates (rows), from the motor angles alone."""
        sb, cb = np.sin(self.r.beta), np.cos(self.r.beta)
        out = []
        for (c1, _, _), phi in zip(self.consts, motors, strict=True):
            a10 = np.asarray(frames.rz(float(phi)) @ c1, float)
            out.append(a10.T @ np.array([-sb, 0.0, cb]))
        return np.array(out)

    def _orientation(self, z2, psi, branch):
        """Q (active) for cone parameter psi and branch +-1, or None where B's cones miss."""
        sg = np.sin(self.r.gamma)
        e1, e2 = orthonormal_complement(z2[0])
        v_a = self.cos_g * z2[0] + sg * (np.cos(psi) * e1 + np.sin(psi) * e2)
        c_ab = self.p[0] @ self.p[1]
        # v_b: unit, v_b . z2_B = cos(gamma), v_b . v_a = c_ab
        c = z2[1] @ v_a
        denom = 1 - c**2
        if denom < 1e-14:
            return None
        x = (self.cos_g - c * c_ab) / denom
        y = (c_ab - c * self.cos_g) / denom
        n = np.cross(z2[1], v_a)
        w2 = (1 - x**2 - y**2 - 2 * x * y * c) / (n @ n)
        if w2 < 0:
            return None
        v_b = x * z2[1] + y * v_a + branch * np.sqrt(w2) * n
        return np.column_stack([v_a, v_b, np.cross(v_a, v_b)]) @ self._frame_inv

    def _orientations(self, z2, psi, branch):
        """_orientation for an array of psi: (P, 3, 3) with NaN where B's cones miss."""
        sg = np.sin(self.r.gamma)
        e1, e2 = orthonormal_complement(z2[0])
        v_a = self.cos_g * z2[0] + sg * (np.cos(psi)[:, None] * e1 + np.sin(psi)[:, None] * e2)
        c_ab = self.p[0] @ self.p[1]
        c = v_a @ z2[1]
        with np.errstate(divide="ignore", invalid="ignore"):
            denom = 1 - c**2
            x = (self.cos_g - c * c_ab) / denom
            y = (c_ab - c * self.cos_g) / denom
            n = np.cross(z2[1], v_a)
            w2 = (1 - x**2 - y**2 - 2 * x * y * c) / np.einsum("ij,ij->i", n, n)
            w2 = np.where((denom > 1e-14) & (w2 >= 0), w2, np.nan)
            v_b = x[:, None] * z2[1] + y[:, None] * v_a + branch * np.sqrt(w2)[:, None] * n
        cols = np.stack([v_a, v_b, np.cross(v_a, v_b)], axis=2)
        return cols @ self._frame_inv

    def _residual(self, z2, psi, branch):
        q = self._orientation(z2, psi, branch)
        if q is None:
            return np.nan, None
        return float(z2[2] @ (q @ self.p[2]) - self.cos_g), q

    def _equations(self, z2, alpha):
        q = euler_to_matrix(alpha).T
        return np.array([z2[i] @ (q @ self.p[i]) - self.cos_g for i in range(3)])

    def _polish(self, z2, alpha, iterations=8):
        for _ in range(iterations):
            f = self._equations(z2, alpha)
            if np.abs(f).max() < 1e-15:
                break
            h = 1e-7
            jac = np.column_stack(
                [
                    (self._equations(z2, alpha + h * e) - self._equations(z2, alpha - h * e))
                    / (2 * h)
                    for e in np.eye(3)
                ]
            )
            try:
                alpha = alpha - np.linalg.solve(jac, f)
            except np.linalg.LinAlgError:
                break
        return alpha

    def solve_all(self, motors, samples: int = 2880) -> list[FkSolution]:
        """Every assembly mode for the motor angles (radians), the home one first where it is
        reached from the home pose without a singularity."""
        motors = np.asarray(motors, float)
        z2 = self.middle_axes(motors)
        psi = np.linspace(0, 2 * np.pi, samples + 1)
        found = []
        for branch in (1, -1):
            qs = self._orientations(z2, psi, branch)
            res = np.einsum("j,ijk,k->i", z2[2], qs, self.p[2]) - self.cos_g
            for i in range(samples):
                r0, r1 = res[i], res[i + 1]
                if not (np.isfinite(r0) and np.isfinite(r1)) or r0 * r1 > 0:
                    continue
                lo, hi = psi[i], psi[i + 1]
                for _ in range(60):  # bisection to round-off
                    mid = 0.5 * (lo + hi)
                    rm = self._residual(z2, mid, branch)[0]
                    if not np.isfinite(rm):
                        break
                    if (rm > 0) == (r0 > 0):
                        lo = mid
                    else:
                        hi = mid
                q = self._orientation(z2, 0.5 * (lo + hi), branch)
                if q is not None:
                    found.append(self._polish(z2, euler_from_matrix(q.T)))
        solutions = []
        for alpha in found:
            a = euler_to_matrix(alpha)
            if any(np.abs(euler_to_matrix(s.euler) - a).max() < 1e-7 for s in solutions):
                continue
            sol = self._describe(alpha, motors)
            if sol is not None:
                solutions.append(sol)
        home = self.track_from_home(motors)
        if home is not None:
            a_home = euler_to_matrix(home)
            for i, s in enumerate(solutions):
                if np.abs(euler_to_matrix(s.euler) - a_home).max() < 1e-6:
                    solutions.insert(0, FkSolution(s.euler, s.phi, s.elbows, s.residual, True))
                    del solutions[i + 1]
                    break
        return solutions

    def _describe(self, alpha, motors) -> FkSolution | None:
        """Joint angles and working modes of a solution: each leg's IK branch whose motor angle
        is the given one."""
        a = ca.DM(euler_to_matrix(alpha))
        phi, elbows, residual = [], [], 0.0
        for (c1, c2, c3), motor in zip(self.consts, motors, strict=True):
            best = None
            for elbow in (1, -1):
                p10, p21, p32, reach, a10, a21, a32 = (
                    np.asarray(x, float)
                    for x in leg_inverse_kinematics(c1, c2, c3, self.r.beta, self.r.gamma, elbow, a)
                )
                p10, p21, p32 = (float(x.ravel()[0]) for x in (p10, p21, p32))
                err = abs(angle_difference(p10, motor))
                if best is None or err < best[0]:
                    closure = np.abs(
                        a32 @ a21 @ a10 - np.asarray(c3 @ c2 @ c1, float) @ np.asarray(a, float)
                    ).max()
                    best = (err, elbow, [p10, p21, p32], closure)
            if best[0] > 1e-6:
                return None
            elbows.append(best[1])
            phi += best[2]
            residual = max(residual, best[3], best[0])
        return FkSolution(np.asarray(alpha, float), np.array(phi), tuple(elbows), residual)

    def track(self, motors, alpha0, iterations: int = 20, tol: float = 1e-13) -> np.ndarray:
        """The orientation near `alpha0` whose motor angles (in the model's working modes) are
        `motors`: Newton on phi10(alpha) = motors. Raises MotionError if it does not converge
        (a singularity between, or no solution nearby)."""
        alpha = np.asarray(alpha0, float).copy()
        motors = np.asarray(motors, float)
        for _ in range(iterations):
            phi10, jac = self._newton(alpha)
            f = angle_difference(phi10, motors)
            if np.abs(f).max() < tol:
                return alpha
            try:
                alpha = alpha - np.linalg.solve(jac, f)
            except np.linalg.LinAlgError:
                break
        raise MotionError(
            "forward kinematics did not converge from the given orientation "
            "(singular pose, or no assembly mode nearby)"
        )

    def track_all(self, motors, alpha0, stride: int = 16, iterations: int = 8) -> np.ndarray:
        """The orientations along a sampled motion of the motors (n, 3) from `alpha0` (the
        first row's): tracked row by row on every `stride`-th row, then Newton on all rows at
        once from the interpolated guesses. Raises MotionError, with the row, where it does
        not converge."""
        motors = np.asarray(motors, float)
        n = motors.shape[0]
        knots = np.unique(np.r_[np.arange(0, n, stride), n - 1])
        alpha, coarse = np.asarray(alpha0, float), []
        for k in knots:
            alpha = self.track(motors[k], alpha)
            coarse.append(alpha)
        coarse = np.array(coarse)
        rows = np.arange(n)
        alpha = np.column_stack([np.interp(rows, knots, coarse[:, j]) for j in range(3)])
        mapped = self._track.map(n)
        for _ in range(iterations):
            phi10, jac = mapped(alpha.T)
            f = angle_difference(np.asarray(phi10, float).T, motors)
            if np.abs(f).max() < 1e-13:
                return alpha
            jac = np.asarray(jac, float).reshape(3, n, 3).transpose(1, 0, 2)
            try:
                alpha = alpha - np.linalg.solve(jac, f[..., None])[..., 0]
            except np.linalg.LinAlgError:
                break
        bad = int(np.argmax(np.abs(f).max(axis=1)))
        raise MotionError(
            f"forward kinematics does not converge at row {bad + 1} (a singular pose, or "
            "motor angles that jump between rows)",
            t=None,
        )

    def track_from_home(self, motors, steps: int = 24) -> np.ndarray | None:
        """The orientation reached from the home pose by turning the motors continuously."""
        alpha = np.zeros(3)
        try:
            for k in range(1, steps + 1):
                alpha = self.track(np.asarray(motors) * k / steps, alpha)
        except MotionError:
            return None
        return alpha


def solutions_table(motors, solutions: list[FkSolution]) -> str:
    """The assembly modes as a table a person reads: Euler angles, elbows, residual."""
    lines = [
        f"forward kinematics for motor angles {np.degrees(motors).round(6).tolist()} deg: "
        f"{len(solutions)} assembly mode(s)",
        f"{'#':>2}  {'alpha1..3 [deg]':<36}{'elbows A B C':<14}{'residual':>10}",
    ]
    for i, sol in enumerate(solutions):
        euler = ", ".join(f"{x:9.4f}" for x in np.degrees(sol.euler))
        tag = "  (home assembly)" if sol.home else ""
        elbows = " ".join(f"{e:+d}" for e in sol.elbows)
        lines.append(f"{i:>2}  {euler:<36}{elbows:<14}{sol.residual:>10.1e}{tag}")
    return "\n".join(lines)
