"""The Agile Wrist model: CasADi Functions built once per robot, and numeric evaluation.

RobotConfig -> symbolic graph (kinematics, dynamics) -> named casadi.Functions
            -> Model.evaluate(): checked numpy results (Trajectory)

Every Function has named inputs and outputs; numbers are read from them by name
(`call_mapped`), never by position.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from ..config import LEG_NAMES, RobotConfig
from ..errors import MotionError
from . import frames
from .dynamics import energies, motor_torques
from .inertia import RobotBodies, robot_bodies
from .kinematics import (
    LegGeometry,
    inverse_3x3_rows,
    leg_kinematics,
    platform_motion,
    wrist_jacobian,
)
from .singularity import inverse_condition_numbers
from .trajectory import Trajectory


def split_mapped(block, n: int) -> np.ndarray:
    """Per-sample 3x3 matrices (n, 3, 3) of a Function.map output, which CasADi concatenates
    horizontally: [M_0 | M_1 | ...], shape (3, 3n)."""
    return np.asarray(block, float).reshape(3, n, 3).transpose(1, 0, 2)


def call_mapped(f: ca.Function, *inputs: np.ndarray) -> dict[str, np.ndarray]:
    """`f` on n samples at once (`Function.map`): inputs are numpy arrays of shape (n, k),
    outputs a dict by output name of arrays as CasADi returns them, shape (rows, n * cols)."""
    n = np.asarray(inputs[0]).shape[0]
    out = f.map(n)(*(np.asarray(x, float).T for x in inputs))
    if f.n_out() == 1:
        out = [out]
    return {name: np.asarray(v, float) for name, v in zip(f.name_out(), out, strict=True)}


@dataclass
class _Graph:
    """The symbolic expressions of one robot, shared by all Functions of the model."""

    alpha: ca.SX
    dalpha: ca.SX
    ddalpha: ca.SX
    legs: list
    omega_p: ca.SX
    eps_p: ca.SX
    tau: ca.SX
    kinetic: ca.SX
    potential: ca.SX
    jacobian: ca.SX
    margin: ca.SX
    a: ca.SX


class Model:
    """Kinematics and inverse dynamics of one spherical parallel wrist (docs/conventions.md)."""

    def __init__(self, robot: RobotConfig):
        self.robot = robot

    @property
    def leg_names(self) -> tuple[str, ...]:
        """The legs' names in the model's order (A, B, C)."""
        return tuple(leg.name for leg in self.robot.legs)

    @cached_property
    def bodies(self) -> RobotBodies:
        """Every body's inertial data, the defaults of the config resolved (model.inertia)."""
        return robot_bodies(self.robot)

    # -- symbolic graph ---------------------------------------------------------------------
    @cached_property
    def _graph(self) -> _Graph:
        r = self.robot
        alpha, dalpha, ddalpha = (ca.SX.sym(n, 3) for n in ("alpha", "dalpha", "ddalpha"))
        a = frames.platform_rotation(alpha)
        omega_p, eps_p = platform_motion(alpha, dalpha, ddalpha)
        legs, link_data = [], []
        for leg, links in zip(r.legs, self.bodies.links, strict=True):
            c1, c2, c3 = frames.leg_constants(r.theta, r.delta, r.beta, r.gamma, leg.azimuth)
            geometry = LegGeometry(c1, c2, c3, r.beta, r.gamma, leg.elbow)
            legs.append(leg_kinematics(geometry, a, omega_p, eps_p))
            link_data.append(
                [(ca.DM(b.inertia_about_origin()), ca.DM(b.first_moment())) for b in links]
            )
        plat = self.bodies.platform_with_payload()
        c = np.asarray(legs[0].a30_home, float)  # platform frame -> frame 3 of leg A
        platform_data = (
            ca.DM(c @ plat.inertia_about_origin() @ c.T),
            ca.DM(c @ plat.first_moment()),
        )
        g = ca.DM(r.gravity)
        tau = motor_torques(legs, link_data, platform_data, g)
        kinetic, potential = energies(legs, link_data, platform_data, g)
        k = wrist_jacobian(legs)
        # Smooth singularity margin 1 / (|K|_F |K^-1|_F): it bounds the inverse condition
        # number s_min / s_max from below (and from above by three times itself), and is
        # differentiable where the singular values repeat, as at isotropic poses.
        margin = 1 / (ca.norm_fro(k) * ca.norm_fro(inverse_3x3_rows(k)))
        return _Graph(
            alpha,
            dalpha,
            ddalpha,
            legs,
            omega_p,
            eps_p,
            tau,
            kinetic,
            potential,
            k,
            margin,
            a,
        )

    def _function(self, name, inputs, outputs):
        g = self._graph
        sym = {"alpha": g.alpha, "dalpha": g.dalpha, "ddalpha": g.ddalpha, "tau": self._tau_in}
        # common subexpression elimination: about a fifth fewer instructions
        exprs = ca.cse([ca.SX(o[1]) for o in outputs])
        return ca.Function(
            name, [sym[n] for n in inputs], exprs, list(inputs), [o[0] for o in outputs]
        )

    @cached_property
    def _tau_in(self) -> ca.SX:
        return ca.SX.sym("tau", 3)

    @cached_property
    def _affine(self) -> tuple[ca.SX, ca.SX]:
        """(M, h) with tau = M(alpha) ddalpha + h(alpha, dalpha): the torques are affine in the
        accelerations, so M is their exact Jacobian and h their value at ddalpha = 0."""
        g = self._graph
        zero = ca.SX.zeros(3)
        m = ca.substitute(ca.jacobian(g.tau, g.ddalpha), g.dalpha, zero)
        h = ca.substitute(g.tau, g.ddalpha, zero)
        return m, h

    # -- public Functions ---------------------------------------------------------------------
    @cached_property
    def _inverse_dynamics(self) -> ca.Function:
        return self._function(
            "inverse_dynamics", ("alpha", "dalpha", "ddalpha"), [("tau", self._graph.tau)]
        )

    @cached_property
    def _compiled_inverse_dynamics(self):
        from .compiled import CompiledFunction

        return CompiledFunction(self._inverse_dynamics)

    def regressor_function(self, gear=(1.0, 1.0, 1.0), coulomb_speed: float = 1e-2):
        """casadi.Function "regressor": (alpha, dalpha, ddalpha) -> Y (3 x 72), the drive
        torques linear in the parameters, drive = Y pi (model.regressor: the parameters'
        order and names, `parameters(bodies, law)` the vector of a robot). `gear` (the known
        gear ratios) and `coulomb_speed` shape the Coulomb column, N c tanh(N w10 / w_s)."""
        key = (tuple(float(x) for x in np.broadcast_to(gear, (3,))), float(coulomb_speed))
        cache = self.__dict__.setdefault("_regressor_cache", {})
        if key not in cache:
            from .regressor import regressor_expression

            drive, pi = regressor_expression(self._graph.legs, self.robot.gravity, key[0], key[1])
            y = ca.substitute(ca.jacobian(drive, pi), pi, ca.SX.zeros(pi.shape))
            cache[key] = self._function("regressor", ("alpha", "dalpha", "ddalpha"), [("Y", y)])
        return cache[key]

    def compiled_inverse_dynamics(self):
        """The inverse dynamics compiled to C (built once per robot, cached on disk):
        `.function` is a casadi Function "inverse_dynamics" like inverse_dynamics_function()
        (use `.function.map(n)` inside CasADi), `.batch(alpha, dalpha, ddalpha)` takes and
        returns numpy arrays of shape (n, 3) with no copies (the fastest path). Raises
        compiled.CompilerUnavailable without a C compiler."""
        return self._compiled_inverse_dynamics

    def inverse_dynamics_function(self) -> ca.Function:
        """casadi.Function "inverse_dynamics": (alpha[3], dalpha[3], ddalpha[3]) -> tau[3].

        Euler angles of eq. (4) [rad] and their first and second time derivatives to the motor
        torques m10_A, m10_B, m10_C [N m] of eq. (15)-(16). Near a singular pose the torques
        grow without bound; Model.evaluate checks the pose first.
        """
        return self._inverse_dynamics

    @cached_property
    def _mass_matrix(self) -> ca.Function:
        return self._function("mass_matrix", ("alpha",), [("M", self._affine[0])])

    def mass_matrix_function(self) -> ca.Function:
        """casadi.Function "mass_matrix": alpha[3] -> M[3x3], tau = M(alpha) ddalpha + h: the
        motor torques per unit Euler-angle acceleration (the inverse dynamics' Jacobian in
        ddalpha; not symmetric, since tau are motor torques and ddalpha Euler accelerations).
        Ill-conditioned near a singular pose."""
        return self._mass_matrix

    @cached_property
    def _forward_dynamics(self) -> ca.Function:
        m, h = self._affine
        ddalpha = inverse_3x3_rows(m) @ (self._tau_in - h)
        return self._function(
            "forward_dynamics", ("alpha", "dalpha", "tau"), [("ddalpha", ddalpha)]
        )

    def forward_dynamics_function(self) -> ca.Function:
        """casadi.Function "forward_dynamics": (alpha[3], dalpha[3], tau[3]) -> ddalpha[3]:
        the Euler-angle accelerations the motor torques tau [N m] produce, M^-1 (tau - h) of
        the same graph as the inverse dynamics (so FD(alpha, dalpha, ID(alpha, dalpha, a)) = a).
        Unbounded near a singular pose: check the pose (evaluate) before trusting it."""
        return self._forward_dynamics

    @cached_property
    def _inverse_kinematics(self) -> ca.Function:
        legs = self._graph.legs
        return self._function(
            "inverse_kinematics",
            ("alpha",),
            [
                ("phi", ca.vertcat(*[leg.phi for leg in legs])),
                ("reach", ca.vertcat(*[leg.reach for leg in legs])),
            ],
        )

    def inverse_kinematics_function(self) -> ca.Function:
        """ "inverse_kinematics": alpha[3] -> (phi[9], reach[3]).

        phi = (phi10, phi21, phi32) of legs A, B, C in their working modes; reach < 0 where a
        leg cannot reach the orientation (the closed-form root is then not real).
        """
        return self._inverse_kinematics

    @cached_property
    def _evaluation(self) -> ca.Function:
        g = self._graph
        legs = g.legs
        return self._function(
            "evaluation",
            ("alpha", "dalpha", "ddalpha"),
            [
                ("phi", ca.vertcat(*[leg.phi for leg in legs])),
                ("dphi", ca.vertcat(*[leg.dphi for leg in legs])),
                ("ddphi", ca.vertcat(*[leg.ddphi for leg in legs])),
                ("omega", g.omega_p),
                ("eps", g.eps_p),
                ("reach", ca.vertcat(*[leg.reach for leg in legs])),
                ("leg_det", ca.vertcat(*[leg.det for leg in legs])),
                ("jacobian", g.jacobian),
                ("closure", ca.vertcat(*[ca.mmax(ca.fabs(leg.closure)) for leg in legs])),
                ("kinetic", g.kinetic),
                ("potential", g.potential),
                ("tau", g.tau),
            ],
        )

    def evaluation_function(self) -> ca.Function:
        """ "evaluation": (alpha, dalpha, ddalpha) -> everything evaluate() reports:

        phi, dphi, ddphi [9] (legs A, B, C), platform omega and eps [3] (base coordinates),
        reach [3], leg_det [3] (z1 . (z2 x z3) per leg), jacobian [3x3] (w10 = K omega),
        closure [3] (max |a30(phi) - a30(0) a| per leg), kinetic, potential [J], tau [3].
        """
        return self._evaluation

    @cached_property
    def _energy(self) -> ca.Function:
        g = self._graph
        return self._function(
            "energy", ("alpha", "dalpha"), [("kinetic", g.kinetic), ("potential", g.potential)]
        )

    def energy_function(self) -> ca.Function:
        """ "energy": (alpha, dalpha) -> (kinetic, potential) [J] of all bodies."""
        return self._energy

    def state_function(self, camera_axis=(0.0, 0.0, 1.0)) -> ca.Function:
        """ "state": (alpha, dalpha) -> (w10[3], margin, reach[3], camera[3], serial[3]):
        what an optimal-control problem constrains at one instant beside the torques.

        w10: motor speeds [rad/s]; margin = 1 / (|K|_F |K^-1|_F) <= inverse condition number
        of the wrist Jacobian K (so margin >= c guarantees it is >= c; it is smooth where the
        exact ratio is not); reach: < 0 where a leg cannot reach the pose; camera = a^T
        camera_axis, the camera axis (platform frame) in base coordinates; serial: each leg's
        elbow * z1 . (z2 x z3), > 0 in its working mode.
        """
        key = tuple(float(x) for x in camera_axis)
        cache = self.__dict__.setdefault("_state_cache", {})
        if key not in cache:
            g = self._graph
            cache[key] = self._function(
                "state",
                ("alpha", "dalpha"),
                [
                    ("w10", ca.vertcat(*[leg.dphi[0] for leg in g.legs])),
                    ("margin", g.margin),
                    ("reach", ca.vertcat(*[leg.reach for leg in g.legs])),
                    ("camera", g.a.T @ ca.DM(key)),
                    # signed serial measure: elbow * z1 . (z2 x z3) > 0 in the working mode
                    (
                        "serial",
                        ca.vertcat(
                            *[
                                leg.elbow * gl.det
                                for leg, gl in zip(self.robot.legs, g.legs, strict=True)
                            ]
                        ),
                    ),
                ],
            )
        return cache[key]

    def _state_outputs(self, camera_axis) -> list[tuple[str, ca.SX]]:
        """state_function's outputs as (name, expression) in the model's symbols, for the
        Functions that add to them."""
        state = self.state_function(camera_axis)
        values = state(self._graph.alpha, self._graph.dalpha)
        return list(zip(state.name_out(), values, strict=True))

    def path_form_function(self, camera_axis=(0.0, 0.0, 1.0)) -> ca.Function:
        """ "path_form": (alpha, dalpha, ddalpha) -> (a[3], B[3], c[3], w_hat[3], margin,
        reach[3], camera[3], serial[3]), the coefficients of a motion along a path alpha(s),
        with dalpha = alpha'(s) and ddalpha = alpha''(s): the torques are
        tau = a s_ddot + B s_dot^2 + c and the motor speeds w10 = w_hat s_dot.

        From tau = M(alpha) ddalpha + h(alpha, dalpha): a = M alpha', B = M alpha'' +
        h(alpha, alpha') - h(alpha, 0), c = h(alpha, 0) (h is quadratic in dalpha); w_hat is
        w10 at dalpha = alpha' (w10 is linear in dalpha); the pose measures as in
        state_function. One evaluation per path point gives all of them."""
        key = ("path_form",) + tuple(float(x) for x in camera_axis)
        cache = self.__dict__.setdefault("_compiled_cache", {})
        if key not in cache:
            g = self._graph
            m, h = self._affine
            c = ca.substitute(h, g.dalpha, ca.SX.zeros(3))
            state = [("w_hat" if n == "w10" else n, v) for n, v in self._state_outputs(camera_axis)]
            cache[key] = self._function(
                "path_form",
                ("alpha", "dalpha", "ddalpha"),
                [("a", m @ g.dalpha), ("B", m @ g.ddalpha + h - c), ("c", c), *state],
            )
        return cache[key]

    def node_function(
        self,
        camera_axis=(0.0, 0.0, 1.0),
        compiled: bool = False,
        optimized: bool = False,
        before=None,
    ) -> ca.Function:
        """ "node": (alpha, dalpha) -> (M9[9], h[3], w10[3], margin, reach[3], camera[3],
        serial[3]): what a transcription needs at one state. tau = M ddalpha + h for any
        ddalpha (M = mass_matrix_function, column-major in M9; h the torques at ddalpha = 0),
        so the torques at both ends of two intervals meeting at a node, each with its own
        ddalpha, come from one evaluation; the other outputs as in state_function. With
        `compiled`, C with its first and second derivatives (built once, cached on disk), at
        -O1 with `optimized` (compiled.with_derivatives; `before()` is called before a
        compile)."""
        optimized = bool(compiled and optimized)
        key = ("node", compiled, optimized) + tuple(float(x) for x in camera_axis)
        cache = self.__dict__.setdefault("_compiled_cache", {})
        if key not in cache:
            m, h = self._affine
            f = self._function(
                "node",
                ("alpha", "dalpha"),
                [("M9", ca.reshape(m, 9, 1)), ("h", h), *self._state_outputs(camera_axis)],
            )
            if compiled:
                from .compiled import with_derivatives

                f = with_derivatives(f, optimized, before)
            cache[key] = f
        return cache[key]

    def compiled_path_form(self, camera_axis=(0.0, 0.0, 1.0)):
        """path_form_function compiled to C (CompiledFunction: `.batch(alpha, dalpha,
        ddalpha)` on (n, 3) arrays), built once and cached on disk. Raises
        compiled.CompilerUnavailable without a C compiler."""
        key = ("path_form_c",) + tuple(float(x) for x in camera_axis)
        cache = self.__dict__.setdefault("_compiled_cache", {})
        if key not in cache:
            from .compiled import CompiledFunction, CompilerUnavailable

            try:
                cache[key] = CompiledFunction(self.path_form_function(camera_axis))
            except CompilerUnavailable as exc:
                cache[key] = exc  # a failed build is not retried on every solve
        if isinstance(cache[key], Exception):
            raise cache[key]
        return cache[key]

    def pointing_function(
        self, camera_axis=(0.0, 0.0, 1.0), compiled: bool = False, optimized: bool = False
    ):
        """ "pointing": (alpha, dalpha) -> (camera[3], omega[3]): the camera axis (platform
        frame `camera_axis`) in base coordinates and the platform angular velocity (base), what
        a tracking objective reads; with `compiled`, C with its first and second derivatives,
        at -O1 with `optimized` (compiled.with_derivatives)."""
        optimized = bool(compiled and optimized)
        axis = tuple(float(x) for x in camera_axis)
        key = ("pointing", compiled, optimized) + axis
        cache = self.__dict__.setdefault("_compiled_cache", {})
        if key not in cache:
            g = self._graph
            f = self._function(
                "pointing",
                ("alpha", "dalpha"),
                [("camera", g.a.T @ ca.DM(axis)), ("omega", g.omega_p)],
            )
            if compiled:
                from .compiled import with_derivatives

                f = with_derivatives(f, optimized)
            cache[key] = f
        return cache[key]

    @cached_property
    def _leg_frames(self) -> ca.Function:
        legs = self._graph.legs
        outs = []
        for name, leg in zip(LEG_NAMES, legs, strict=True):
            bodies = zip(leg.a_k0, leg.omega, leg.eps, strict=True)
            for k, (a_k0, om, ep) in enumerate(bodies, start=1):
                outs += [
                    (f"a{k}0_{name}", a_k0),
                    (f"omega{k}0_{name}", om),
                    (f"eps{k}0_{name}", ep),
                ]
        return self._function("leg_frames", ("alpha", "dalpha", "ddalpha"), outs)

    def leg_frames_function(self) -> ca.Function:
        """ "leg_frames": base -> link matrices a_k0 and body-frame omega_k0, eps_k0 of every
        body of every leg (outputs a10_A, omega10_A, eps10_A, ..., eps30_C), eq. (2), (7), (14)."""
        return self._leg_frames

    def joint_axes(self, alpha) -> np.ndarray:
        """Joint axes z1, z2, z3 of every leg in base coordinates at orientations `alpha`
        (n, 3): an array (n, leg, axis, 3), rows 3 of a10, a20, a30 (eq. 2)."""
        alpha = np.atleast_2d(np.asarray(alpha, float))
        n = alpha.shape[0]
        zero = np.zeros_like(alpha)
        out = call_mapped(self._leg_frames, alpha, zero, zero)
        axes = np.zeros((n, 3, 3, 3))
        for i, leg in enumerate(LEG_NAMES):
            for k in range(3):
                axes[:, i, k, :] = split_mapped(out[f"a{k + 1}0_{leg}"], n)[:, 2, :]  # row 3
        return axes

    def camera_path(self, alpha, camera_axis=(0.0, 0.0, 1.0)) -> np.ndarray:
        """The camera axis (platform frame) in base coordinates, a^T camera_axis, at
        orientations `alpha` (n, 3): an array (n, 3)."""
        alpha = np.atleast_2d(np.asarray(alpha, float))
        out = call_mapped(self.state_function(camera_axis), alpha, np.zeros_like(alpha))
        return out["camera"].T

    # -- numeric evaluation -------------------------------------------------------------------
    def evaluate(self, t, alpha, dalpha, ddalpha, *, min_conditioning: float = 1e-3) -> Trajectory:
        """Torques and joint motion along sampled platform motion (arrays of shape (N, 3)).

        Raises MotionError naming the first time and leg where the pose is unreachable, a leg
        is at a serial singularity (|z1 . (z2 x z3)| < min_conditioning) or the wrist is at a
        parallel singularity (inverse condition number of K < min_conditioning).
        """
        t = np.asarray(t, float)
        alpha, dalpha, ddalpha = (
            np.atleast_2d(np.asarray(x, float)) for x in (alpha, dalpha, ddalpha)
        )
        n = t.size
        val = call_mapped(self._evaluation, alpha, dalpha, ddalpha)
        reach = val["reach"].T
        leg_det = val["leg_det"].T
        jac = split_mapped(val["jacobian"], n)
        conditioning = inverse_condition_numbers(jac, leg_det)
        self._check_poses(
            t,
            reach,
            leg_det,
            conditioning,
            min_conditioning,
            [leg.elbow for leg in self.robot.legs],
        )
        return Trajectory(
            t=t,
            alpha=alpha,
            dalpha=dalpha,
            ddalpha=ddalpha,
            phi=val["phi"].T,
            dphi=val["dphi"].T,
            ddphi=val["ddphi"].T,
            tau=val["tau"].T,
            omega=val["omega"].T,
            conditioning=conditioning,
            leg_det=leg_det,
            closure=val["closure"].max(axis=0),
            kinetic=val["kinetic"].ravel(),
            potential=val["potential"].ravel(),
        )

    @staticmethod
    def _check_poses(t, reach, leg_det, conditioning, min_conditioning, elbows):
        bad = np.argwhere(~(reach >= 0))
        if bad.size:
            i, j = bad[0]
            raise MotionError(
                f"leg {LEG_NAMES[j]} cannot reach the orientation at t = "
                f"{t[i]:.6g} s (no real inverse-kinematics solution)",
                t=float(t[i]),
                leg=LEG_NAMES[j],
            )
        bad = np.argwhere(~(np.abs(leg_det) >= min_conditioning))
        if bad.size:
            i, j = bad[0]
            raise MotionError(
                f"leg {LEG_NAMES[j]} is at a serial singularity at t = {t[i]:.6g} s "
                f"(folded or stretched flat: |z1 . (z2 x z3)| = {abs(leg_det[i, j]):.3g} < "
                f"{min_conditioning:g}); going on would switch its working mode from elbow "
                f"{elbows[j]:+d} to {-elbows[j]:+d} (robot.legs.{LEG_NAMES[j]}.elbow)",
                t=float(t[i]),
                leg=LEG_NAMES[j],
            )
        bad = np.flatnonzero(~(conditioning >= min_conditioning))
        if bad.size:
            i = bad[0]
            raise MotionError(
                f"the wrist is at a parallel singularity at t = {t[i]:.6g} s (legs A, B, C: "
                f"inverse condition number of the wrist Jacobian {conditioning[i]:.3g} < "
                f"{min_conditioning:g})",
                t=float(t[i]),
                leg="A,B,C",
            )


def load(path) -> Model:
    """The model of the robot described by the YAML config at `path` (its `robot` section)."""
    from ..config import load_config

    return Model(load_config(path).robot)
