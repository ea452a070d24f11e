"""Identification from the robot's own logs: the regressor from the same graph as the
torques, the base parameters, recovery from logs of a plant that differs from the config
(without noise, and with drive noise and a 16384-count encoder), physical consistency, the
command line and its bad input."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
import yaml

from agile_wrist.cli import main
from agile_wrist.config import IdentifySettings, load_config, parse_config
from agile_wrist.identification import identify, read_log, structural_base
from agile_wrist.identification.estimate import is_physical
from agile_wrist.identification.pipeline import samples_of
from agile_wrist.model import PARAMETER_NAMES, Model, MotorLaw, call_mapped, parameters
from agile_wrist.motion import csv_text
from agile_wrist.simulation import simulate

MOTORS = {
    "gear_ratio": 10,
    "rotor_inertia": 2e-6,
    "viscous_friction": 1e-5,
    "coulomb_friction": 1e-3,
}
PLANT_MOTORS = {
    "gear_ratio": 10,
    "rotor_inertia": 3e-6,
    "viscous_friction": 2e-5,
    "coulomb_friction": 2e-3,
}
DISTAL_A = {
    "mass": 0.13,
    "com": [0.025, -0.01, 0.05],
    "inertia": [[3.5e-4, 1e-5, -2e-5], [1e-5, 2.5e-4, 3e-5], [-2e-5, 3e-5, 1.2e-4]],
}


HEADER = "t,phi10_A,phi10_B,phi10_C,drive_A,drive_B,drive_C\n"


def fourier(seed: int, duration: float, rate: float = 1000.0) -> str:
    """A trajectory file: a sum of five harmonics per Euler angle, exact derivatives."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(duration * rate) + 1) / rate
    a, v, acc = (np.zeros((t.size, 3)) for _ in range(3))
    for j in range(3):
        for k in range(1, 6):
            c, s = rng.normal(scale=0.25 / k, size=2) / 3
            w = 4 * np.pi * k / 10.0
            a[:, j] += c * np.sin(w * t) + s * (np.cos(w * t) - 1)
            v[:, j] += c * w * np.cos(w * t) - s * w * np.sin(w * t)
            acc[:, j] += -c * w**2 * np.sin(w * t) - s * w**2 * np.cos(w * t)
    cols = ["t"] + [f"{n}{i}" for n in ("alpha", "dalpha", "ddalpha") for i in (1, 2, 3)]
    return csv_text(cols, np.column_stack([t, a, v, acc]))


def prior_data(asymmetric_data, **simulate_keys) -> dict:
    """The config (the prior) and, in simulate.plant, the robot as built: a heavier payload
    with its centre of mass moved, another distal link A, more friction on every motor."""
    data = asymmetric_data
    data["motors"] = {"default": dict(MOTORS)}
    data["motion"] = {"law": "cosine", "amplitude_deg": [5, 10, 15], "period": 3.0}
    payload = {**data["robot"]["payload"], "mass": 0.45, "com": [0.017, 0.02, 0.035]}
    plant = {
        "robot": {"payload": payload, "legs": {"A": {"distal": DISTAL_A}}},
        "motors": {"default": dict(PLANT_MOTORS)},
    }
    data["simulate"] = {"settle": 0.0, "plant": plant, "controller": {"bandwidth_hz": 10}}
    data["simulate"].update(simulate_keys)
    return data


def truth_of(data: dict) -> np.ndarray:
    truth = copy.deepcopy(data)
    truth["robot"]["payload"] = data["simulate"]["plant"]["robot"]["payload"]
    truth["robot"]["legs"]["A"] = {**truth["robot"]["legs"].get("A", {}), "distal": DISTAL_A}
    truth["motors"] = data["simulate"]["plant"]["motors"]
    cfg = parse_config(truth)
    return parameters(Model(cfg.robot).bodies, MotorLaw.of(cfg.motors, cfg.limits))


def write_logs(folder, data, duration, seeds=(0, 1)):
    cfg = parse_config(data, require_motion=True)
    paths = []
    for seed in seeds:
        motion = folder / f"motion{seed}.csv"
        motion.write_text(fourier(seed, duration))
        result = simulate(cfg, motion)
        assert result.ok
        path = folder / f"log{seed}.csv"
        path.write_text(csv_text(*result.table()))
        paths.append(path)
    return cfg, paths


