"""The tracker on a controller: the compiled re-plan (the same graph as C and on CasADi's
virtual machine), `codegen --tracker` built with the system's compiler, the latency modes
and the thread limit."""

from __future__ import annotations

import shutil
import subprocess

import casadi as ca
import numpy as np
import pytest
import yaml
from test_track import CONSTANT_RATE, config
from threadpoolctl import threadpool_info

from agile_wrist.cli import main
from agile_wrist.config import load_config
from agile_wrist.model import Model
from agile_wrist.optimal import Method, TrackingNlp, backed_off
from agile_wrist.tracker import CATCH_UP_ITERATIONS, Planner, track
from agile_wrist.usecases import codegen

EXAMPLE = "configs/track_example.yaml"


def _rti(cfg, compiled: bool) -> TrackingNlp:
    tr = cfg.tracking
    limits, task = backed_off(cfg.limits, cfg.task, cfg.solver.backoff_for(exact=False))
    return TrackingNlp(
        Model(cfg.robot),
        task,
        limits,
        tr.horizon,
        tr.interval,
        method=Method(
            "rti",
            compiled=compiled,
            max_iter=tr.max_iterations,
            options={"max_catch_up": CATCH_UP_ITERATIONS},  # as the tracker builds it
        ),
    )


def _pieces(lbq, ubq, qp):
    """What realtime._qp_step reads of realtime._Pieces, without the kernels: the limits'
    bounds, the QP, no marked rows, CasADi's products."""
    import casadi as ca

    attrs = {"lbq": lbq, "ubq": ubq, "qp": qp, "first": None, "times": staticmethod(ca.mtimes)}
    return type("Pieces", (), attrs)


@pytest.fixture(scope="module")
def example():
    return load_config(EXAMPLE, require_task=True)


def test_the_compiled_replan_is_the_graph_on_the_virtual_machine(example):
    """The same inputs (the example's first re-plan, which binds a torque limit) through the
    C library and through CasADi's virtual machine running the same graph (its kernels called
    as externals), and the plain graph the tracker runs without a C compiler (CasADi's sparse
    products and LDL'): the same plan to 1e-7 of its size, and a usable one (every limit
    held, three iterations). Not to round-off: in C, DAQP starts from the working set of the
    iteration before (CasADi's own DAQP interface starts empty), and the QPs' Hessians have
    condition numbers near 1e10 (the roll is held by the torque weight alone, nine decades
    below the pointing's), so two exact active-set paths part at 1e-8 (measured 1e-8 and
    1.6e-8; the iteration stops at steps of 1e-6)."""
    compiled, vm = _rti(example, True), _rti(example, False)
    assert compiled.replan_compiled and not vm.replan_compiled
    inputs = codegen.first_replan_inputs(example, Planner(example, Model(example.robot)))
    args = (inputs.guess, inputs.p, 3.0, inputs.lam0)
    u_c, status_c, its_c, f_c, viol_c, _ = (np.ravel(x) for x in compiled._replan(*args))
    u_g, status_g, its_g, f_g, viol_g, _ = (
        np.asarray(x, float).ravel() for x in compiled.replan_graph(*args)
    )
    u_v, status_v, its_v, f_v, viol_v, _ = (np.asarray(x, float).ravel() for x in vm.replan(*args))
    scale = np.abs(u_g).max()
    assert status_c == status_g == status_v and its_c == its_g == its_v == 3
    for u_other, f_other in ((u_g, f_g), (u_v, f_v)):
        assert np.abs(u_c - u_other).max() <= 1e-7 * scale
        assert f_c == pytest.approx(f_other, rel=1e-7)
    assert viol_c < 1e-6 and viol_g < 1e-6 and viol_v < 1e-6
    assert np.array_equal(inputs.plan, u_c)  # what codegen records is what the tracker runs


def test_the_native_build_of_the_replan_gives_the_portable_numbers(example):
    """The tracker builds its re-plan for the machine's CPU (native_flags, the default) and
    `codegen --tracker`'s Makefile for any: the same plan, bit for bit, on the example's first
    re-plan (it binds a torque limit, so DAQP and the least-distance form run), as no fused
    multiply-add is allowed. On x86-64 the native build prefers 256-bit vectors (WIDE_VECTORS),
    which change no sum's order either."""
    import platform

    from agile_wrist.model import WIDE_VECTORS, native_flags
    from agile_wrist.optimal.realtime import compile_replan

    if not native_flags():
        pytest.skip("the C compiler takes no native flags")
    if platform.machine() in ("x86_64", "AMD64"):
        assert native_flags()[-len(WIDE_VECTORS) :] == WIDE_VECTORS
    nlp = _rti(example, True)
    inputs = codegen.first_replan_inputs(example, Planner(example, Model(example.robot)))
    portable = compile_replan(nlp.replan_graph, native=False)
    native = compile_replan(nlp.replan_graph)
    for limit in (1.0, 3.0):
        a = [np.asarray(x) for x in portable(inputs.guess, inputs.p, limit, inputs.lam0)]
        b = [np.asarray(x) for x in native(inputs.guess, inputs.p, limit, inputs.lam0)]
        assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert np.array_equal(np.ravel(b[0]), inputs.plan)  # the tracker runs the native build


