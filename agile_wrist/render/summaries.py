"""The text the command line prints on stdout: one summary per kind of result, for a person
to read (`summary(result)`)."""

from __future__ import annotations

from functools import singledispatch

import numpy as np

from ..model import Trajectory, rms
from ..optimal import OptimizationResult
from ..reports import ReportData
from ..sweeps import SweepResult
from ..tools import PointKind, WorkspaceMap, solutions_table
from ..usecases import (
    AnimateResult,
    CodegenResult,
    CommandResult,
    ExportResult,
    FkResult,
    IdentifyResult,
    OptimizeResult,
    ReportResult,
    SimulateResult,
    SweepRunResult,
    TorquesResult,
    TrackingResult,
    WorkspaceResult,
)


def torques_summary(traj: Trajectory, source: str, elapsed: float, leg_names) -> str:
    """Peak and RMS torque and peak speed per motor, the closure residual and conditioning."""
    t = traj.t
    peak_i = np.argmax(np.abs(traj.tau), axis=0)
    tau_rms = rms(t, traj.tau)
    speed = np.abs(traj.motor_speed)
    lines = [
        f"agile-wrist torques: {source}: {t.size} samples, t = {t[0]:g} .. {t[-1]:g} s "
        f"(model evaluated in {elapsed * 1e3:.1f} ms)",
        "",
        f"{'motor':<6}{'peak |m10| [N m]':>18}{'at t [s]':>10}{'RMS m10 [N m]':>15}"
        f"{'peak |w10| [rad/s]':>20}",
    ]
    for i, leg in enumerate(leg_names):
        lines.append(
            f"{leg:<6}{abs(traj.tau[peak_i[i], i]):>18.6g}{t[peak_i[i]]:>10.4g}"
            f"{tau_rms[i]:>15.6g}{speed[:, i].max():>20.6g}"
        )
    j = int(np.argmin(traj.conditioning))
    lines += [
        "",
        f"closure residual (eq. 5): max {traj.closure.max():.2g}; "
        f"wrist conditioning: min {traj.conditioning[j]:.3g} at t = {t[j]:.4g} s",
    ]
    return "\n".join(lines)


def optimize_summary(result: OptimizationResult, leg_names) -> str:
    """Status and message, solve statistics, per-motor peaks and the binding limits."""
    lines = [f"status: {result.status.value}: {result.message}"]
    if result.trajectory is not None:
        traj = result.trajectory
        how = (
            "by reachability (no Ipopt)"
            if result.ipopt_status == "reachability"
            else f"{result.iterations} Ipopt iterations"
        )
        lines.append(
            f"solve {result.solve_time_s:.3g} s (+ build {result.build_time_s:.3g} s), "
            f"{how}, {result.refinements} refinement(s), {traj.t.size} rows re-checked"
        )
        lines.append("")
        lines.append(
            f"{'motor':<6}{'peak |m10| [N m]':>18}{'RMS m10 [N m]':>15}{'peak |w10| [rad/s]':>20}"
        )
        tau_rms = rms(traj.t, traj.tau)
        for i, leg in enumerate(leg_names):
            lines.append(
                f"{leg:<6}{np.abs(traj.tau[:, i]).max():>18.6g}{tau_rms[i]:>15.6g}"
                f"{np.abs(traj.motor_speed[:, i]).max():>20.6g}"
            )
        if result.tracking is not None:
            m = result.tracking
            when = (
                f"from t = {m['acquisition_time_s']:.4g} s" if m["acquired"] else "never acquired"
            )
            lines.append("")
            lines.append(
                f"tracking: on target (< {m['tolerance_deg']:g} deg) {when}; after that max "
                f"{m['max_pointing_error_deg']:.4g} deg, RMS {m['rms_pointing_error_deg']:.4g} deg"
            )
        binding = result.binding()
        if binding:
            lines.append("")
            lines.append(
                "binding limits: "
                + ", ".join(
                    f"{b['label']} ({100 * b['time_share_at_limit']:.0f} % of the time)"
                    for b in binding
                )
            )
    return "\n".join(lines)