# -- the regressor -----------------------------------------------------------------------
@pytest.mark.parametrize("which", ["paper", "asymmetric"])
def test_the_regressor_times_the_parameters_is_the_drive(which, asymmetric_data, rng):
    data = asymmetric_data if which == "asymmetric" else {"robot": {}}
    data["motors"] = {"default": dict(MOTORS)}
    cfg = parse_config(data)
    model, law = Model(cfg.robot), MotorLaw.of(cfg.motors, cfg.limits)
    y_fun = model.regressor_function(law.gear, 1e-2)
    assert y_fun.size_out(0) == (3, len(PARAMETER_NAMES)) == (3, 72)
    pi = parameters(model.bodies, law)
    ev = model.evaluation_function()
    for _ in range(6):
        a, v, acc = rng.normal(scale=0.3, size=3), rng.normal(size=3), rng.normal(size=3)
        out = ev.call({"alpha": a, "dalpha": v, "ddalpha": acc})
        w10 = np.asarray(out["dphi"]).ravel()[0::3]
        dw10 = np.asarray(out["ddphi"]).ravel()[0::3]
        drive = np.asarray(out["tau"]).ravel() + law.losses(w10, dw10, 1e-2)
        got = np.asarray(y_fun(a, v, acc)) @ pi
        assert np.abs(got - drive).max() <= 1e-12 * np.abs(drive).max()


@pytest.mark.parametrize("which", ["paper", "asymmetric"])
def test_base_parameters_reproduce_the_drive_and_their_count_is_stable(which, asymmetric_data):
    data = asymmetric_data if which == "asymmetric" else {"robot": {}}
    data["motors"] = {"default": dict(MOTORS)}
    cfg = parse_config(data)
    model, law = Model(cfg.robot), MotorLaw.of(cfg.motors, cfg.limits)
    y_fun = model.regressor_function(law.gear, 1e-2)
    columns = np.arange(72)
    counts = {structural_base(model, y_fun, columns, seed=s).count for s in (1, 2, 3)}
    assert counts == {39}
    base = structural_base(model, y_fun, columns, seed=4)
    rng = np.random.default_rng(9)
    n = 50
    y = call_mapped(y_fun, *(rng.normal(scale=0.3, size=(n, 3)) for _ in range(3)))["Y"]
    y = y.reshape(3, n, 72).transpose(1, 0, 2).reshape(3 * n, 72)
    pi = parameters(model.bodies, law)
    assert np.abs(base.columns(y) @ base.of(pi) - y @ pi).max() < 1e-12 * np.abs(y @ pi).max()
    # the platform with its payload is one body; the rotor inertia merges with the link's
    assert any("motor_A.armature" in name and "proximal_A.Izz" in name for name in base.names)
    assert "proximal_A.mz" in base.vanished  # a moment about z1 never sees m z


# -- recovery -----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def clean_logs(tmp_path_factory):
    """Logs without noise at 10 kHz (the feed-forward updated at 10 kHz): 3 s each."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from conftest import ASYMMETRIC

    folder = tmp_path_factory.mktemp("clean")
    data = prior_data(copy.deepcopy(ASYMMETRIC), feedforward_rate=10_000)
    cfg, paths = write_logs(folder, data, 3.0)
    return data, cfg, paths


def test_noise_free_logs_recover_the_plant(clean_logs):
    """Identification predicts the plant's drive on a held-out motion to 1e-6 of its RMS and
    recovers every base parameter by least squares to 3e-6 of the largest (measured 1.2e-7),
    the physically consistent estimate to 1e-6 (measured 3.4e-7; it was 4.3e-6 while each
    barrier problem stopped at an absolute Newton decrement of 1e-14, loose beside a data
    term of 3e-13 near the boundary where the default planar bodies sit). A log without
    noise needs no filter, and the default (cutoff_hz: auto) finds it has none."""
    data, cfg, (train, held_out) = clean_logs
    assert cfg.identify is None  # the defaults
    result = identify(cfg, [train], validate=held_out)
    assert {d.cutoff_hz for d, _ in result.fits} == {None}
    truth = truth_of(data)
    beta = result.beta(truth)
    assert np.abs(result.beta_ls - beta).max() < 3e-6 * np.abs(beta).max()
    assert np.abs(result.beta(result.estimate) - beta).max() < 1e-6 * np.abs(beta).max()
    for motor in result.validation["motors"].values():
        assert motor["error_rms_relative"] < 1e-6
        assert motor["prior_error_rms_relative"] > 0.2  # the plant differs from the config
    assert is_physical(result.estimate, result.masses)


def test_noisy_logs_meet_two_percent_on_a_held_out_motion(tmp_path, asymmetric_data):
    """Drive noise of 1 % of each motor's peak and a 16384-count encoder, the default filter:
    the held-out drive error is at most 2 % RMS per motor against the plant's true drive (the
    prior model's error beside it)."""
    data = prior_data(asymmetric_data)
    clean_cfg, (clean_train, clean_test) = write_logs(tmp_path, data, 6.0)
    peaks = np.abs(read_log(clean_train).drive).max(axis=0)
    noisy = copy.deepcopy(data)
    noisy["simulate"].update(
        noise={"drive": (0.01 * peaks).tolist(), "seed": 5}, encoder_counts=16384
    )
    (tmp_path / "noisy").mkdir()
    cfg, (train,) = write_logs(tmp_path / "noisy", noisy, 6.0, seeds=(0,))
    result = identify(cfg, [train])
    assert [d.cutoff_hz for d, _ in result.fits] == [20.0]  # auto: the encoder's noise seen
    model = Model(cfg.robot)
    law = MotorLaw.of(cfg.motors, cfg.limits)
    held = samples_of(
        read_log(clean_test), model, None, model.regressor_function(law.gear, 1e-2), law.gear, 1e-2
    )
    rms = np.sqrt((held.drive**2).mean(axis=0))
    error = np.sqrt((((held.y @ result.estimate).reshape(-1, 3) - held.drive) ** 2).mean(axis=0))
    prior = np.sqrt((((held.y @ result.prior).reshape(-1, 3) - held.drive) ** 2).mean(axis=0))
    assert (error / rms < 0.02).all(), error / rms
    assert (prior / rms > 0.2).all()
    assert is_physical(result.estimate, result.masses)


