"""The condensing kernel of the tracker's re-plan (optimal.condensing): its C loops against
dense products with S, and S against the double integrator integrated step by step."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from agile_wrist.model import kernel_sources
from agile_wrist.optimal.condensing import (
    BackKernel,
    ChainKernel,
    CondensingKernel,
    DoubleIntegrator,
    FormKernel,
    SelectKernel,
    SpreadKernel,
    StepKernel,
    TimesKernel,
)


def _random_pattern(rng, rows, cols, per_row):
    """A sparsity with `per_row` nonzeros in each row, at random columns."""
    r = np.repeat(np.arange(rows), per_row)
    c = np.concatenate([rng.choice(cols, per_row, replace=False) for _ in range(rows)])
    return ca.Sparsity.triplet(rows, cols, list(r), list(c))


@pytest.mark.parametrize(("n", "h"), [(20, 0.01), (7, 0.003)])
def test_the_kernel_is_the_dense_condensing(n, h):
    """H = S' 2 Jw'Jw S, g = S' 2 Jw' r and G = Gw S from the kernel equal the dense products
    with S to 1e-13 of their size, on random patterns (rows touching any states and
    accelerations, not only the transcription's) and values."""
    rng = np.random.default_rng(11)
    layout = DoubleIntegrator(n, h, 100.0, 1.0)
    nw = sum(layout.sizes)
    jw_sp, gw_sp = _random_pattern(rng, 40, nw, 5), _random_pattern(rng, 30, nw, 4)
    kernel = CondensingKernel(layout, jw_sp, gw_sp)
    for _ in range(3):
        jw = ca.DM(jw_sp, rng.normal(size=jw_sp.nnz()))
        gw = ca.DM(gw_sp, rng.normal(size=gw_sp.nnz()))
        r = rng.normal(size=jw_sp.size1())
        got = [np.asarray(x, float) for x in kernel.function(jw, r, gw)]
        want = kernel.reference(np.asarray(jw), r, np.asarray(gw))
        for a, b in zip(got, want, strict=True):
            b = np.reshape(b, a.shape)
            assert np.abs(a - b).max() <= 1e-13 * np.abs(b).max()
        # a limit's row of G is zero after its extent (what the step kernel skips), and the
        # extent is not longer than the row
        g_rows = got[2]
        for row, e in zip(g_rows, kernel.g_extent, strict=True):
            assert not row[e:].any() and (e == 0 or row[e - 1] != 0 or not row.any())
    assert kernel.name in kernel_sources(f"int {kernel.name}(const casadi_real** arg")
    assert kernel_sources("int other(const casadi_real** arg") == ""


def test_s_is_the_double_integrator_step_by_step():
    """w = S u + B x0 (and the plan's states, unpack) against the exact integration of
    piecewise-constant accelerations, interval by interval: alpha, dalpha at every node, to
    round-off."""
    from test_track import config

    from agile_wrist.model import Model
    from agile_wrist.optimal import Method, TrackingNlp
    from agile_wrist.optimal.tracking import U_SCALE

    cfg = config(duration=0.5, tracking={"horizon": 6, "interval": 0.02})
    nlp = TrackingNlp(
        Model(cfg.robot), cfg.task, cfg.limits, 6, 0.02, method=Method("rti", compiled=False)
    )
    rng = np.random.default_rng(5)
    x0, u = rng.normal(size=6), rng.normal(size=18)
    w = nlp._s_matrix @ u + nlp._b_matrix @ x0
    h, acc = 0.02, U_SCALE * u.reshape(-1, 3)
    alpha, dalpha = [x0[:3]], [x0[3:]]
    for a in acc:  # interval by interval
        alpha.append(alpha[-1] + dalpha[-1] * h + 0.5 * a * h**2)
        dalpha.append(dalpha[-1] + a * h)
    alpha, dalpha = np.array(alpha), np.array(dalpha)
    na = 3 * 7
    assert np.abs(w[:na] - alpha.ravel()).max() <= 1e-14
    assert np.abs(w[na : 2 * na] - dalpha.ravel()).max() <= 1e-14  # V_SCALE = 1
    nlp._x0 = x0
    plan = nlp.unpack(u)
    for got, want in zip(plan, (alpha, dalpha, acc), strict=True):
        assert np.abs(got - want).max() <= 1e-14


def _step_case(rng, nu, nq, extent, scale):
    """A random dense QP: H (SPD, or not), g, G zero after each row's extent."""
    root = rng.normal(size=(nu, nu))
    h = scale * (root @ root.T + 0.1 * np.eye(nu))
    g, a = rng.normal(size=nu), rng.normal(size=(nq, nu))
    for r, e in enumerate(extent):
        a[r, e:] = 0.0
    return h, g, a


@pytest.mark.parametrize("scale", [1.0, 1e6])
def test_the_step_kernel_gives_the_free_step_and_the_least_distance_form(scale):
    """StepKernel: d = -(H + mu I)^-1 g, G d; qp = 1 exactly where d breaks a bound; then the
    factor H + mu I = U U', U upper (given as U'), and gz = U^-1 g; FormKernel's M = G U^-T
    and BackKernel's d = U^-T z, so that the QP in z = U' d has H = I. To 1e-10 of their
    size, at two scales of H, random extents and bounds, some infinite."""
    rng = np.random.default_rng(3)
    nu, nq, reg = 12, 30, 1e-10
    extent = rng.integers(0, nu + 1, size=nq)
    kernel = StepKernel(nu, nq, extent)
    form = FormKernel(nu, nq, extent).function
    back = BackKernel(nu).function
    for trial in range(6):
        h, g, a = _step_case(rng, nu, nq, extent, scale)
        d_ref, gd_ref, u_ref = kernel.reference(h, g, a, reg)
        width = np.abs(gd_ref) * (1.5 if trial % 2 else 0.5)  # odd trials: no bound broken
        width += 1e-3 * np.abs(gd_ref).max()
        lo, hi = -width, width
        lo[::5], hi[1::7] = -np.inf, np.inf
        d, gd, qp, ut, gz = (np.asarray(x, float) for x in kernel.function(h, g, a, reg, lo, hi))
        d, gd, gz = d.ravel(), gd.ravel(), gz.ravel()
        assert np.abs(d - d_ref).max() <= 1e-10 * np.abs(d_ref).max()
        assert np.abs(gd - gd_ref).max() <= 1e-10 * np.abs(gd_ref).max()
        broken = bool(np.any((gd_ref < lo) | (gd_ref > hi)))
        assert qp.item() == float(broken) and broken == (trial % 2 == 0)
        if not broken:
            continue
        hr, w = u_ref @ u_ref.T, np.linalg.inv(u_ref).T  # W = U^-T: W' (H + mu I) W = I
        assert not np.triu(ut, 1).any()
        assert np.abs(ut.T - u_ref).max() <= 1e-10 * np.abs(u_ref).max()
        assert np.abs(ut.T @ ut - hr).max() <= 1e-10 * np.abs(hr).max()  # U U'
        m = np.asarray(form(a, ut), float)
        assert np.abs(m - a @ w).max() <= 1e-10 * np.abs(m).max()
        assert np.abs(m.T[np.arange(nu)[:, None] >= extent[None, :]]).max(initial=0) == 0
        assert np.abs(gz - w.T @ g).max() <= 1e-10 * np.abs(gz).max()
        d_back = np.asarray(back(ut, -gz), float).ravel()  # the free step in z is -gz
        assert np.abs(d_back - d_ref).max() <= 1e-10 * np.abs(d_ref).max()
        z = rng.normal(size=nu)
        d_z = np.asarray(back(ut, z), float).ravel()
        assert np.abs(d_z - w @ z).max() <= 1e-10 * np.abs(w @ z).max()
    us = ca.MX.sym("u", nu, nu)  # a structural zero z (CasADi passes no pointer): d = 0
    zero = ca.Function("z", [us], [back(us, ca.DM.zeros(nu))])
    assert np.array_equal(np.asarray(zero(2 * np.eye(nu)), float).ravel(), np.zeros(nu))


def test_the_step_kernel_marks_a_matrix_without_a_factor():
    """Where H + mu I has no Cholesky factor (not positive definite), the step is NaN and no
    QP is asked for: the re-plan ends that iteration as failed."""
    nu, nq = 4, 3
    kernel = StepKernel(nu, nq)
    h = -np.eye(nu)
    out = kernel.function(h, np.ones(nu), np.ones((nq, nu)), 1e-10, -np.ones(nq), np.ones(nq))
    d, gd, qp = (np.asarray(x, float) for x in out[:3])
    assert np.isnan(d).all() and np.isnan(gd).all() and qp.item() == 0.0
    with pytest.raises(ValueError, match="extent"):
        StepKernel(nu, nq, [1, 2])


@pytest.mark.parametrize(("rows", "cols"), [(260, 60), (7, 3)])
def test_the_times_kernel_is_the_product_summed_column_by_column(rows, cols):
    """TimesKernel: A x, each entry the sum over A's columns in order (as the step kernel's
    G d): equal to the bit to that sum written out, within 1e-15 of numpy's; a structural
    zero in (CasADi passes no pointer) gives zeros; a NaN in x reaches its rows."""
    rng = np.random.default_rng(rows)
    a, x = rng.normal(size=(rows, cols)), rng.normal(size=cols)
    kernel = TimesKernel(rows, cols).function
    y = np.asarray(kernel(a, x), float).ravel()
    ordered = np.zeros(rows)
    for j in range(cols):
        ordered += a[:, j] * x[j]
    assert np.array_equal(y, ordered)
    assert np.abs(y - a @ x).max() <= 1e-15 * np.abs(a).sum(axis=1).max() * np.abs(x).max()
    xs = ca.MX.sym("x", cols)
    zero = ca.Function("z", [xs], [kernel(ca.DM.zeros(rows, cols), xs)])
    assert np.array_equal(np.asarray(zero(x), float).ravel(), np.zeros(rows))
    x[1] = np.nan
    assert np.isnan(np.asarray(kernel(a, x), float)).all()


def test_the_selected_rows_are_the_broken_and_the_warm_ones_with_their_rows_of_m():
    """SelectKernel: the rows the unconstrained step breaks (a NaN breaks) and those with a
    nonzero lam0, in slots by extent (longest first), with FormKernel's rows of M = G U^-T to
    the bit, their bounds and multipliers; unused slots a unit row with infinite bounds and
    row -1; more rows than slots: fits = 0 and every slot unused. SpreadKernel puts the
    slots back on their rows."""
    rng = np.random.default_rng(8)
    nu, nq, cap = 12, 30, 6
    extent = rng.integers(0, nu + 1, size=nq)
    h, g, a = _step_case(rng, nu, nq, extent, 1.0)
    ut = np.tril(rng.normal(size=(nu, nu)), -1) + np.diag(rng.uniform(0.5, 2.0, nu))  # U'
    m = np.asarray(FormKernel(nu, nq, extent).function(a, ut), float)
    assert np.abs(m - a @ np.linalg.inv(ut)).max() <= 1e-10 * np.abs(m).max()
    select = SelectKernel(nu, nq, cap, extent).function
    spread = SpreadKernel(nq, cap).function
    gd, lo, hi = np.full(nq, 0.5), -np.ones(nq), np.ones(nq)
    gd[[3, 17]] = [2.0, -3.0]  # broken
    gd[21] = np.nan  # broken
    lo[5] = -np.inf
    lam0 = np.zeros(nq)
    lam0[[9, 17]] = [0.3, -0.2]  # 17 both
    ms, los, his, lams, rows, fits = (np.asarray(x, float) for x in select(a, ut, gd, lo, hi, lam0))
    chosen = [3, 9, 17, 21]
    by_extent = [r for r in np.argsort(-extent, kind="stable") if r in chosen]
    assert fits.item() == 1.0
    assert rows.ravel().tolist() == [*by_extent, -1, -1]
    for slot, r in enumerate(by_extent):
        assert np.array_equal(ms[slot], m[r])  # the same bits
        assert los[slot] == lo[r] and his[slot] == hi[r] and lams[slot] == lam0[r]
    for slot in (4, 5):
        assert np.array_equal(ms[slot], np.eye(nu)[slot % nu])
        assert los[slot] == -np.inf and his[slot] == np.inf and lams[slot] == 0
    back = np.asarray(spread(rows, np.arange(1.0, cap + 1)), float).ravel()
    want = np.zeros(nq)
    want[by_extent] = np.arange(1.0, len(by_extent) + 1)
    assert np.array_equal(back, want)
    gd[:8] = 5.0  # now 11 rows: more than the slots
    ms, los, his, lams, rows, fits = (np.asarray(x, float) for x in select(a, ut, gd, lo, hi, lam0))
    assert fits.item() == 0.0 and (rows == -1).all() and np.isinf(los).all()
    with pytest.raises(ValueError, match="capacity"):
        SelectKernel(nu, nq, nq + 1)


def test_the_chain_kernel_is_d_plus_a_b_on_casadis_pattern():
    """ChainKernel: D + A B on random patterns (A's rows touching a few of B's rows, B's rows
    a few columns, as the node outputs' Jacobians do), on the pattern CasADi gives the sum,
    equal to CasADi's sparse product and sum to round-off and to numpy's dense product;
    with A zero, D to the bit."""
    rng = np.random.default_rng(21)
    rows, m, n = 40, 60, 30
    d_sp, a_sp = _random_pattern(rng, rows, n, 3), _random_pattern(rng, rows, m, 2)
    b_sp = _random_pattern(rng, m, n, 4)
    kernel = ChainKernel(d_sp, a_sp, b_sp)
    f = kernel.function
    for _ in range(3):
        d = ca.DM(d_sp, rng.normal(size=d_sp.nnz()))
        a = ca.DM(a_sp, rng.normal(size=a_sp.nnz()))
        b = ca.DM(b_sp, rng.normal(size=b_sp.nnz()))
        got = f(d, a, b)
        assert got.sparsity() == kernel.sparsity == (d + ca.mtimes(a, b)).sparsity()
        want = np.asarray(d + ca.mtimes(a, b), float)
        dense = kernel.reference(np.asarray(d), np.asarray(a), np.asarray(b))
        scale = np.abs(dense).max()
        assert np.abs(np.asarray(got, float) - want).max() <= 1e-15 * scale
        assert np.abs(np.asarray(got, float) - dense).max() <= 1e-14 * scale
    xs = ca.MX.sym("d", d_sp)
    only_d = ca.Function("only_d", [xs], [f(xs, ca.DM(a_sp, 0.0), ca.DM(b_sp, 1.0))])
    assert np.array_equal(np.asarray(only_d(d), float), np.asarray(d, float))
    with pytest.raises(ValueError, match="columns"):
        ChainKernel(d_sp, a_sp, _random_pattern(rng, m + 1, n, 2))
