"""The condensing kernel of the tracker's re-plan (optimal.condensing): its C loops against
dense products with S, and S against the double integrator integrated step by step."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from agile_wrist.optimal.condensing import CondensingKernel, DoubleIntegrator, sources_for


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
    assert kernel.name in sources_for(f"int {kernel.name}(const casadi_real** arg")
    assert sources_for("int other(const casadi_real** arg") == ""


def test_s_is_the_double_integrator_step_by_step():
    """w = S u + B x0 against the exact integration of piecewise-constant accelerations,
    interval by interval: alpha, dalpha at every node, to round-off."""
    from test_track import config

    from agile_wrist.model import Model
    from agile_wrist.optimal import Method, TrackingNlp

    cfg = config(duration=0.5, tracking={"horizon": 6, "interval": 0.02})
    nlp = TrackingNlp(
        Model(cfg.robot), cfg.task, cfg.limits, 6, 0.02, method=Method("rti", compiled=False)
    )
    rng = np.random.default_rng(5)
    x0, u = rng.normal(size=6), rng.normal(size=18)
    w = nlp._s_matrix @ u + nlp._b_matrix @ x0
    nlp._x0 = x0
    alpha, dalpha, _ = nlp.unpack(u)
    na = 3 * 7
    assert np.abs(w[:na] - alpha.ravel()).max() <= 1e-14
    assert np.abs(w[na : 2 * na] - dalpha.ravel()).max() <= 1e-14  # V_SCALE = 1