def test_least_squares_alone_can_be_unphysical_the_estimate_never_is(clean_logs, tmp_path):
    """The platform and payload estimated alone: least squares (the base parameters, the rest
    at the config's values and masses) gives a platform whose pseudo-inertia is not positive
    semi-definite (the payload is 50 % heavier than the config says); the consistent estimate
    is physical, and the config written from it loads."""
    data, cfg, (train, _) = clean_logs
    settings = IdentifySettings(bodies=("platform",), motor_terms=(), cutoff_hz=None)
    result = identify(cfg, [train], settings=settings)
    free = np.flatnonzero(result.estimated)
    ls = result.prior.copy()
    dependent = free[result.base.dependent]
    ls[free[result.base.independent]] = result.beta_ls - result.base.K @ ls[dependent]
    assert not is_physical(ls, result.prior_masses)
    assert is_physical(result.estimate, result.masses)
    assert result.masses[-1] > result.prior_masses[-1]  # the mass moved as far as needed
    from agile_wrist.identification import identified_config

    path = tmp_path / "identified.yaml"
    path.write_text(yaml.safe_dump(identified_config(data, cfg, result)))
    assert load_config(path).robot.platform.mass == pytest.approx(result.masses[-1])


def _slow_sine(duration: float, rate: float = 1000.0) -> str:
    """A poor excitation on purpose: one slow sinusoid, the same on every Euler angle but for
    its amplitude (accelerations and velocities in fixed ratios: the columns of the
    regressor nearly dependent)."""
    t = np.arange(int(duration * rate) + 1) / rate
    w, amp = 2 * np.pi * 0.5, np.array([0.1, 0.08, 0.12])
    a, v = amp * np.sin(w * t)[:, None], amp * w * np.cos(w * t)[:, None]
    cols = ["t"] + [f"{n}{i}" for n in ("alpha", "dalpha", "ddalpha") for i in (1, 2, 3)]
    return csv_text(cols, np.column_stack([t, a, v, -(w**2) * a]))


def _least_squares_bodies(result) -> np.ndarray:
    """Each body's smallest pseudo-inertia eigenvalue over its largest entry, of the least-
    squares estimate completed with the prior (negative: not physical)."""
    from agile_wrist.identification.estimate import pseudo_inertia

    free = np.flatnonzero(result.estimated)
    ls = result.prior.copy()
    ls[free[result.base.independent]] = (
        result.beta_ls - result.base.K @ ls[free[result.base.dependent]]
    )
    out = []
    for i, mass in enumerate(result.prior_masses):
        p4 = pseudo_inertia(ls[9 * i : 9 * (i + 1)], mass)
        out.append(np.linalg.eigvalsh(p4).min() / np.abs(p4).max())
    return np.array(out)