def test_the_replan_allocates_nothing_once_its_qps_have_run(example):
    """DAQP's setup mallocs its workspace in every QP; the re-plan's library serves those
    calls from its arena (the linker's --wrap, on Linux): the first calls size it, and after
    them repeated re-plans, binding a limit or not (1 and 3 iterations), make no system
    allocation. The same plan as the library built without the arena, bit for bit."""
    import ctypes

    from agile_wrist.model import build, native_flags
    from agile_wrist.optimal.realtime import (
        ARENA_FLAGS,
        ARENA_LINK,
        qp_build_flags,
        replan_c,
        wraps_malloc,
    )

    if not wraps_malloc():
        pytest.skip("the linker here does not wrap malloc: DAQP allocates in each QP")
    nlp = _rti(example, True)
    inputs = codegen.first_replan_inputs(example, Planner(example, Model(example.robot)))
    code, _ = replan_c(nlp.replan_graph)
    flags, link = qp_build_flags("daqp")
    flags = (*flags, *native_flags())
    assert set(ARENA_FLAGS) <= set(flags) and set(ARENA_LINK) <= set(link)
    counted = ctypes.CDLL(str(build(code, nlp.replan_graph.name(), flags, link)))
    counted.agile_wrist_system_allocations.restype = ctypes.c_long
    plain_flags = tuple(x for x in flags if x not in ARENA_FLAGS)
    plain_lib = build(
        code, "tracking_replan_plain", plain_flags, tuple(x for x in link if x not in ARENA_LINK)
    )
    plain = ca.external(nlp.replan_graph.name(), str(plain_lib))
    args = [(inputs.guess, inputs.p, limit, inputs.lam0) for limit in (1.0, 3.0)]
    for a in args:  # the first calls size the arena
        nlp._replan(*a)
    before = counted.agile_wrist_system_allocations()
    assert before > 0  # DAQP did allocate, from the system, while the arena grew
    for _ in range(5):
        for a in args:
            out = nlp._replan(*a)
            assert np.array_equal(np.ravel(out[0]), np.ravel(np.asarray(plain(*a)[0])))
    assert counted.agile_wrist_system_allocations() == before
    uncounted = ctypes.CDLL(str(plain_lib)).agile_wrist_system_allocations
    uncounted.restype = ctypes.c_long
    assert uncounted() == -1  # built without the arena: DAQP allocates, and nothing counts


def test_the_replans_inline_fmax_is_libms_fmax_bit_for_bit(example):
    """The re-plan's casadi_fmax, made inline (model.compiled.generate_c, for all generated
    C), gives what the C library's fmax gives on every pair of edge values, bit for bit:
    infinities, subnormals, NaN either side (then the other; both NaN: a NaN), and at equal
    zeros the second, as glibc's does (C leaves that sign open: elsewhere only it may
    differ). Built as the tracker builds it."""
    import ctypes
    import platform

    from agile_wrist.model import build, native_flags
    from agile_wrist.model.compiled import FMAX_INLINE
    from agile_wrist.optimal.realtime import qp_build_flags, replan_c

    code, _ = replan_c(_rti(example, True).replan_graph)
    assert FMAX_INLINE[1] in code and FMAX_INLINE[0] not in code
    source = (
        "#include <math.h>\ntypedef double casadi_real;\n"
        + FMAX_INLINE[1]
        + "double libm_fmax(double x, double y) { return fmax(x, y); }\n"
    )
    flags = (*qp_build_flags("daqp")[0], *native_flags())
    lib = ctypes.CDLL(str(build(source, "fmax_check", flags)))
    for f in (lib.casadi_fmax, lib.libm_fmax):
        f.restype, f.argtypes = ctypes.c_double, [ctypes.c_double, ctypes.c_double]
    edges = [0.0, -0.0, 1.0, -1.0, 1e-300, -5e-324, np.inf, -np.inf, np.nan, -np.nan, 2.5]
    for x in edges:
        for y in edges:
            ours, theirs = lib.casadi_fmax(x, y), lib.libm_fmax(x, y)
            if x == 0 and y == 0:
                assert np.signbit(ours) == np.signbit(y), (x, y)
                if platform.libc_ver()[0] != "glibc":
                    continue
            if np.isnan(theirs):
                assert np.isnan(ours), (x, y)
            else:
                assert np.float64(ours).tobytes() == np.float64(theirs).tobytes(), (x, y)


