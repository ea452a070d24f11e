"""`agile-wrist report`: numbers against the model, violations where they are, motor formulas,
a standalone HTML, a JSON that validates, exit codes and bad input."""

from __future__ import annotations

import json
import re
from html.parser import HTMLParser
from importlib import resources

import numpy as np
import pytest
from scipy.optimize import brentq

from agile_wrist import load
from agile_wrist.cli import main
from agile_wrist.model import rms
from agile_wrist.motion import cosine_law

AMP = np.radians([5, 10, 15])
ROBOT = "robot: {}\n"
MOTION = "motion: {amplitude_deg: [5, 10, 15], period: 3.0, samples: 301}\n"


def run(tmp_path, text, *extra):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(text)
    out = tmp_path / "out"
    code = main(["report", str(cfg), "--out", str(out), *extra])
    report = (
        json.loads((out / "report.json").read_text()) if (out / "report.json").exists() else None
    )
    return code, out, report


@pytest.fixture(scope="module")
def paper_torques():
    m = cosine_law(np.linspace(0, 3, 301), AMP, 3.0)
    traj = load("configs/staicu_example.yaml").evaluate(m.t, m.alpha, m.dalpha, m.ddalpha)
    return traj


def test_peaks_and_rms_match_inverse_dynamics(tmp_path, paper_torques):
    limits = "limits: {torque: [1, 1, 1], speed: [30, 30, 30]}\n"
    code, out, report = run(tmp_path, ROBOT + MOTION + limits, "--refine", "1", "--no-plots")
    assert code == 0 and report["feasible"] is True
    for i, leg in enumerate("ABC"):
        motor = report["motors"][leg]
        # (the example's theta_deg literal and asin(1/sqrt(3)) differ in the last bit)
        assert motor["peak_torque"] == pytest.approx(
            np.abs(paper_torques.tau[:, i]).max(), rel=1e-14
        )
        assert motor["rms_torque"] == pytest.approx(
            rms(paper_torques.t, paper_torques.tau[:, i]), rel=1e-15
        )
        assert motor["peak_speed"] == pytest.approx(
            np.abs(paper_torques.motor_speed[:, i]).max(), rel=1e-14
        )
        assert motor["torque_limit"] == 1 and motor["violations"] == []
        assert motor["margins_pct"]["torque"] == pytest.approx(100 * (1 - motor["peak_torque"]))
    assert report["torque_basis"].startswith("joint torque")


def test_limit_just_below_peak_is_a_violation_of_the_right_motor_and_interval(tmp_path):
    model = load("configs/staicu_example.yaml")
    f = model.inverse_dynamics_function()

    def torque_c(t):
        m = cosine_law(np.array([t]), AMP, 3.0)
        return float(f(m.alpha[0], m.dalpha[0], m.ddalpha[0])[2])

    peak = torque_c(1.5)  # motor C peaks at the middle of the symmetric motion
    limit = 0.99 * peak
    t0 = brentq(lambda t: torque_c(t) - limit, 1.0, 1.5, xtol=1e-14)
    t1 = brentq(lambda t: torque_c(t) - limit, 1.5, 2.0, xtol=1e-14)
    limits = f"limits: {{torque: [1, 1, {limit!r}]}}\n"
    code, out, report = run(tmp_path, ROBOT + MOTION + limits)
    assert code == 1 and report["feasible"] is False
    assert report["motors"]["A"]["violations"] == [] and report["motors"]["B"]["violations"] == []
    ((start, end),) = report["motors"]["C"]["violations"]
    assert start == pytest.approx(t0, abs=1e-4) and end == pytest.approx(t1, abs=1e-4)
    (detail,) = report["motors"]["C"]["violation_details"]
    assert detail["limit"] == "peak torque" and detail["worst"] == pytest.approx(peak, rel=1e-9)
    assert detail["worst_time"] == pytest.approx(1.5, abs=1e-12)
    assert detail["unit"] == "N m"
    assert report["motors"]["C"]["margins_pct"]["torque"] == pytest.approx(100 * (1 - 1 / 0.99))
    assert "motor C: peak torque exceeded" in report["verdict"]
    assert f"(worst {peak:.4g} N m at t = 1.5 s)" in report["verdict"]  # a number has a unit