def test_a_poor_excitation_makes_least_squares_unphysical_never_the_estimate(
    tmp_path, asymmetric_data
):
    """Drive noise and a 16384-count encoder, every body estimated. From the good excitation
    (five harmonics), least squares leaves the physical set by 0.03-3.4 % (the default bodies
    are planar: on its boundary, where noise pushes either way); from one slow sinusoid
    (condition number 50 times worse) by 3-105 %, 30 times further. The consistent estimate is
    physical from both, and the config written from the poor one loads."""
    from agile_wrist.identification import identified_config

    data = prior_data(asymmetric_data)
    data["simulate"].update(noise={"drive": [0.002] * 3, "seed": 3}, encoder_counts=16384)
    cfg = parse_config(data, require_motion=True)
    found = {}
    for name, motion in (("good", fourier(0, 4.0)), ("poor", _slow_sine(4.0))):
        (tmp_path / f"{name}.csv").write_text(motion)
        run = simulate(cfg, tmp_path / f"{name}.csv")
        assert run.ok
        (tmp_path / f"{name}_log.csv").write_text(csv_text(*run.table()))
        found[name] = identify(cfg, [tmp_path / f"{name}_log.csv"])
    good, poor = (_least_squares_bodies(found[k]) for k in ("good", "poor"))
    assert found["poor"].condition_number > 20 * found["good"].condition_number
    assert poor.min() < -0.3 and poor.min() < 10 * good.min()
    for result in found.values():
        assert is_physical(result.estimate, result.masses)
    path = tmp_path / "identified.yaml"
    path.write_text(yaml.safe_dump(identified_config(data, cfg, found["poor"])))
    assert load_config(path).robot.platform.mass == pytest.approx(found["poor"].masses[-1])


# -- the command line ---------------------------------------------------------------------
def test_identify_cli_writes_a_config_every_command_loads(clean_logs, tmp_path, capsys):
    data, cfg, (train, held_out) = clean_logs
    prior = tmp_path / "prior.yaml"
    prior.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    args = ["identify", str(prior), "--log", str(train), "--validate", str(held_out)]
    assert main(args + ["--out", str(out), "-q"]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        "drive_fit.png",
        "identification.json",
        "identified.yaml",
        "parameters.png",
        "residuals.png",
    ]
    report = json.loads((out / "identification.json").read_text())
    assert len(report["base_parameters"]) == 39 and report["regressor_condition_number"] > 1
    assert set(report["validation"]["motors"]) == {"A", "B", "C"}
    identified = load_config(out / "identified.yaml")
    c = identified.motors.entries[2]
    assert c.coulomb_friction == pytest.approx(PLANT_MOTORS["coulomb_friction"], rel=1e-3)
    assert c.viscous_friction == pytest.approx(PLANT_MOTORS["viscous_friction"], rel=1e-3)
    assert main(["torques", str(out / "identified.yaml"), "--out", str(tmp_path / "t"), "-q"]) == 0
    capsys.readouterr()


def test_a_rest_pose_log_exits_1_and_names_the_parameters(tmp_path, capsys):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("robot: {}\n")
    log = tmp_path / "rest.csv"
    rows = ["t,phi10_A,phi10_B,phi10_C,drive_A,drive_B,drive_C"]
    rows += [f"{k / 1000},0,0,0,0.01,0.02,0.03" for k in range(3000)]
    log.write_text("\n".join(rows) + "\n")
    out = tmp_path / "out"
    assert main(["identify", str(cfg), "--log", str(log), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "not identifiable" in err and "base parameters" in err and "excitation" in err
    assert not out.exists()


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("t,phi10_A,phi10_B,phi10_C,drive_A,drive_B,drive_C\n0,0,0,0,nan,0,0\n", "drive_A, row 2"),
        (
            "t,phi10_A,phi10_B,phi10_C,drive_A,drive_B,drive_C\n0,0,0,0,0,0,0\n0,0,0,0,0,0,0\n",
            "does not increase",
        ),
        ("t,phi10_A,phi10_B,drive_A,drive_B,drive_C\n0,0,0,0,0,0\n", "phi10_C"),
        ("time,phi10_A,phi10_B,phi10_C,drive_A,drive_B,drive_C\n0,0,0,0,0,0,0\n", "column t"),
        (
            "t,phi10_A,phi10_B,phi10_C,drive_A,drive_B,drive_C\n0,0,0,0,0,0,0\n0.001,0,0,0,0,0,0\n",
            "fewer samples",
        ),
        ("t,phi10_A,phi10_B,phi10_C,drive_A,drive_B,drive_C\n0,0,0,0,x,0,0\n", "expected a number"),
    ],
)
def test_bad_logs_exit_2_name_the_column_or_row_and_write_nothing(tmp_path, capsys, text, needle):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("robot: {}\n")
    log = tmp_path / "log.csv"
    log.write_text(text)
    out = tmp_path / "out"
    assert main(["identify", str(cfg), "--log", str(log), "--out", str(out)]) == 2
    assert needle in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize(
    ("section", "needle"),
    [
        ("identify: {bodies: [wheel]}\n", "identify.bodies"),
        ("identify: {motor_terms: [stiction]}\n", "identify.motor_terms"),
        ("identify: {cutoff_hz: -1}\n", "identify.cutoff_hz"),
        ("identify: {weight: 1}\n", "identify.weight"),
        ("simulate: {noise: {drive: -1}}\n", "simulate.noise.drive"),
        ("simulate: {noise: {drive: [1, 2]}}\n", "simulate.noise.drive"),
    ],
)
def test_bad_identify_and_noise_sections_exit_2(tmp_path, capsys, section, needle):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("robot: {}\nmotion: {amplitude_deg: [1, 1, 1]}\n" + section)
    log = tmp_path / "log.csv"
    log.write_text("t,phi10_A,phi10_B,phi10_C,drive_A,drive_B,drive_C\n0,0,0,0,0,0,0\n")
    command = "simulate" if section.startswith("simulate") else "identify"
    extra = [] if command == "simulate" else ["--log", str(log)]
    assert main([command, str(cfg), *extra, "--out", str(tmp_path / "out")]) == 2
    assert needle in capsys.readouterr().err