@pytest.mark.skipif(shutil.which("make") is None, reason="needs make")
def test_codegen_tracker_builds_with_the_system_compiler_and_matches_the_tracker(tmp_path):
    """`codegen --tracker` writes C that the system's cc builds into a driver with no
    Python; the driver's plan equals the Python tracker's to 1e-9, and its timing line
    prints."""
    out = tmp_path / "c"
    assert main(["codegen", "-q", EXAMPLE, "--tracker", "--out", str(out)]) == 0
    assert {
        "tracking_replan.c",
        "tracking_replan.h",
        "tracking_inputs.h",
        "tracker_driver.c",
        "Makefile",
        "expected_plan.txt",
    } <= {p.name for p in out.iterdir()}
    build = subprocess.run(["make", "-s"], cwd=out, capture_output=True, text=True)
    assert build.returncode == 0, build.stderr[-2000:]
    printed = subprocess.run(
        ["./tracker_driver", "--plan"], cwd=out, capture_output=True, text=True, check=True
    ).stdout.splitlines()
    plan = np.array([float(x) for x in printed[:-1]])
    expected = np.loadtxt(out / "expected_plan.txt")
    assert plan.shape == expected.shape == (3 * 20,)
    assert np.abs(plan - expected).max() <= 1e-9 * np.abs(expected).max()
    assert printed[-1].startswith("status 0 iterations 3")
    timing = subprocess.run(
        ["./tracker_driver", "20"], cwd=out, capture_output=True, text=True, check=True
    ).stdout
    assert "p50" in timing and "p95" in timing and "over 20 runs" in timing
    from agile_wrist.optimal.realtime import wraps_malloc

    if wraps_malloc():  # DAQP's workspace from the arena: nothing allocated in the loop
        assert "system allocations in the timed calls: 0" in timing