def test_friction_and_rotor_inertia_add_what_their_formulas_give(tmp_path, paper_torques):
    n, j, b, c = 12.0, 3e-6, 2e-5, 4e-4
    motors = (
        f"motors:\n  A: {{gear_ratio: {n}}}\n  B: {{gear_ratio: {n}, rotor_inertia: {j}}}\n"
        f"  C: {{gear_ratio: {n}, viscous_friction: {b}, coulomb_friction: {c}}}\n"
    )
    code, out, report = run(tmp_path, ROBOT + MOTION + motors, "--refine", "1")
    assert code == 0
    tau, w = paper_torques.tau, paper_torques.motor_speed
    # gear only: the torque divides by N, the speed multiplies
    assert report["motors"]["A"]["peak_torque"] == pytest.approx(
        np.abs(tau[:, 0]).max() / n, rel=1e-14
    )
    assert report["motors"]["A"]["peak_speed"] == pytest.approx(
        np.abs(w[:, 0]).max() * n, rel=1e-14
    )
    # rotor inertia: + J N dw10/dt, with dw10/dt checked against differences of w10
    dw = np.gradient(w[:, 1], paper_torques.t, edge_order=2)
    expected_b = tau[:, 1] / n + j * n * dw
    assert report["motors"]["B"]["peak_torque"] == pytest.approx(np.abs(expected_b).max(), rel=1e-4)
    # friction: + b N w10 + c sign(w10)
    expected_c = tau[:, 2] / n + b * n * w[:, 2] + c * np.sign(w[:, 2])
    assert report["motors"]["C"]["peak_torque"] == pytest.approx(
        np.abs(expected_c).max(), rel=1e-13
    )
    assert report["motors"]["C"]["rms_torque"] == pytest.approx(
        rms(paper_torques.t, expected_c), rel=1e-13
    )
    assert report["torque_basis"].startswith("motor shaft")


def test_motor_shaft_formula_term_by_term():
    from agile_wrist.config import Motor
    from agile_wrist.model import MotorLaw

    m10, w10, dw10 = np.array([0.1, -0.2]), np.array([2.0, -3.0]), np.array([5.0, 7.0])
    base = Motor(gear_ratio=10)
    for motor, extra in [
        (Motor(gear_ratio=10, rotor_inertia=1e-5), 1e-5 * 10 * dw10),
        (Motor(gear_ratio=10, viscous_friction=1e-4), 1e-4 * 10 * w10),
        (Motor(gear_ratio=10, coulomb_friction=3e-3), 3e-3 * np.sign(w10)),
    ]:
        tau, speed = MotorLaw.of_motor(motor).shaft(m10, w10, dw10)
        base_tau = MotorLaw.of_motor(base).shaft(m10, w10, dw10)[0]
        assert np.allclose(tau - base_tau, extra, rtol=1e-14, atol=0)
        assert np.array_equal(speed, 10 * w10)


def test_rms_rating_and_motor_library(tmp_path):
    (tmp_path / "lib.yaml").write_text(
        "small: {gear_ratio: 1, peak_torque: 1.0, rated_torque: 0.05, max_speed: 10}\n"
        "big: {peak_torque: 2.0, rated_torque: 1.0}\n"
    )
    text = (
        ROBOT
        + MOTION
        + ("motors:\n  library: lib.yaml\n  default: {model: big}\n  C: {model: small}\n")
    )
    code, out, report = run(tmp_path, text)
    assert code == 1
    c = report["motors"]["C"]
    assert c["motor"] == "small" and c["rated_torque"] == 0.05 and c["feasible"] is False
    assert c["rms_torque"] > 0.05 and c["margins_pct"]["rms"] < 0
    assert report["motors"]["A"]["motor"] == "big" and report["motors"]["A"]["feasible"]
    assert any("RMS torque" in r for r in report["reasons"])