def test_a_mujoco_log_gives_the_base_parameters_of_the_projects_own_log(tmp_path, asymmetric_data):
    """An engine nobody here wrote: MuJoCo's forward simulation of the exported plant (rotor
    inertia as armature, viscous friction as damping; no Coulomb friction, which MuJoCo
    models otherwise), driven at 1 kHz by the commands of the project's own run plus PD on
    its drift from that run, logged as a controller would, gives the same base parameters as
    the project's own log."""
    mujoco = pytest.importorskip("mujoco")
    from agile_wrist.tools import mjcf

    data = prior_data(asymmetric_data)
    for motors in (data["motors"], data["simulate"]["plant"]["motors"]):
        motors["default"]["coulomb_friction"] = 0.0
    cfg, (own,) = write_logs(tmp_path, data, 4.0, seeds=(0,))
    rows = np.loadtxt(own, delimiter=",", skiprows=1)
    header = own.read_text().splitlines()[0].split(",")
    col = {name: i for i, name in enumerate(header)}
    t = rows[:, col["t"]]
    commands = rows[:, [col[f"tau_cmd_{x}"] for x in "ABC"]]
    xml = mjcf(cfg.plant_robot, cfg.limits, cfg.plant_motors, timestep=cfg.simulate.step)
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    motors = [m.joint(f"phi10_{x}").qposadr[0] for x in "ABC"]
    plant = Model(cfg.plant_robot)
    start = plant.evaluate(t[:1], rows[:1, 1:4], rows[:1, 4:7], np.zeros((1, 3)))
    names = [m.joint(i).name for i in range(m.njnt)]
    where = {
        f"phi{k}_{leg}": 3 * i + j
        for i, leg in enumerate("ABC")
        for j, k in enumerate(("10", "21", "32"))
    }
    sel = [where[n] for n in names]
    d.qpos[:], d.qvel[:] = start.phi[0, sel], start.dphi[0, sel]
    mujoco.mj_forward(m, d)
    # the project's commands, plus PD on MuJoCo's own drift from the project's motion (the
    # wrist is open-loop unstable): a closed loop in MuJoCo, logged as a controller would
    phi_ref = rows[:, [col[f"phi10_{x}"] for x in "ABC"]]
    w_ref = rows[:, [col[f"w10_{x}"] for x in "ABC"]]
    velocity = [m.joint(f"phi10_{x}").dofadr[0] for x in "ABC"]
    angles, drives = np.empty((t.size, 3)), np.empty((t.size, 3))
    for k in range(t.size):
        angles[k] = d.qpos[motors]
        drives[k] = (
            commands[k] + 2.0 * (phi_ref[k] - angles[k]) + 0.05 * (w_ref[k] - d.qvel[velocity])
        )
        d.ctrl[:] = drives[k]
        for _ in range(cfg.simulate.substeps):
            mujoco.mj_step(m, d)
    log = tmp_path / "mujoco.csv"
    cols = ["t"] + [f"phi10_{x}" for x in "ABC"] + [f"drive_{x}" for x in "ABC"]
    log.write_text(csv_text(cols, np.column_stack([t, angles, drives])))
    ours = identify(cfg, [own])
    theirs = identify(cfg, [log])
    scale = np.abs(ours.beta_ls).max()
    # neither log has noise, so the default (cutoff_hz: auto) filters neither, and the two
    # engines' integration of the motion's fast part shows: 1.5e-6 (3e-9 through the 20 Hz
    # filter, which removes that part from both)
    assert [d.cutoff_hz for d, _ in ours.fits + theirs.fits] == [None, None]
    assert np.abs(theirs.beta_ls - ours.beta_ls).max() < 5e-6 * scale
    truth = ours.beta(truth_of(data))
    assert np.abs(theirs.beta_ls - truth).max() < 1e-4 * scale