def test_codegen_tracker_needs_a_tracking_task(tmp_path, capsys):
    assert (
        main(
            [
                "codegen",
                "-q",
                "configs/reorient_example.yaml",
                "--tracker",
                "--out",
                str(tmp_path / "c"),
            ]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert "task.objective" in err and "min_tracking" in err and "Traceback" not in err
    assert not (tmp_path / "c").exists()


def test_interval_latency_starts_each_plan_from_the_state_one_interval_ahead():
    """With the plant the nominal model and exact encoders, the prediction is the plant:
    each re-plan's start state equals the plant's state at its start time (1e-8 rad: the
    prediction takes one RK4 step per control period where the plant takes ten), the
    plan takes over then, and the pointing error stays within 2x the latency-free run."""
    cfg = config(duration=0.6, tracking={"preview": "full", "tolerance_deg": 0.01})
    assert cfg.tracking.latency.value == "interval"
    delayed = track(cfg)
    ideal = track(
        config(duration=0.6, tracking={"preview": "full", "tolerance_deg": 0.01, "latency": "none"})
    )
    assert delayed.to_json()["latency"] == "interval" and ideal.to_json()["idealised"]
    h = cfg.tracking.interval
    starts = delayed.replan_t[1:] + h  # each re-plan at t_k is for t_k + h
    for t_start, x0 in zip(starts, delayed.replan_x0[1:], strict=True):
        k = int(round(t_start / (h / 10)))  # control samples: 10 per interval at 1 kHz
        assert np.abs(delayed.alpha[k] - x0[:3]).max() < 1e-8
    assert delayed.metrics["rms_pointing_error_deg"] <= 2 * ideal.metrics["rms_pointing_error_deg"]


def test_the_compiled_references_are_the_plans_at_the_stages_bit_for_bit(example):
    """The controller's prediction reads the plan in force at every RK4 stage from a C
    kernel (ClosedLoop.references_function), not numpy's at_times: the same bits on random
    plans of the horizon, from their start, inside, at knots and past their end; and the
    whole prediction in one compiled call (the sampling and the periods) gives the same
    predicted state, to the bit, as numpy's sampling and the mapped periods (a plan of
    another type takes that path)."""
    from agile_wrist.motion import PiecewiseQuadratic
    from agile_wrist.tracker.loop import _checked_counts, _Predictor

    per, _ = _checked_counts(example)
    predict = _Predictor(example, np.zeros(3), per)
    loop, n, h = predict.loop, example.tracking.horizon, example.tracking.interval
    sampling = loop.references_function(per, n)
    assert predict.whole is not None  # the compiled path, which the numpy one checks
    rng = np.random.default_rng(11)

    class Other:  # any plan with at_times: the numpy path
        def __init__(self, plan):
            self.at_times = plan.at_times

    for _ in range(40):
        start = h * rng.integers(0, 50)
        t = start + h * np.arange(n + 1)
        plan = PiecewiseQuadratic(t, *(rng.normal(size=(m, 3)) for m in (n + 1, n + 1, n)))
        for t0 in (start, t[rng.integers(1, n + 1)], start + rng.uniform(0, 1.2 * n * h)):
            got = sampling(loop.stage_starts(t0, per), t, plan.alpha.T, plan.dalpha.T, plan.u.T)
            assert np.array_equal(np.asarray(got, float), loop.references(plan, t0, per))
        s = np.r_[rng.normal(scale=0.1, size=6), np.zeros(6)]
        assert np.array_equal(predict(s, plan, t0), predict(s, Other(plan), t0))


def test_measured_latency_hands_the_plan_over_after_its_compute_time():
    """With latency measured the plan of the state at t_k starts at t_k (its first node is the
    measured state) and the run stays on target; unlike none, it is not idealised."""
    result = track(
        config(
            duration=0.5, tracking={"preview": "full", "tolerance_deg": 0.01, "latency": "measured"}
        )
    )
    j = result.to_json()
    assert j["latency"] == "measured" and not j["idealised"]
    h = 0.01
    for t_k, x0 in zip(result.replan_t[1:], result.replan_x0[1:], strict=True):
        k = int(round(t_k / (h / 10)))
        assert np.abs(result.alpha[k] - x0[:3]).max() < 1e-12
    assert j["acquisition_time_s"] is not None and j["max_pointing_error_deg"] < 0.01


def test_the_tracker_runs_on_the_threads_it_is_given():
    """tracking.threads caps the BLAS threads of the process while it tracks (threadpoolctl),
    and the cap is lifted after."""
    seen = []

    def progress(done, total):
        seen.append({i["user_api"]: i["num_threads"] for i in threadpool_info()})

    before = {i["user_api"]: i["num_threads"] for i in threadpool_info()}
    track(config(duration=0.05, tracking={"threads": 1}), progress=progress)
    assert seen and all(v == 1 for s in seen for v in s.values())
    assert {i["user_api"]: i["num_threads"] for i in threadpool_info()} == before


@pytest.mark.parametrize(
    "section, needle",
    [
        ({"latency": "sometimes"}, "tracking.latency"),
        ({"threads": 0}, "tracking.threads"),
        ({"threads": 1.5}, "tracking.threads"),
    ],
)
def test_bad_latency_and_threads_exit_2(tmp_path, capsys, section, needle):
    data = {
        "robot": {},
        "task": {"objective": "min_tracking", "target": CONSTANT_RATE, "duration": 0.1},
        "tracking": section,
    }
    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["track", "-q", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "first_bound, other_bound, split",
    [
        (1e3, 1e3, False),  # no limit binds: the LDL' step
        (0.3, 0.3, False),  # limits bind: DAQP on every row
        (0.3, 1e3, True),  # only the first rows bind: DAQP on those alone is the answer
        (0.3, 0.3, True),  # the others bind too: the reduced answer breaks them, DAQP on all
        (1e3, 0.3, True),  # only the others bind: the free step keeps the first, DAQP on the rest
    ],
)
def test_the_qp_step_is_the_qp_solution_with_or_without_active_limits(
    first_bound, other_bound, split
):
    """The re-plan's step (the unconstrained minimiser where it keeps every linearised limit;
    else DAQP on the rows marked first, or on the others where the unconstrained minimiser
    keeps the marked ones, kept where its answer keeps the rest; else DAQP on every row)
    equals DAQP's solution on all rows, on random convex QPs, some bounds infinite."""
    import casadi as ca

    from agile_wrist.optimal.realtime import _dense_qp, _qp_step

    rng = np.random.default_rng(7)
    nu, nq = 12, 30
    first = np.arange(nq) < 12
    bound = np.where(first, first_bound, other_bound)
    lbq, ubq = -bound.copy(), bound.copy()
    lbq[::4], ubq[1::5] = -np.inf, np.inf
    qp = _dense_qp("q", "daqp", nu, nq)
    pieces = _pieces(lbq, ubq, qp)
    if split:
        pieces.first, pieces.qp_first = np.flatnonzero(first), _dense_qp("q1", "daqp", nu, 12)
        pieces.others = np.flatnonzero(~first)
        pieces.qp_others = _dense_qp("q2", "daqp", nu, nq - 12)
    h, g = ca.MX.sym("h", nu, nu), ca.MX.sym("g", nu)
    c, a = ca.MX.sym("c", nq), ca.MX.sym("a", nq, nu)
    bounds = (ca.DM(lbq) - c, ca.DM(ubq) - c)
    step = ca.Function("step", [h, g, c, a], list(_qp_step(pieces, h, g, *bounds, a)))
    others_bound = False
    for _ in range(5):
        root = rng.normal(size=(nu, nu))
        hv = root @ root.T + 0.1 * np.eye(nu)
        gv, cv, av = rng.normal(size=nu), 0.1 * rng.normal(size=nq), rng.normal(size=(nq, nu))
        d, lam, g_d = (np.asarray(x, float).ravel() for x in step(hv, gv, cv, av))
        assert np.array_equal(g_d, np.asarray(ca.mtimes(ca.DM(av), ca.DM(d)), float).ravel())
        ref = qp(h=hv, g=gv, a=av, lba=lbq - cv, uba=ubq - cv)
        x_ref, lam_ref = (np.asarray(ref[k], float).ravel() for k in ("x", "lam_a"))
        assert np.abs(d - x_ref).max() <= 1e-9 * max(1.0, np.abs(x_ref).max())
        assert np.abs(lam - lam_ref).max() <= 1e-9 * max(1.0, np.abs(lam_ref).max())
        free = np.linalg.solve(hv, -gv)
        if first_bound > 1.0 and other_bound > 1.0:  # loose: the free step, no multiplier
            assert np.abs(d - free).max() <= 1e-12 * np.abs(free).max() and not lam.any()
        elif first_bound > 1.0:  # only the others bind
            assert np.abs(d - free).max() > 1e-3 and not lam[first].any()
        else:  # tight: some limit binds, the QP's answer is not the free step
            assert np.abs(d - free).max() > 1e-3 and np.abs(lam[first]).max() > 0
        if other_bound > 1.0:
            assert not lam[~first].any()
        others_bound |= bool(np.abs(lam_ref[~first]).max() > 0)
    # where the other rows bind, DAQP on all rows answered (the reduced QP's answer has none)
    assert others_bound == (other_bound < 1.0)


def test_the_kernels_qp_step_on_the_rows_that_can_bind_is_the_qp_solution(monkeypatch):
    """The compiled re-plan's QP step (StepKernel's unconstrained minimiser and least-distance
    form; where that breaks a limit, DAQP on the rows that can bind, SelectKernel's, in
    SELECTED_ROWS slots, kept where its step keeps every other row; else on every row) equals
    DAQP's solution of the QP on all rows, on random convex QPs: each of the three ways taken
    (the selected rows answer, they do not, more rows than slots), as decided by numpy."""
    import casadi as ca

    from agile_wrist.optimal import realtime
    from agile_wrist.optimal.condensing import (
        BackKernel,
        FormKernel,
        SelectKernel,
        SpreadKernel,
        StepKernel,
    )

    rng = np.random.default_rng(17)
    nu, nq, slots = 12, 30, 6
    monkeypatch.setattr(realtime, "SELECTED_ROWS", slots)
    lbq, ubq = -0.3 * np.ones(nq), 0.3 * np.ones(nq)
    lbq[::4], ubq[1::5] = -np.inf, np.inf
    qp = realtime._dense_qp("q", "daqp", nu, nq)
    pieces = _pieces(lbq, ubq, qp)
    pieces.form = FormKernel(nu, nq).function
    pieces.back = BackKernel(nu).function
    pieces.select = SelectKernel(nu, nq, slots).function
    pieces.spread = SpreadKernel(nq, slots).function
    pieces.qp_selected = realtime._dense_qp("qs", "daqp", nu, slots)
    step_kernel = StepKernel(nu, nq).function
    h, g = ca.MX.sym("h", nu, nu), ca.MX.sym("g", nu)
    c, a, lam0 = ca.MX.sym("c", nq), ca.MX.sym("a", nq, nu), ca.MX.sym("lam0", nq)
    lba, uba = ca.DM(lbq) - c, ca.DM(ubq) - c
    free, g_free, needs_qp, back, g_z = step_kernel(h, g, a, 1e-10, lba, uba)
    out = realtime._qp_step(
        pieces, ca.DM.eye(nu), g_z, lba, uba, a, lam0, (free, g_free, needs_qp, back)
    )
    step = ca.Function("kernel_step", [h, g, c, a, lam0], list(out))

    def way(hv, gv, cv, av, lam_guess):
        """The step against DAQP on every row, and the way numpy expects it taken."""
        d, lam, g_d = (np.asarray(x, float).ravel() for x in step(hv, gv, cv, av, lam_guess))
        lo, hi = lbq - cv, ubq - cv
        ref = qp(h=hv, g=gv, a=av, lba=lo, uba=hi)
        x_ref, lam_ref = (np.asarray(ref[k], float).ravel() for k in ("x", "lam_a"))
        assert np.abs(d - x_ref).max() <= 1e-8 * max(1.0, np.abs(x_ref).max())
        assert np.abs(lam - lam_ref).max() <= 1e-8 * max(1.0, np.abs(lam_ref).max())
        assert np.abs(g_d - av @ d).max() <= 1e-12 * max(1.0, np.abs(av @ d).max())
        hr = hv + 1e-10 * max(1.0, np.trace(hv) / nu) * np.eye(nu)
        gf = av @ np.linalg.solve(hr, -gv)
        broken = (gf < lo) | (gf > hi)
        chosen = np.flatnonzero(broken | (lam_guess != 0))
        if not broken.any():
            return "free"
        if chosen.size > slots:
            return "too many"
        part = realtime._dense_qp("part", "daqp", nu, chosen.size)
        sol = part(h=hv, g=gv, a=av[chosen], lba=lo[chosen], uba=hi[chosen])
        g_part = av @ np.asarray(sol["x"], float).ravel()
        others = np.setdiff1d(np.arange(nq), chosen)
        kept = np.all((g_part[others] >= lo[others]) & (g_part[others] <= hi[others]))
        return "selected" if kept else "every row"

    ways = set()
    for trial, broken in enumerate((1, 2, 3, 4, 9) * 4):  # rows the free step breaks
        root = rng.normal(size=(nu, nu))
        hv = root @ root.T + 0.1 * np.eye(nu)
        gv, av = rng.normal(size=nu), rng.normal(size=(nq, nu))
        unit = av @ np.linalg.solve(hv + 1e-10 * np.trace(hv) / nu * np.eye(nu), -gv)
        with np.errstate(divide="ignore"):
            ratio = np.sort(np.where(unit > 0, unit / ubq, unit / lbq))[::-1]
        # g scaled so that `broken` rows break: the next one halfway to its bound, or (odd
        # trials) just inside it
        gv *= 0.999 / ratio[broken] if trial % 2 else 2 / (ratio[broken - 1] + ratio[broken])
        lam_guess = np.where(rng.random(nq) < 0.1, 1.0, 0.0)
        ways.add(way(hv, gv, np.zeros(nq), av, lam_guess))
    # holding the broken row pushes another out: the free step d0 = (2, 2.4, 0 ...) breaks
    # row 2 (d_1 in [0.4, 1]) and keeps row 3 (-d_1 + 1.2 d_2 in [0.4, 1]: 0.88), which
    # d = (1, 2.4, 0 ...), the QP's answer on row 2 alone, breaks (1.88)
    av = 1e-3 * rng.normal(size=(nq, nu))
    av[2, :2], av[3, :2] = [1.0, 0.0], [-1.0, 1.2]
    cv = np.zeros(nq)
    cv[[2, 3]] = -0.7
    gv = np.zeros(nu)
    gv[:2] = [-2.0, -2.4]
    ways.add(way(np.eye(nu), gv, cv, av, np.zeros(nq)))
    assert {"selected", "every row", "too many"} <= ways, ways


def test_a_warm_started_qp_in_c_is_the_cold_one():
    """In C, DAQP starts from the working set of the multipliers it is given (lam0: the QP
    before). Whatever that guess (right, partly wrong, wrong signs, rows at infinite bounds),
    the compiled QP step equals DAQP's cold solution on random convex QPs with binding
    limits, to 1e-9."""
    import casadi as ca

    from agile_wrist.optimal.realtime import _dense_qp, _qp_step, compile_replan

    rng = np.random.default_rng(13)
    nu, nq = 12, 30
    lbq, ubq = -0.05 * np.ones(nq), 0.05 * np.ones(nq)
    lbq[::4], ubq[1::5] = -np.inf, np.inf
    qp = _dense_qp("q", "daqp", nu, nq)
    pieces = _pieces(lbq, ubq, qp)
    h, g = ca.MX.sym("h", nu, nu), ca.MX.sym("g", nu)
    c, a, lam0 = ca.MX.sym("c", nq), ca.MX.sym("a", nq, nu), ca.MX.sym("lam0", nq)
    d, lam, _ = _qp_step(pieces, h, g, ca.DM(lbq) - c, ca.DM(ubq) - c, a, lam0=lam0)
    step = compile_replan(ca.Function("warm_step", [h, g, c, a, lam0], [d, lam]))
    for trial in range(6):
        root = rng.normal(size=(nu, nu))
        hv = root @ root.T + 0.1 * np.eye(nu)
        gv, cv, av = rng.normal(size=nu), 0.01 * rng.normal(size=nq), rng.normal(size=(nq, nu))
        ref = qp(h=hv, g=gv, a=av, lba=lbq - cv, uba=ubq - cv)
        x_ref, lam_ref = (np.asarray(ref[k], float).ravel() for k in ("x", "lam_a"))
        assert np.abs(lam_ref).max() > 0  # some limit binds
        guesses = [
            lam_ref,  # the right working set
            np.where(rng.random(nq) < 0.3, rng.choice([-1.0, 1.0], nq), 0.0),  # at random
            -lam_ref,  # every sign wrong
            np.ones(nq) * (-1) ** trial,  # every row, infinite bounds among them
        ]
        for guess in guesses:
            dv, lv = (np.asarray(x, float).ravel() for x in step(hv, gv, cv, av, guess))
            assert np.abs(dv - x_ref).max() <= 1e-9 * max(1.0, np.abs(x_ref).max())
            assert np.abs(lv - lam_ref).max() <= 1e-9 * max(1.0, np.abs(lam_ref).max())


def test_the_lifted_linearisation_is_the_plain_one(example):
    """The re-plan's linearisation with the model's Jacobian chained in from the node
    Function's own SX Jacobian (the node outputs lifted to symbols), and with its condensing
    by the C kernel, equals CasADi's forward mode through the calls and its sparse products:
    values, condensed Hessian and gradient, limits and their Jacobian, to 1e-12 of their
    size, at seeded states and targets."""
    from agile_wrist.optimal import realtime
    from agile_wrist.optimal.tracking import transcribe

    cfg = example
    tr_cfg = cfg.tracking
    limits, task = backed_off(cfg.limits, cfg.task, cfg.solver.backoff_for(exact=False))
    model = Model(cfg.robot)
    node, point = model.node_function(task.camera_axis), model.pointing_function(task.camera_axis)
    nlp = _rti(cfg, False)
    pieces = []
    for lift in (False, True):
        tr = transcribe(node, point, task, limits, tr_cfg.horizon, tr_cfg.interval, lift=lift)
        assert (tr.lifted is not None) == lift
        k = tr.n_dynamics
        problem = realtime.CondensedProblem(
            tr.residual,
            tr.constraints[k:],
            tr.w,
            tr.p,
            nlp._s_matrix,
            nlp._b_matrix,
            tr.lbg[k:],
            tr.ubg[k:],
            lifted=tr.lifted,
            layout=nlp._layout,
        )
        pieces.append(realtime._Pieces(problem, "daqp"))
    pieces.append(realtime._Pieces(problem, "daqp", kernels=True))  # condensing in C
    rng = np.random.default_rng(3)
    n = tr_cfg.horizon
    for _ in range(3):
        x0 = np.r_[rng.normal(scale=0.1, size=3), rng.normal(scale=0.5, size=3)]
        w = nlp._s_matrix @ rng.normal(scale=0.05, size=3 * n) + nlp._b_matrix @ x0
        targets = rng.normal(size=(2 * n + 1, 3)) + [0, 0, 4.0]
        targets /= np.linalg.norm(targets, axis=1)[:, None]
        p = TrackingNlp.parameters(x0, targets[: n + 1], targets[n + 1 :])
        for name in ("values", "linearised"):
            plain, *others = (getattr(pc, name)(w, p) for pc in pieces)
            for other in others:
                for a, b in zip(plain, other, strict=True):
                    a, b = np.asarray(a, float), np.asarray(b, float)
                    assert np.abs(a - b).max() <= 1e-12 * max(np.abs(a).max(), 1e-300), name


@pytest.mark.parametrize("every_kind", [False, True])
def test_shifted_multipliers_follow_each_limit_to_its_node(example, every_kind):
    """row_shift maps each limit of a horizon that starts one node later to the same limit
    at the same instant of the earlier horizon: on one trajectory of n + 2 nodes, the two
    horizons' limit values agree row for row, and only the rows of the later horizon's last
    interval and node have no counterpart. On the example's limits (torques, speeds,
    singularity margin), and with every other kind: the torque-speed envelope, the reach
    (no margin), the tilt cone."""
    from dataclasses import replace

    import casadi as ca

    from agile_wrist.optimal.tracking import row_shift, transcribe

    cfg_limits, cfg_task = example.limits, example.task
    if every_kind:
        cfg_limits = replace(
            cfg_limits, stall_torque=np.full(3, 0.8), no_load_speed=np.full(3, 40.0)
        )
        cfg_limits = replace(cfg_limits, min_conditioning=0.0)
        cfg_task = replace(cfg_task, tilt_cone=np.radians(70.0))
    limits, task = backed_off(cfg_limits, cfg_task, example.solver.backoff_for(exact=False))
    model = Model(example.robot)
    node, point = model.node_function(task.camera_axis), model.pointing_function(task.camera_axis)
    n, h = 6, 0.01
    tr = transcribe(node, point, task, limits, n, h)
    k = tr.n_dynamics
    g = ca.Function("g", [tr.w, tr.p], [tr.constraints[k:]])
    rng = np.random.default_rng(5)
    alpha = rng.normal(scale=0.2, size=(3, n + 2))
    vel = rng.normal(scale=0.5, size=(3, n + 2))
    acc = rng.normal(scale=0.5, size=(3, n + 1))
    p = np.zeros(tr.p.shape[0])

    def values(first):
        nodes, steps = slice(first, first + n + 1), slice(first, first + n)
        w = np.concatenate(
            [alpha[:, nodes].T.ravel(), vel[:, nodes].T.ravel(), acc[:, steps].T.ravel()]
        )
        return np.asarray(g(w, p), float).ravel()

    early, late = values(0), values(1)
    kinds, nodes = tr.row_kinds[k:], tr.row_nodes[k:]
    assert np.unique(kinds).size == 13 if not every_kind else np.unique(kinds).size > 13
    source = row_shift(kinds, nodes, 1)
    found = source >= 0
    assert np.array_equal(late[found], early[source[found]])
    last = {kind: nodes[kinds == kind].max() for kind in np.unique(kinds)}
    at_end = np.array([node == last[kind] for kind, node in zip(kinds, nodes, strict=True)])
    assert np.array_equal(~found, at_end)  # only the last interval's and node's rows
    assert np.array_equal(row_shift(kinds, nodes, 0), np.arange(kinds.size))


def test_a_replan_warm_started_from_the_last_working_set_gives_the_cold_plan(example):
    """The re-plan's DAQP starts from the working set of the multipliers it is given (the
    start-up solve's active limits for the first re-plan, then each re-plan's last QP's,
    moved on by the nodes the horizon moved): a different start, the same plan (each QP is
    strictly convex), to 1e-7 of its size, on the example's first re-plan, which binds torque
    limits; the multipliers out are nonzero on the same limits either way. Not to round-off:
    the QPs' Hessians have condition numbers near 1e10 (see the test against the virtual
    machine), so two exact active-set paths part by more (measured 1.5e-9 of the plan's size
    here; at most 9e-10 in the scaled accelerations over the 199 re-plans of the example's run)."""
    planner = Planner(example, Model(example.robot))
    inputs = codegen.first_replan_inputs(example, planner)
    nlp = planner.nlp
    assert np.count_nonzero(inputs.lam0) > 0  # the start-up solve's active limits
    cold = np.zeros_like(inputs.lam0)
    runs = {}
    for name, lam0 in (("cold", cold), ("warm", inputs.lam0)):
        runs[name] = [np.ravel(x) for x in nlp._replan(inputs.guess, inputs.p, 3.0, lam0)]
    (u_c, *rest_c, lam_c), (u_w, *rest_w, lam_w) = runs["cold"], runs["warm"]
    assert np.array_equal(u_w, inputs.plan)  # what codegen records is the warm start
    assert np.abs(u_c - u_w).max() <= 1e-7 * np.abs(u_c).max()
    assert rest_c[:2] == rest_w[:2]  # status, iterations
    assert np.count_nonzero(lam_c) > 0
    assert np.array_equal(lam_c != 0, lam_w != 0)
    # the next re-plan, one interval on, from the first one's multipliers moved on
    shifted = nlp.shifted_multipliers(lam_w, 1)
    assert np.count_nonzero(shifted) > 0
    assert np.array_equal(nlp.shifted_multipliers(lam_w, 0), lam_w)
