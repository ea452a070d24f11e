"""Compiled inverse dynamics: generated C against the model, codegen that a C compiler builds,
the numpy reference against the CasADi graph."""

from __future__ import annotations

import shutil
import subprocess

import casadi as ca
import numpy as np
import pytest
from oracles.numpy_wrist import NumpyWrist

from agile_wrist.cli import main

CC = shutil.which("cc") or shutil.which("gcc")
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler")


@pytest.fixture(autouse=True)
def _cache(tmp_path, monkeypatch):
    monkeypatch.setenv("AGILE_WRIST_CACHE", str(tmp_path / "cache"))


@pytest.fixture
def states(cone_poses, well_conditioned):
    """(alpha, dalpha, ddalpha) arrays at n well-conditioned poses, random rates."""

    def make(model, rng, n=20):
        alpha = well_conditioned(model, cone_poses(rng, n, tilt_deg=20, roll_deg=20))
        return alpha, rng.normal(size=alpha.shape), rng.normal(scale=10, size=alpha.shape)

    return make


@needs_cc
def test_compiled_batch_and_external_equal_the_model(asym_model, rng, states):
    alpha, dalpha, ddalpha = states(asym_model, rng)
    compiled = asym_model.compiled_inverse_dynamics()
    ref = np.asarray(
        asym_model.inverse_dynamics_function().map(len(alpha))(alpha.T, dalpha.T, ddalpha.T)
    ).T
    (tau,) = compiled.batch(alpha, dalpha, ddalpha)
    assert np.abs(tau - ref).max() <= 1e-15 * max(1, np.abs(ref).max())
    f = compiled.function
    assert f.name() == "inverse_dynamics" and f.name_in() == ["alpha", "dalpha", "ddalpha"]
    assert np.abs(
        np.asarray(f.map(len(alpha))(alpha.T, dalpha.T, ddalpha.T)).T - ref
    ).max() <= 1e-15 * max(1, np.abs(ref).max())
    with pytest.raises(ValueError, match="shape"):
        compiled.batch(alpha[:, :2], dalpha, ddalpha)


@needs_cc
def test_codegen_builds_with_a_plain_c_compiler_and_loads_back(
    tmp_path, paper_model, rng, assert_close, states
):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("robot: {}\n")
    assert main(["codegen", str(cfg), "--out", str(tmp_path / "gen")]) == 0
    src, hdr = tmp_path / "gen" / "inverse_dynamics.c", tmp_path / "gen" / "inverse_dynamics.h"
    assert sorted(p.name for p in (tmp_path / "gen").iterdir()) == [
        "inverse_dynamics.c",
        "inverse_dynamics.h",
    ]
    header = hdr.read_text()
    assert "int inverse_dynamics(const casadi_real** arg" in header
    assert "int inverse_dynamics_batch(casadi_int n" in header
    lib = tmp_path / "libinverse_dynamics.so"
    subprocess.run(
        [CC, "-O2", "-fPIC", "-shared", "-Wall", str(src), "-o", str(lib), "-lm"],
        check=True,
        capture_output=True,
    )
    f = ca.external("inverse_dynamics", str(lib))
    alpha, dalpha, ddalpha = states(paper_model, rng, 5)
    model_f = paper_model.inverse_dynamics_function()
    for i in range(len(alpha)):
        assert_close(
            f(alpha[i], dalpha[i], ddalpha[i]),
            model_f(alpha[i], dalpha[i], ddalpha[i]),
            1e-15,
            "external",
        )
    # a controller-side C program using only the header and the file
    main_c = tmp_path / "main.c"

    def c_array(name, x):
        return f"  double {name}[3] = {{{', '.join(repr(float(v)) for v in x)}}};\n"

    main_c.write_text(
        '#include <stdio.h>\n#include "inverse_dynamics.h"\n'
        "int main(void) {\n"
        + c_array("a", alpha[0])
        + c_array("da", dalpha[0])
        + c_array("dda", ddalpha[0])
        + "  double tau[3];\n"
        "  if (inverse_dynamics_batch(1, a, da, dda, tau)) return 1;\n"
        '  printf("%.17g %.17g %.17g\\n", tau[0], tau[1], tau[2]);\n  return 0;\n}\n'
    )
    exe = tmp_path / "feedforward"
    subprocess.run(
        [CC, "-O2", f"-I{tmp_path / 'gen'}", str(main_c), str(src), "-o", str(exe), "-lm"],
        check=True,
        capture_output=True,
    )
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
    assert_close(
        [float(x) for x in out.split()],
        model_f(alpha[0], dalpha[0], ddalpha[0]),
        1e-15,
        "C program",
    )


