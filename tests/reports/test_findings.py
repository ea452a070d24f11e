"""The report explains every failing check behind its verdict, and its fixes are right: the
rating or gear ratio it names makes the check pass when put back into the config, and a
little less does not."""

from __future__ import annotations

import json
import re
import shutil

import numpy as np
import pytest

from agile_wrist.cli import main
from agile_wrist.config.motors import Motor
from agile_wrist.model import MotorLaw, rms
from agile_wrist.reports.findings import passing_gear_ratios

ROBOT = "robot: {}\n"
MOTION = "motion: {amplitude_deg: [5, 10, 15], period: 3.0, samples: 301}\n"


def run(tmp_path, text, name="out"):
    cfg = tmp_path / f"{name}.yaml"
    cfg.write_text(text)
    out = tmp_path / name
    code = main(["report", str(cfg), "--out", str(out), "--no-plots"])
    return code, json.loads((out / "report.json").read_text()), out


def numbers(text):
    return [float(x) for x in re.findall(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?", text)]


def test_every_failing_check_has_one_finding_with_when_and_a_fix(tmp_path):
    (tmp_path / "lib.yaml").write_text("hot: {gear_ratio: 1, rated_torque: 0.004}\n")
    text = (
        ROBOT
        + MOTION
        + "limits: {torque: [1, 1, 0.02], speed: [0.3, 30, 30], stall_torque: [1, 0.02, 1],"
        " no_load_speed: [30, 0.5, 30], min_conditioning: 0.6}\n"
        + "motors: {library: lib.yaml, A: {model: hot}}\n"
    )
    code, report, out = run(tmp_path, text)
    assert code == 1
    found = {(f["subject"], f["check"]) for f in report["findings"]}
    expected = {("motor A", "RMS torque"), ("motor C", "peak torque"), ("motor A", "speed")}
    expected |= {("motor B", "torque-speed envelope"), ("wrist", "singularity margin")}
    assert found == expected
    # every finding says when, what was found and what would fix it, on the page too
    page = (out / "report.html").read_text()
    for f in report["findings"]:
        assert f["fix"].endswith(".") and f["where"] and f["detail"]
        assert f["fix"].replace("&", "&amp;") in page.replace("&#x27;", "'")
    (heat,) = [f for f in report["findings"] if f["check"] == "RMS torque"]
    a = report["motors"]["A"]
    assert heat["where"] == "the whole motion"
    assert heat["value"] == a["rms_torque"] and heat["limit"] == 0.004
    share = numbers(heat["detail"].split(":")[1])[0]
    assert share == pytest.approx(100 * (a["rms_torque"] / 0.004) ** 2, rel=1e-3)
    (env,) = [f for f in report["findings"] if f["check"] == "torque-speed envelope"]
    assert "operating points outside" in env["detail"] and env["value"] > 1
    assert "None: every check" not in page


def test_feasible_report_has_no_findings(tmp_path):
    code, report, out = run(tmp_path, ROBOT + MOTION)
    assert code == 0 and report["findings"] == []
    assert "None: every check behind the verdict passes" in (out / "report.html").read_text()


def test_the_gear_ratio_it_names_passes_and_a_little_less_does_not(tmp_path):
    for name in ("staicu_report.yaml", "motor_library.yaml"):
        shutil.copy(f"configs/{name}", tmp_path / name)
    base = (tmp_path / "staicu_report.yaml").read_text()
    code, report, _ = run(tmp_path, base, "base")
    assert code == 1
    (f,) = report["findings"]
    assert (f["subject"], f["check"]) == ("motor C", "RMS torque")
    low = numbers(f["fix"].split("gear ratio")[1])[0]
    for factor, feasible in ((1.005, True), (0.995, False)):
        gear = low * factor
        text = base.replace(
            "C: {model: bldc-22-g5}", f"C: {{model: bldc-22-g5, gear_ratio: {gear!r}}}"
        )
        assert text != base
        _, again, _ = run(tmp_path, text, f"gear{factor}")
        assert again["motors"]["C"]["feasible"] is feasible, gear


def test_the_stall_torque_it_names_is_the_smallest_that_passes(tmp_path):
    limits = "limits: {{stall_torque: [1, 1, {s!r}], no_load_speed: [30, 30, 0.8]}}\n"
    code, report, _ = run(tmp_path, ROBOT + MOTION + limits.format(s=0.02), "tight")
    (f,) = report["findings"]
    need = numbers(f["fix"].split("at least")[1])[0]
    for factor, ok in ((1.001, True), (0.999, False)):
        _, again, _ = run(tmp_path, ROBOT + MOTION + limits.format(s=need * factor), f"s{factor}")
        assert again["feasible"] is ok


def test_passing_gear_ratios_brackets_the_boundary_of_every_rating():
    t = np.linspace(0, 2, 801)
    m10 = 0.5 * np.sin(np.pi * t)
    w10 = 2.0 * np.cos(np.pi * t)
    dw10 = -2.0 * np.pi * np.sin(np.pi * t)
    motor = Motor(gear_ratio=4.0, rotor_inertia=2e-4, peak_torque=0.1, max_speed=40.0)
    low, high = passing_gear_ratios(motor, m10, w10, dw10, t)

    def worst(n):
        tau, w = MotorLaw.of_motor(Motor(gear_ratio=n, rotor_inertia=2e-4)).shaft(m10, w10, dw10)
        return max(np.abs(tau).max() / 0.1, np.abs(w).max() / 40.0)

    assert worst(low) <= 1 < worst(low * 0.999) and worst(high) <= 1 < worst(high * 1.001)
    assert high == pytest.approx(20.0, rel=1e-3)  # the speed rating: 40 rad/s / 2 rad/s
    # RMS only, no rotor inertia: the shaft RMS is rms(m10) / n, so n >= rms(m10) / rating
    hot = Motor(gear_ratio=4.0, rated_torque=0.05)
    low, high = passing_gear_ratios(hot, m10, w10, dw10, t)
    assert low == pytest.approx(rms(t, m10) / 0.05, rel=1.1e-3) and low >= rms(t, m10) / 0.05
    assert high == pytest.approx(4.0 * 20)  # the end of the searched range
    stuck = Motor(gear_ratio=4.0, peak_torque=1e-9, coulomb_friction=1e-3)
    assert passing_gear_ratios(stuck, m10, w10, dw10, t) is None