def report_summary(data: ReportData) -> str:
    """The verdict, then per motor: peak torque and speed against their limits, RMS against
    the rating."""
    lines = [data.verdict(), ""]
    lines.append(
        f"{'motor':<6}{'peak |torque|':>15}{'limit':>10}{'RMS':>12}{'rating':>10}"
        f"{'peak |speed|':>14}{'limit':>10}  verdict"
    )
    lines.append(
        f"{'':<6}{'[N m]':>15}{'[N m]':>10}{'[N m]':>12}{'[N m]':>10}{'[rad/s]':>14}{'[rad/s]':>10}"
    )

    def f(x):
        return "-" if x is None else f"{x:.4g}"

    for m in data.motors:
        lines.append(
            f"{m.name:<6}{m.peak_torque:>15.4g}{f(m.torque_limit):>10}"
            f"{m.rms_torque:>12.4g}{f(m.rated_torque):>10}{m.peak_speed:>14.4g}"
            f"{f(m.speed_limit):>10}  {'ok' if m.feasible else 'FAIL'}"
        )
    lines.append(f"torques: {data.torque_basis}; {data.t.size} instants checked")
    return "\n".join(lines)


def simulate_summary(result) -> str:
    """Status and message, the tracking errors, and per motor peak command, peak torque and
    time saturated."""
    j = result.to_json()
    lines = [
        f"status: {result.status.value}: {result.message}",
        f"simulated {j['sim_time_s']:.4g} s in {j['wall_time_s']:.3g} s "
        f"({j['realtime_factor']:.3g}x real time; {j['substeps']} RK4 steps per "
        f"{1e3 / j['control_rate']:.4g} ms control period)",
        f"pointing error: max {j['max_pointing_error_deg']:.4g} deg, RMS "
        f"{j['rms_pointing_error_deg']:.4g} deg; orientation error: max "
        f"{j['max_orientation_error_deg']:.4g} deg, final "
        f"{j['final_orientation_error_deg']:.4g} deg",
        "",
        f"{'motor':<6}{'peak |command| [N m]':>22}{'peak |torque| [N m]':>21}{'saturated [s]':>15}",
    ]
    sat = j["saturated_time_s"]
    for i, leg in enumerate(sat):
        lines.append(
            f"{leg:<6}{np.abs(result.tau_cmd[:, i]).max():>22.6g}"
            f"{np.abs(result.tau[:, i]).max():>21.6g}{sat[leg]:>15.4g}"
        )
    return "\n".join(lines)


def track_summary(result) -> str:
    """Acquisition and errors, then the re-planning times against the deadline."""
    j = result.to_json()
    when = (
        f"from t = {j['acquisition_time_s']:.4g} s"
        if j["acquisition_time_s"] is not None
        else "never acquired"
    )
    st = j["solve_time_s"]
    return "\n".join(
        [
            f"status: {j['status']}: {result.message}",
            f"on target (< {j['tracking']['tolerance_deg']:g} deg) {when}; after that max "
            f"{j['max_pointing_error_deg']:.4g} deg, RMS {j['rms_pointing_error_deg']:.4g} deg",
            f"{j['replans']} re-plans every {1e3 * j['interval']:.4g} ms over {j['horizon']} "
            f"nodes ({j['preview']} preview): solve p50 {1e3 * st['p50']:.3g} ms, p95 "
            f"{1e3 * st['p95']:.3g} ms, max {1e3 * st['max']:.3g} ms; {j['deadline_misses']} "
            f"deadline miss(es); {j['iterations']['mean']:.3g} iterations on average",
            f"latency {j['latency']}"
            + (
                " (idealised: the plan drove the plant at once, however long it took)"
                if j["idealised"]
                else " (each plan reached the plant when a controller would have it)"
            )
            + f"; re-plan {'compiled to C' if j['compiled_replan'] else 'on the CasADi VM'}, "
            f"{j['threads']} thread(s); {j['catch_up_replans']} catch-up(s), "
            f"{j['dropped_replans']} dropped, {j['skipped_replans']} skipped, "
            f"{j['rescued_replans']} Ipopt rescue(s)",
        ]
    )