@pytest.mark.parametrize("which", ["paper", "asymmetric"])
def test_numpy_reference_equals_casadi_model(
    which, paper_model, asym_model, rng, assert_close, states
):
    model = paper_model if which == "paper" else asym_model
    ref = NumpyWrist(model.robot)
    alpha, dalpha, ddalpha = states(model, rng, 10)
    f = model.inverse_dynamics_function()
    for i in range(len(alpha)):
        assert_close(
            ref.torques(alpha[i], dalpha[i], ddalpha[i]),
            f(alpha[i], dalpha[i], ddalpha[i]),
            1e-12,
            "numpy",
        )


@pytest.mark.slow
@needs_cc
def test_compiled_derivatives_equal_the_vm(paper_model, rng, assert_close, states):
    """The library's Jacobian and reverse-then-Jacobian (the Lagrangian Hessian) match AD of
    the VM Function."""
    from agile_wrist.model.compiled import with_derivatives

    f = paper_model.inverse_dynamics_function()
    g = with_derivatives(f)
    x = [ca.MX.sym(n, 3) for n in ("a", "da", "dda")]
    lam = ca.MX.sym("lam", 3)
    xs = ca.vertcat(*x)

    def derivs(fun):
        out = fun(*x)
        hess = ca.hessian(ca.dot(lam, out), xs)[0]
        return ca.Function("d", [*x, lam], [ca.jacobian(out, xs), hess])

    vm, cc = derivs(f), derivs(g)
    alpha, dalpha, ddalpha = states(paper_model, rng, 4)
    for i in range(len(alpha)):
        args = (alpha[i], dalpha[i], ddalpha[i], rng.normal(size=3))
        for a, b in zip(vm(*args), cc(*args), strict=True):
            assert_close(b, a, 1e-13, "compiled derivative")