class _Resources(HTMLParser):
    def __init__(self):
        super().__init__()
        self.urls, self.tags = [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        for name, value in attrs:
            if name in ("src", "href", "data") and value:
                self.urls.append(value)


def test_html_is_standalone_and_json_validates(tmp_path):
    jsonschema = pytest.importorskip("jsonschema")
    limits = (
        "limits: {torque: [0.1, 0.1, 0.1], speed: [30, 30, 30], "
        "stall_torque: [0.3, 0.3, 0.3], no_load_speed: [5, 5, 5]}\n"
    )
    code, out, report = run(tmp_path, ROBOT + MOTION + limits, "--pdf")
    assert code == 1
    text = (out / "report.html").read_text()
    parser = _Resources()
    parser.feed(text)
    assert parser.urls and all(u.startswith("data:image/png;base64,") for u in parser.urls)
    assert "script" not in parser.tags and "link" not in parser.tags
    assert not re.search(r"url\(", text)
    assert text.index("NOT FEASIBLE") < text.index("<h2>Motors</h2>") < text.index("<img")
    assert len(parser.urls) == 4  # torque, speed, torque-speed plane, margin timeline
    assert (out / "report.pdf").read_bytes().startswith(b"%PDF")
    schema = json.loads(
        resources.files("agile_wrist.reports").joinpath("report_schema.json").read_text()
    )
    jsonschema.validate(report, schema)
    assert report["motors"]["C"]["margins_pct"]["envelope"] is not None


def test_report_on_an_optimize_trajectory_is_feasible(tmp_path):
    cfg = tmp_path / "task.yaml"
    cfg.write_text(
        json.dumps(
            {
                "robot": {},
                "task": {"objective": "min_time", "goal": {"euler_deg": [10, 20, 30]}},
                "limits": {"torque": [0.5, 0.5, 0.5], "speed": [30, 30, 30]},
                "solver": {"nodes": 20},
            }
        )
    )
    assert main(["optimize", str(cfg), "--out", str(tmp_path / "opt"), "-q", "--no-plots"]) == 0
    code = main(
        [
            "report",
            str(cfg),
            "--trajectory",
            str(tmp_path / "opt" / "trajectory.csv"),
            "--out",
            str(tmp_path / "rep"),
            "--no-plots",
        ]
    )
    report = json.loads((tmp_path / "rep" / "report.json").read_text())
    assert code == 0, report["reasons"]
    # bang-bang: the motors use their torque limit almost fully
    assert min(report["motors"][m]["margins_pct"]["torque"] for m in "ABC") < 0.5
    assert report["source"]["rows"] == 20 * 8 + 1 and report["samples"] == 20 * 8 * 4 + 1


BAD = [
    (ROBOT + MOTION + "motors: {A: {rotor_inertia: -1e-6}}\n", "motors.A.rotor_inertia"),
    (ROBOT + MOTION + "motors: {A: {stall_torque: 1}}\n", "motors.A.no_load_speed"),
    (ROBOT + MOTION + "motors: {A: {gear: 5}}\n", "motors.A.gear"),
    (ROBOT + MOTION + "motors: {A: {model: nope}}\n", "motors.A.model"),
    (ROBOT + MOTION + "motors: {library: missing.yaml}\n", "motors.library"),
    (ROBOT + "limits: {torque: [1, 1, 1]}\n", "motion"),
]


@pytest.mark.parametrize("text, key", BAD)
def test_bad_motor_input_is_exit_2_and_writes_nothing(tmp_path, capsys, text, key):
    code, out, report = run(tmp_path, text)
    assert code == 2
    assert key in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize(
    "csv, fragment",
    [
        ("t,alpha1,alpha2\n0,0,0\n1,0,0\n", "missing column"),
        ("t,alpha1,alpha2,alpha3\n0,0,0,0\n0.5,nan,0,0\n1,0,0,0\n", "finite"),
        ("t,alpha1,alpha2,alpha3\n0,0,0,0\n0.5,0,0,0\n0.5,0,0,0\n", "does not increase"),
        ("t,alpha1,alpha2,alpha3\n0,0,0,0\n0.5,0,0,0\n0.5000000000001,0,0,0\n", "after the row"),
    ],
)
def test_bad_trajectory_file_is_exit_2(tmp_path, capsys, csv, fragment):
    (tmp_path / "traj.csv").write_text(csv)
    (tmp_path / "c.yaml").write_text(ROBOT)
    code = main(
        [
            "report",
            str(tmp_path / "c.yaml"),
            "--trajectory",
            str(tmp_path / "traj.csv"),
            "--out",
            str(tmp_path / "out"),
        ]
    )
    assert code == 2
    err = capsys.readouterr().err
    assert fragment in err and "traj.csv" in err
    assert "np.float64" not in err  # values as a person writes them
    assert not (tmp_path / "out").exists()
