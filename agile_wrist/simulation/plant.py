"""The robot as built, with its motors: forward dynamics with gears, rotor inertia, friction and
saturation, and the nominal model's feed-forward through the same motor equations.

The motor law is the model room's `MotorLaw`: m10 = N tau_m - L, with Coulomb friction
smoothed to c tanh(w / w_s) at the shaft speed scale w_s (simulate.coulomb_speed, default
0.01 rad/s) so that the fixed-step integrator sees a continuous right-hand side. The shaft
torque is the controller's joint-side command tau_cmd / N, clipped at the law's torque limit
at the present shaft speed.

The plant equation ID(alpha, dalpha, ddalpha) = m10 is affine in ddalpha (and so is dw10), so
the accelerations follow from one 3 x 3 solve: (M + N^2 J P) ddalpha = drive - bias, with P the
Jacobian of dw10 in ddalpha.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..model import Model, MotorLaw, inverse_3x3_rows


def _motion_symbols(model: Model):
    """SX symbols and the model's evaluation expressed in them (inlined)."""
    alpha, dalpha, ddalpha = (ca.SX.sym(n, 3) for n in ("alpha", "dalpha", "ddalpha"))
    out = model.evaluation_function().call({"alpha": alpha, "dalpha": dalpha, "ddalpha": ddalpha})
    return alpha, dalpha, ddalpha, out


class Plant:
    """The closed chain of `model` driven by motors `params`, as CasADi Functions."""

    def __init__(self, model: Model, params: MotorLaw, coulomb_speed: float):
        self.model, self.params, self.coulomb_speed = model, params, coulomb_speed
        alpha, dalpha, ddalpha, out = _motion_symbols(model)
        w10, dw10 = out["dphi"][0::3], out["ddphi"][0::3]
        # N tau_m = m10 + motor losses: affine in ddalpha, A ddalpha + bias
        need = out["tau"] + params.losses(w10, dw10, coulomb_speed)
        a_mat = ca.jacobian(need, ddalpha)
        bias = ca.substitute(need, ddalpha, ca.SX.zeros(3))

        tau_cmd = ca.SX.sym("tau_cmd", 3)
        n = ca.DM(params.gear)
        limit = params.torque_limit(w10)
        shaft_cmd = tau_cmd / n
        tau_m = ca.fmin(ca.fmax(shaft_cmd, -limit), limit)
        ddalpha_sol = inverse_3x3_rows(a_mat) @ (n * tau_m - bias)
        m10 = ca.substitute(out["tau"], ddalpha, ddalpha_sol)
        saturated = ca.fabs(shaft_cmd) > limit
        x = ca.vertcat(alpha, dalpha)
        self.dynamics = ca.Function(
            "plant",
            [x, tau_cmd],
            ca.cse([ca.vertcat(dalpha, ddalpha_sol), m10, saturated, w10, n * tau_m]),
            ["x", "tau_cmd"],
            ["xdot", "m10", "saturated", "w10", "drive"],
        )
        self.motor_angles = ca.Function(
            "plant_motor_angles",
            [alpha],
            [model.inverse_kinematics_function().call({"alpha": alpha})["phi"][0::3]],
            ["alpha"],
            ["phi10"],
        )


def feedforward_function(model: Model, params: MotorLaw, coulomb_speed: float):
    """casadi.Function "feedforward": (alpha, dalpha, ddalpha) of the reference -> (tau_ff,
    phi10): the joint-side command under which the nominal motors make the nominal robot
    follow the reference (its torques m10 plus the motors' own losses), and the reference
    motor angles."""
    alpha, dalpha, ddalpha, out = _motion_symbols(model)
    w10, dw10 = out["dphi"][0::3], out["ddphi"][0::3]
    tau_ff = out["tau"] + params.losses(w10, dw10, coulomb_speed)
    return ca.Function(
        "feedforward",
        [alpha, dalpha, ddalpha],
        ca.cse([tau_ff, out["phi"][0::3]]),
        ["alpha", "dalpha", "ddalpha"],
        ["tau_ff", "phi10"],
    )


def motor_side_inertia(model: Model, params: MotorLaw, alpha) -> np.ndarray:
    """The diagonal of the inertia the motors see at rest at `alpha`, joint side [kg m^2]:
    tau = (M P^-1 + N^2 J) ddphi10 with P the Jacobian of the motor accelerations in ddalpha."""
    a, dalpha, ddalpha, out = _motion_symbols(model)
    f = ca.Function("p", [a, dalpha], [ca.jacobian(out["ddphi"][0::3], ddalpha)])
    m = np.asarray(model.mass_matrix_function()(alpha), float)
    p = np.asarray(f(alpha, np.zeros(3)), float)
    inertia = m @ np.linalg.inv(p)
    return np.diag(inertia) + params.gear**2 * params.rotor_inertia