def test_split_functions_cuts_long_plain_bodies_into_the_same_statements():
    """The splitter behind solver.compile: optimized, on CasADi's own avoid_stack C: a body
    longer than the piece size becomes noinline pieces holding its statements in order, a
    short one and one that is not plain statements are left as they are, and the cut code
    computes what the uncut code does (built and called; `before` runs ahead of the compile
    only)."""
    import re

    from agile_wrist.model.compiled import generate_c, split_functions

    x = ca.SX.sym("x", 3)
    y = x
    for k in range(40):  # 40 dependent steps: some hundred statements
        y = ca.sin(y + k) * ca.vertcat(y[1], y[2], y[0]) + 0.1 * y
    f = ca.Function("chain", [x], [y, ca.sum1(y)])
    code, _ = generate_c([f], "chain", batch=False, options={"avoid_stack": True})
    body = re.search(r"static int casadi_f0\(.*?\{\n(.*?)\n  return 0;", code, re.S).group(1)
    statements = body.split("\n")
    assert len(statements) > 100
    cut = split_functions(code, 50)
    pieces = re.findall(r"noinline\)\) void casadi_f0_piece\d+\(.*?\{\n(.*?)\n\}", cut, re.S)
    assert len(pieces) == -(-len(statements) // 50)
    assert [line for piece in pieces for line in piece.split("\n")] == statements
    assert split_functions(code, len(statements)) == code  # short enough: whole
    declared = code.replace(statements[0], "  casadi_real q;\n" + statements[0], 1)
    assert split_functions(declared, 50) == declared  # not plain statements: whole
    if CC is None:
        return
    from agile_wrist.model.compiled import OPTIMIZED_DERIVATIVE_FLAGS, build

    compiles = []
    lib = build(cut, "chain_cut", OPTIMIZED_DERIVATIVE_FLAGS, before=lambda: compiles.append(1))
    again = build(cut, "chain_cut", OPTIMIZED_DERIVATIVE_FLAGS, before=lambda: compiles.append(2))
    assert again == lib and compiles == [1]  # said before a compile, not on a cache hit
    g = ca.external("chain", str(lib))
    for x0 in ([0.1, 0.2, 0.3], [-1.0, 2.0, 0.5]):
        for a, b in zip(f(x0), g(x0), strict=True):
            assert np.array_equal(np.asarray(a), np.asarray(b))


@pytest.mark.slow
@needs_cc
def test_optimized_derivatives_equal_the_default_build(paper_model, rng, states):
    """solver.compile: optimized builds the node Function and its three derivatives at -O1
    in pieces: each equal to the -O0 build's to round-off, on states over the workspace and
    random adjoint seeds."""
    plain = paper_model.node_function(compiled=True)
    fast = paper_model.node_function(compiled=True, optimized=True)
    assert fast is not plain
    alpha, dalpha, _ = states(paper_model, rng, 6)
    for fun in (lambda g: g, lambda g: g.jacobian(), lambda g: g.reverse(1).jacobian()):
        a, b = fun(plain), fun(fast)
        args = [rng.normal(size=a.size_in(i)) for i in range(a.n_in())]
        for i in range(len(alpha)):
            args[0], args[1] = alpha[i], dalpha[i]
            for ra, rb in zip(a(*args), b(*args), strict=True):
                ra, rb = np.asarray(ra), np.asarray(rb)
                assert np.abs(rb - ra).max() <= 1e-14 * max(1.0, np.abs(ra).max())


@pytest.mark.slow
@needs_cc
def test_optimize_same_with_and_without_compilation():
    from agile_wrist.config import parse_config
    from agile_wrist.model import Model
    from agile_wrist.optimal import optimize

    results = []
    for compile_ in (False, True, "optimized"):
        cfg = parse_config(
            {
                "robot": {},
                "task": {"objective": "min_time", "goal": {"euler_deg": [10, 20, 30]}},
                "limits": {"torque": [0.5] * 3},
                "solver": {"nodes": 20, "compile": compile_},
            },
            require_task=True,
        )
        results.append(optimize(Model(cfg.robot), cfg, progress=lambda m: None))
    assert all(r.ok for r in results)
    for other in results[1:]:
        assert other.duration == pytest.approx(results[0].duration, rel=1e-8)
        assert other.iterations == results[0].iterations


@needs_cc
def test_compiled_path_form_equals_the_vm(asym_model, rng, states):
    alpha, d1, d2 = states(asym_model, rng)
    f = asym_model.path_form_function()
    ref = f.map(len(alpha))(alpha.T, d1.T, d2.T)
    got = asym_model.compiled_path_form().batch(alpha, d1, d2)
    for name, r, g in zip(f.name_out(), ref, got, strict=True):
        r = np.asarray(r).T
        assert np.abs(g - r).max() <= 1e-15 * max(1, np.abs(r).max()), name


@needs_cc
def test_compiled_node_function_equals_the_vm(asym_model, rng, states):
    alpha, dalpha, _ = states(asym_model, rng)
    vm = asym_model.node_function()
    cc = asym_model.node_function(compiled=True)
    assert cc.name_out() == vm.name_out()
    ref = vm.map(len(alpha))(alpha.T, dalpha.T)
    got = cc.map(len(alpha))(alpha.T, dalpha.T)
    for name, r, g in zip(vm.name_out(), ref, got, strict=True):
        r, g = np.asarray(r), np.asarray(g)
        assert np.abs(g - r).max() <= 1e-14 * max(1, np.abs(r).max()), name


def test_one_policy_for_a_missing_compiler(caplog):
    """false never compiles; true lets the compiler's reason through; auto falls back to the
    virtual machine, returns the reason and logs it once."""
    from agile_wrist.config import CompileMode
    from agile_wrist.model import CompilerUnavailable, with_compiler

    calls = []

    def build():
        calls.append("build")
        raise CompilerUnavailable("no cc here")

    assert with_compiler(build, lambda: "vm", CompileMode.OFF) == ("vm", None)
    assert calls == []
    with pytest.raises(CompilerUnavailable, match="no cc here"):
        with_compiler(build, lambda: "vm", CompileMode.ON)
    with caplog.at_level("WARNING"):
        for _ in range(2):
            value, reason = with_compiler(build, lambda: "vm", CompileMode.AUTO, "a test part")
            assert value == "vm" and "no cc here" in str(reason)
    assert sum("a test part" in r.getMessage() for r in caplog.records) == 1
    assert with_compiler(lambda: "c", lambda: "vm", CompileMode.AUTO) == ("c", None)


def test_a_buffered_call_is_the_casadi_call():
    """BufferedCall (the tracker's calls into preallocated arrays) against the plain CasADi
    call, with matrix arguments and outputs, scalar and vector ones, repeated (the buffers
    are reused): the same numbers, matrices column by column as CasADi stores them."""
    from agile_wrist.model import BufferedCall

    a, x, k = ca.MX.sym("a", 3, 4), ca.MX.sym("x", 4), ca.MX.sym("k")
    f = ca.Function("f", [a, x, k], [ca.mtimes(a, x) * k, a.T * k, ca.sumsqr(a)])
    call = BufferedCall(f)
    rng = np.random.default_rng(2)
    for _ in range(3):
        av, xv, kv = rng.normal(size=(3, 4)), rng.normal(size=4), float(rng.normal())
        y, at, s = call(av, xv, kv)
        y_ref, at_ref, s_ref = (np.asarray(o, float) for o in f(av, xv, kv))
        assert y.shape == (3,) and at.shape == (4, 3) and isinstance(s, float)
        assert np.array_equal(y, y_ref.ravel()) and np.array_equal(at, at_ref)
        assert s == s_ref.item()