def test_an_optimised_excitation_conditions_the_regressor_ten_times_better(tmp_path):
    """task.objective: excitation: the Fourier motion keeps every limit on the dense re-check
    and its base regressor's condition number is at least 10x lower than that of the paper's
    cosine law scaled to the same peak torque."""
    from agile_wrist.identification import design_excitation
    from agile_wrist.identification.excitation import base_regressor, condition_number
    from agile_wrist.motion import cosine_law

    data = {
        "robot": {},
        "limits": {"torque": [0.3, 0.3, 0.3], "speed": [20, 20, 20], "min_conditioning": 0.1},
        "motors": {"default": dict(MOTORS)},
        "task": {"objective": "excitation", "period": 4.0, "harmonics": 3},
        "solver": {"nodes": 24, "refinements": 6},
    }
    cfg = parse_config(data)
    result = design_excitation(cfg)
    assert result.ok, result.message
    assert max(s.max_usage for s in result.usage) <= 1.01  # optimize's own acceptance
    traj = result.trajectory
    assert np.abs(traj.alpha[0]).max() < 1e-12 and np.abs(traj.dalpha[0]).max() < 1e-9
    peak = np.abs(traj.tau).max()
    model, law = Model(cfg.robot), MotorLaw.of(cfg.motors, cfg.limits)
    y_fun = model.regressor_function(law.gear, 1e-2)
    base = structural_base(model, y_fun, np.arange(72))
    t = np.linspace(0, 3.0, 301)

    def peak_of(scale):
        m = cosine_law(t, np.radians([5, 10, 15]) * scale, 3.0)
        traj = model.evaluate(t, m.alpha, m.dalpha, m.ddalpha, min_conditioning=0.0)
        return m, np.abs(traj.tau).max()

    lo, hi = 0.0, 4.0  # the cosine law's amplitude that gives the same peak torque
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if peak_of(mid)[1] < peak else (lo, mid)
    motion, torque = peak_of(0.5 * (lo + hi))
    assert torque == pytest.approx(peak, rel=1e-3)
    w = base_regressor(y_fun, base, np.arange(72), motion.alpha, motion.dalpha, motion.ddalpha)
    cosine = condition_number(w)
    assert 10 * result.objective_value <= cosine