def workspace_summary(
    ws: WorkspaceMap, source: str, tilt_max_deg: float, roll_deg, below=None, margin=None
) -> str:
    """How many orientations are reachable, serial and parallel singular, and how many break
    the config's own singularity margin; the conditioning."""
    kinds = ws.kind()
    text = (
        f"workspace of {source}: {kinds.size} orientations (tilt 0..{tilt_max_deg} "
        f"deg, rolls {list(roll_deg)} deg): {int(ws.reachable.sum())} reachable, "
        f"{int((kinds == PointKind.SERIAL.value).sum())} serial and "
        f"{int((kinds == PointKind.PARALLEL.value).sum())} parallel singular (measure "
        f"below 0.001); conditioning {ws.conditioning[ws.reachable].min():.3g} .. "
        f"{ws.conditioning.max():.3g}"
    )
    if margin:
        text += (
            f"; {int(np.sum(below))} of {int(ws.reachable.sum())} reachable below the config's "
            f"singularity margin (limits.min_conditioning {margin:g})"
        )
    return text


def sweep_summary(result: SweepResult) -> str:
    """The cases in the database by status, the best case per metric, the Pareto fronts."""
    counts = result.counts()
    lines = [
        f"sweep {result.spec.source}: {len(result.rows)} of {result.total} cases in the "
        f"database ({result.ran} run now on {result.workers} worker(s) in {result.wall_s:.3g} s"
        f"{', interrupted' if result.interrupted else ''})",
        "status: " + ", ".join(f"{k} {v}" for k, v in counts.items()),
    ]
    failed = result.failures()
    if failed:
        count, reason = result.most_common_failure()
        lines.append(
            f"{len(failed)} of {len(result.rows)} cases failed; the commonest reason "
            f"({count}): {reason[:300]}"
        )
    keys = list(result.spec.vary)
    for metric, row in result.best().items():
        where = ", ".join(f"{k} = {row[k]}" for k in keys)
        lines.append(f"best {metric}: {row[metric]:.6g} (case {row['case_id']}: {where})")
    for i, plot in enumerate(result.spec.plots):
        if plot.value is None:
            ids = ", ".join(str(r["case_id"]) for r in result.fronts.get(i, []))
            lines.append(f"Pareto front of {plot.y} over {plot.x} (both minimised): {ids}")
    return "\n".join(lines)


@singledispatch
def summary(result: CommandResult) -> str:
    """What the command prints on stdout for `result`."""
    return result.message


@summary.register
def _(result: TorquesResult) -> str:
    return torques_summary(result.trajectory, result.source, result.elapsed_s, result.leg_names)


@summary.register
def _(result: OptimizeResult) -> str:
    return optimize_summary(result.solution, result.leg_names)


@summary.register
def _(result: ReportResult) -> str:
    return "" if result.data.reason is not None else report_summary(result.data)


@summary.register
def _(result: SimulateResult) -> str:
    return simulate_summary(result.simulation)


@summary.register
def _(result: TrackingResult) -> str:
    return track_summary(result.tracking)


@summary.register
def _(result: WorkspaceResult) -> str:
    return workspace_summary(
        result.map,
        result.source,
        result.tilt_max_deg,
        result.roll_deg,
        result.below_margin(),
        result.min_conditioning,
    )


@summary.register
def _(result: SweepRunResult) -> str:
    return sweep_summary(result.sweep)


@summary.register
def _(result: FkResult) -> str:
    return solutions_table(result.motors, result.solutions)


@summary.register
def _(result: IdentifyResult) -> str:
    r = result.identification
    lines = [
        f"identified: {result.message}",
        f"estimate: {r.solver_status}",
        "",
        f"{'motor':<6}{'residual RMS [N m]':>20}{'drive RMS [N m]':>17}"
        f"{'held-out error':>16}{'prior error':>13}",
    ]
    val = r.validation.get("motors", {})
    for i, leg in enumerate("ABC"):
        v = val.get(leg)
        held = f"{100 * v['error_rms_relative']:.3g} %" if v else "-"
        prior = f"{100 * v['prior_error_rms_relative']:.3g} %" if v else "-"
        lines.append(
            f"{leg:<6}{r.residual_rms[i]:>20.4g}{r.drive_rms[i]:>17.4g}{held:>16}{prior:>13}"
        )
    return "\n".join(lines)


@summary.register
def _(result: CodegenResult) -> str:
    return result.message


@summary.register
def _(result: ExportResult) -> str:
    return f"wrote {result.out}: {result.message}"


@summary.register
def _(result: AnimateResult) -> str:
    return (
        f"wrote {result.out} ({len(result.frames)} frame(s), {result.size[0]}x{result.size[1]} px)"
    )