def test_an_excitation_keeps_the_motors_shaft_ratings_as_the_report_checks_them(tmp_path):
    """Motors whose shaft ratings bind before the joint-side limits (peak 0.02 N m and rated
    0.01 N m RMS at a gear of 10, against 0.3 N m on the links; max_speed falls back to
    limits.speed, at the shaft as the report reads it): `optimize` designs the excitation
    within them, friction and rotor inertia included, and `report` on its trajectory.csv
    finds every motor feasible (exit 0). The default margin (task.margin, 10 %) leaves a tenth
    of every rating free for a robot as built that needs more: the nearest rating is at 85-90 %
    of its bound."""
    data = {
        "robot": {},
        "limits": {"torque": [0.3, 0.3, 0.3], "speed": [20, 20, 20], "min_conditioning": 0.1},
        "motors": {"default": dict(MOTORS, peak_torque=0.02, rated_torque=0.01)},
        "task": {"objective": "excitation", "period": 4.0, "harmonics": 3},
        "solver": {"nodes": 24, "refinements": 6},
    }
    cfg = tmp_path / "excitation.yaml"
    cfg.write_text(yaml.safe_dump(data))
    assert main(["optimize", "-q", str(cfg), "--out", str(tmp_path / "design")]) == 0
    solution = json.loads((tmp_path / "design" / "solution.json").read_text())
    shaft = {k: v for k, v in solution["limits"].items() if k.startswith("shaft_")}
    assert {"shaft_torque_A", "shaft_rms_B", "shaft_speed_C"} <= set(shaft)
    nearest = max(v["max_usage"] for v in shaft.values())
    assert 0.85 < nearest <= 0.9 * 1.01  # the ratings bind, a tenth short of their bounds
    assert "margin asked: 10 %" in solution["message"]
    trajectory = tmp_path / "design" / "trajectory.csv"
    out = tmp_path / "report"
    assert main(["report", str(cfg), "--trajectory", str(trajectory), "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["feasible"]
    for motor in report["motors"].values():
        assert motor["feasible"] and motor["gear_ratio"] == 10
        assert motor["peak_torque"] <= 0.02 * 0.91 and motor["rms_torque"] <= 0.01 * 0.91


def test_a_design_whose_motion_leaves_the_reachable_poses_is_pulled_towards_home():
    """Between its sample points a designed motion can leave the poses the legs reach (the
    dense re-check raises, naming the time and the leg); the next solve then starts from the
    coefficients scaled towards home until the whole motion is reachable again, never from
    a point where the model is undefined."""
    from agile_wrist.errors import MotionError
    from agile_wrist.identification import excitation as ex

    cfg = load_config("configs/identify_example.yaml")  # an asymmetric robot, 80/100 deg arcs
    setting = ex._Setting(Model(cfg.robot), None, None, None, None, ex._Shaft.of(cfg))
    x = np.random.default_rng(0).normal(size=18)  # radians: beyond the workspace at 0.76 s
    with pytest.raises(MotionError) as raised:
        ex._dense_check(setting, cfg.task, cfg.limits, x, 400)
    assert raised.value.leg in ("A", "B", "C") and raised.value.t is not None
    pulled = ex._pulled_home(setting, cfg.task, cfg.limits, x, 400)
    ex._dense_check(setting, cfg.task, cfg.limits, pulled, 400)  # reachable: does not raise
    ratio = pulled / x
    assert np.allclose(ratio, ratio[0]) and 0 < ratio[0] < 1  # the same motion, smaller
    if ratio[0] < 0.8 - 1e-12:  # no further than needed: one step less was not reachable
        with pytest.raises(MotionError):
            ex._dense_check(setting, cfg.task, cfg.limits, pulled / 0.8, 400)


def test_the_barrier_inverts_a_pseudo_inertia_on_the_edge_of_the_physical_set():
    """A planar link's pseudo-inertia near the end of the barrier path (one eigenvalue 1e-19
    of the largest: met in the identify example's loop): LU calls it singular, the barrier
    takes its inverse from the Cholesky factor."""
    from agile_wrist.identification.estimate import _cholesky_inverse

    j4 = np.array(
        [
            [
                0.00011026674660951177,
                -1.3257738808471817e-05,
                4.788670500586302e-05,
                0.025067280017387717,
            ],
            [
                -1.3257738808471817e-05,
                1.2984753457565392e-05,
                9.904278444920704e-05,
                -0.0019330828720207395,
            ],
            [
                4.788670500586302e-05,
                9.904278444920704e-05,
                0.000985011494667671,
                0.02083049447496471,
            ],
            [
                0.025067280017387717,
                -0.0019330828720207395,
                0.02083049447496471,
                5.801180551308609,
            ],
        ]
    )
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.inv(j4)
    chol, inv = _cholesky_inverse(j4)
    assert np.isfinite(inv).all() and np.allclose(inv, inv.T, rtol=1e-9)
    assert np.abs(chol @ chol.T - j4).max() <= 1e-15 * np.abs(j4).max()
    # on a well-conditioned body it is the inverse, to round-off
    body = np.array([[2.0, 0.3, 0.1, 0.2], [0.3, 1.5, 0.2, 0.1], [0.1, 0.2, 1.2, 0.3]])
    body = np.vstack([body, [0.2, 0.1, 0.3, 3.0]])
    _, inv_ok = _cholesky_inverse(body)
    assert np.abs(inv_ok - np.linalg.inv(body)).max() < 1e-14 * np.abs(inv_ok).max()
    assert _cholesky_inverse(np.diag([1.0, 1.0, 1.0, -1e-3])) is None  # outside the set


def test_the_example_loop_crosses_a_motors_seam_and_still_identifies(tmp_path):
    """The committed excitation of configs/identify_example.yaml turns motors A, B and C past
    +-pi, where their angles (principal values, as an absolute encoder gives them) jump by
    2 pi. The simulator's PD loop sees the angle between reference and plant, not a 2 pi
    error (which saturated all three motors for 4 ms and threw the plant 2.5 deg off), and
    identify unwraps the log: it fits it to the noise (1 mN m), not to 45 mN m."""
    trajectory = "results/identify_example/excitation/trajectory.csv"
    log = tmp_path / "log"
    argv = ["simulate", "-q", "--no-plots", "configs/identify_example.yaml"]
    assert main([*argv, "--trajectory", trajectory, "--out", str(log)]) == 0
    run = json.loads((log / "simulation.json").read_text())
    assert not any(run["saturated_time_s"].values())
    table = np.genfromtxt(log / "simulation.csv", delimiter=",", names=True)
    for leg in "ABC":
        phi, ref = table[f"phi10_{leg}"], table[f"phi10_ref_{leg}"]
        assert np.abs(np.diff(phi)).max() > 6.0  # the seam is crossed
        assert np.abs(np.angle(np.exp(1j * (phi - ref)))).max() < np.radians(1.0)
    out = tmp_path / "identified"
    argv = ["identify", "-q", "configs/identify_example.yaml", "--log", str(log / "simulation.csv")]
    assert main([*argv, "--out", str(out)]) == 0
    found = json.loads((out / "identification.json").read_text())
    assert max(found["residual_rms"].values()) < 3e-3


# a robot that reaches only part of the orientations within 20 deg of home (70 / 95 deg arcs)
PARTIAL_REACH = {
    "radius": 0.08,
    "theta_deg": 30.0,
    "delta_deg": 15.0,
    "beta_deg": 70.0,
    "gamma_deg": 95.0,
    "leg_azimuths_deg": [0.0, 125.0, -115.0],
}


def test_the_base_parameters_come_from_states_the_robot_reaches():
    """A robot that reaches about half of the random orientations the base parameters are
    drawn from (elsewhere its inverse kinematics has no real solution, and the model clamps
    it): the unreachable draws are drawn again, and its closed chain has the 39 base
    parameters of every Agile Wrist (12 before, their rank hidden by the clamped rows)."""
    from agile_wrist.model import call_mapped

    cfg = parse_config({"robot": PARTIAL_REACH, "motors": {"default": dict(MOTORS)}})
    model, law = Model(cfg.robot), MotorLaw.of(cfg.motors, cfg.limits)
    alpha = np.random.default_rng(7).uniform(-0.35, 0.35, size=(400, 3))
    reach = call_mapped(model.node_function(), alpha, np.zeros((400, 3)))["reach"].min(axis=0)
    assert 0.2 < (reach >= 0).mean() < 0.9  # the premise: part of the draws out of reach
    regressor = model.regressor_function(law.gear, 1e-2)
    assert structural_base(model, regressor, np.arange(72)).count == 39


def test_an_excitation_round_that_meets_the_workspace_edge_starts_again_nearer_home(
    monkeypatch,
):
    """Ipopt ends a refinement round with Invalid_Number_Detected where an iterate reaches
    the edge of the workspace (infinite derivatives there; met at 768 points on the robot
    above, after three rounds had solved): the design solves that round again from its start
    scaled towards home instead of failing. Reproduced on a real design: the first dense
    re-check made to ask for a refinement, the refinement's solve made to fail so."""
    from agile_wrist.identification import design_excitation
    from agile_wrist.identification import excitation as ex

    real_solve, real_worst, calls, checks = ex._Problem.solve, ex._Checked.worst, [], []

    def solve(self, x0):
        calls.append(np.array(x0))
        x, stats, elapsed = real_solve(self, x0)
        if len(calls) == 2:
            stats = dict(stats, success=False, return_status="Invalid_Number_Detected")
            x = np.full_like(x, np.nan)
        return x, stats, elapsed

    def worst(self):
        checks.append(1)
        return 1.5 if len(checks) == 1 else real_worst.fget(self)

    monkeypatch.setattr(ex._Problem, "solve", solve)
    monkeypatch.setattr(ex._Checked, "worst", property(worst))
    data = {
        "robot": {},
        "limits": {"torque": [0.3, 0.3, 0.3], "speed": [20, 20, 20], "min_conditioning": 0.1},
        "task": {"objective": "excitation", "period": 3.0, "harmonics": 2},
        "solver": {"nodes": 24, "refinements": 6},
    }
    result = design_excitation(parse_config(data))
    assert len(calls) >= 3, "the design stopped at the injected failure"
    scale = calls[2] / calls[1]
    assert np.allclose(scale, scale[0]) and 0 < scale[0] <= 0.8  # the same start, nearer home
    assert result.ok, result.message
