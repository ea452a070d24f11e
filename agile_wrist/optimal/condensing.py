"""Condensing on the double integrator, as C loops: the Gauss-Newton QP of the tracker's
re-plan (optimal.realtime) in the accelerations u, from the sparse Jacobians in the full vector
w = (alpha, vel, acc) = S u + B x0,

    H = S' (2 Jw' Jw) S,   g = S' (2 Jw' r),   G = Gw S,

with S the exact integration of piecewise-constant accelerations (per axis i, interval j,
node k > j: d alpha_k / d u_j = c_a (k - j - 1/2), d vel_k / d u_j = c_v, with
c_a = U h^2 and c_v = U h / V, U and V the transcription's scales). CasADi's generic sparse
products spent 46 % of a re-plan here (1.7 million instructions an iteration at horizon 20,
measured with callgrind); the loops below use S's structure: S' times a vector (a row of
Hw, or of Gw, all of Gw's rows at once) is suffix sums over the nodes, per axis, and a row
of G is zero after the intervals before its node. ChainKernel chains the model's node
Jacobians into Jw and Gw on their fixed patterns. StepKernel then regularises H, solves for
the QP's unconstrained minimiser by a dense Cholesky factorisation and, where that breaks a
limit, gives the QP in the least-distance form DAQP solves, so that DAQP does not factor H
and form H^-1/2 G' itself: its rows G U^-T formed for the rows that can bind (SelectKernel,
SpreadKernel back) or for all (FormKernel), and its solution taken back to the step
(BackKernel). Each kernel is a CasADi external (`function`, model.kernels) whose C
(`source`) goes into the re-plan's generated code (kernel_sources), so the compiled tracker
and `codegen --tracker` run the same loops.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from ..model import (
    C_PRELUDE,
    CKernel,
    arrays_c,
    c_ints,
    dense_sparsities_c,
    external_api,
    sparsity_array,
)


@dataclass(frozen=True)
class DoubleIntegrator:
    """The layout of w: alpha (3 (n+1)), vel (3 (n+1)), acc (3 n), node by node, with
    vel = dalpha / V and acc = ddalpha / U; `n` intervals of `h`."""

    n: int
    h: float
    u_scale: float
    v_scale: float

    @property
    def sizes(self) -> tuple[int, int, int]:
        return 3 * (self.n + 1), 3 * (self.n + 1), 3 * self.n

    @property
    def c_alpha(self) -> float:
        return self.u_scale * self.h**2

    @property
    def c_vel(self) -> float:
        return self.u_scale * self.h / self.v_scale

    def matrix(self) -> np.ndarray:
        """S (w per scaled acceleration): the formula the kernel's loops use."""
        na, nv, nu = self.sizes
        s = np.zeros((na + nv + nu, nu))
        for j in range(self.n):
            for i in range(3):
                col = 3 * j + i
                for k in range(j + 1, self.n + 1):
                    s[3 * k + i, col] = self.c_alpha * (k - j - 0.5)
                    s[na + 3 * k + i, col] = self.c_vel
                s[na + nv + col, col] = 1.0
        return s


def _rows_of(sp: ca.Sparsity):
    """(row, column, nonzero index) of every nonzero of `sp`, row by row."""
    rows, cols = sp.get_triplet()
    order = np.lexsort((np.asarray(cols), np.asarray(rows)))
    return np.asarray(rows)[order], np.asarray(cols)[order], order


class CondensingKernel(CKernel):
    """(jw, r, gw) -> (H, g, G) for Jacobians of the sparsities `jw_sp` (residuals x w) and
    `gw_sp` (limits x w): H (nu x nu), g (nu), G (limits x nu) dense. Its C symbol is named by
    a hash of the layout and the patterns."""

    def __init__(self, layout: DoubleIntegrator, jw_sp, gw_sp):
        self.layout = layout
        self.jw_sp, self.gw_sp = jw_sp, gw_sp
        na, nv, nu = layout.sizes
        if jw_sp.size2() != na + nv + nu or gw_sp.size2() != na + nv + nu:
            raise ValueError("the Jacobians' columns must be the layout's w")
        self.hw_sp = ca.mtimes(ca.DM(jw_sp, 1.0).T, ca.DM(jw_sp, 1.0)).sparsity()  # Jw' Jw
        key = repr((layout, sparsity_array(jw_sp), sparsity_array(gw_sp)))
        self.name = "tracking_condense_" + hashlib.sha256(key.encode()).hexdigest()[:12]

    # --- the tables the loops read (all from the sparsity patterns, fixed at build) ---

    @cached_property
    def _tables(self) -> dict[str, list[int]]:
        jw, hw, gw = self.jw_sp, self.hw_sp, self.gw_sp
        # 2 Jw' Jw: for each residual row, every pair of its nonzeros adds to one of Hw's
        jr, jc, jnz = _rows_of(jw)
        hw_index = {}
        hr, hc = hw.get_triplet()
        for k, (a, b) in enumerate(zip(hr, hc, strict=True)):
            hw_index[(a, b)] = k
        # on the upper triangle only: Hw is symmetric to the bit ((2 x) y = (2 y) x, the rows
        # in the same order), its lower triangle copied (mirror_src -> mirror_dst)
        pair_x, pair_y, pair_dst = [], [], []
        starts = np.flatnonzero(np.r_[True, jr[1:] != jr[:-1]])
        for s, e in zip(starts, np.r_[starts[1:], jr.size], strict=True):
            for p in range(s, e):
                for q in range(s, e):
                    if jc[p] <= jc[q]:
                        pair_x.append(jnz[p])
                        pair_y.append(jnz[q])
                        pair_dst.append(hw_index[(jc[p], jc[q])])
        lower = [(k, hw_index[(b, a)]) for (a, b), k in hw_index.items() if a > b]
        jw_triplet = jw.get_triplet()
        return {
            "pair_x": pair_x,
            "pair_y": pair_y,
            "pair_dst": pair_dst,
            "mirror_dst": [k for k, _ in lower],
            "mirror_src": [k for _, k in lower],
            "hw_colind": list(hw.colind()),
            "hw_rows": list(hw.row()),
            "jw_col": list(np.asarray(jw_triplet[1])),
            "jw_row": list(np.asarray(jw_triplet[0])),
            "gw_colind": list(gw.colind()),
            "gw_rows": list(gw.row()),
        }

    def _declarations(self) -> str:
        """The C arrays: the tables (_tables) and the inputs' and outputs' sparsities."""
        name, (_, _, nu) = self.name, self.layout.sizes
        sp_arrays = {
            "jw": sparsity_array(self.jw_sp),
            "r": [self.jw_sp.size1(), 1, 1],
            "gw": sparsity_array(self.gw_sp),
            "h": [nu, nu, 1],
            "g": [nu, 1, 1],
            "gu": [self.gw_sp.size1(), nu, 1],
        }
        return arrays_c(name, self._tables, sp_arrays)

    def _s_products(self) -> str:
        """The C of the products with S, by suffix sums over the nodes: X S for a sparse X
        (Y = Hw S and G = Gw S), and S' times vectors (H and g), up to four at once
        (four independent chains of additions, where one chain waits on each addition
        before the next)."""
        lay, name = self.layout, self.name
        na, nv, nu = lay.sizes
        return f"""
/* out (nrow x {nu}, column-major) = X S for X (nrow x {na + nv + nu}) in compressed columns
   (x, col, row): per axis i, with the suffix sums over the nodes k > j of X's alpha columns
   (sa), k times them (sb) and its vel columns (sv), out[:, 3 j + i] = c_a (sb - (j + 1/2)
   sa) + c_v sv + X's acc column 3 j + i: every entry written once, down contiguous columns
   (zero past a row's last node, where its sums are still zero). sa: work of 3 nrow. */
static void {name}_times_s(const casadi_real* x, const int* col, const int* row,
                           casadi_int nrow, casadi_real* out, casadi_real* sa) {{
  casadi_real *sb = sa + nrow, *sv = sb + nrow, *o, cj;
  casadi_int i, j, q, c, el;
  for (i = 0; i < 3; ++i) {{
    memset(sa, 0, sizeof(casadi_real) * 3 * nrow);
    for (j = {lay.n - 1}; j >= 0; --j) {{
      q = 3 * (j + 1) + i; /* alpha of node j + 1 */
      for (el = col[q]; el < col[q + 1]; ++el) {{
        sa[row[el]] += x[el];
        sb[row[el]] += (j + 1) * x[el];
      }}
      q += {na}; /* its vel */
      for (el = col[q]; el < col[q + 1]; ++el) sv[row[el]] += x[el];
      q = 3 * j + i;
      o = out + nrow * q;
      cj = j + 0.5;
      for (c = 0; c < nrow; ++c)
        o[c] = {lay.c_alpha!r} * (sb[c] - cj * sa[c]) + {lay.c_vel!r} * sv[c];
      for (el = col[q + {na + nv}]; el < col[q + {na + nv + 1}]; ++el) o[row[el]] += x[el];
    }}
  }}
}}

/* entries r < count of each row q of out (ld x {nu}) = (S' y_r)' for count <= 4 vectors y_r =
   y + sq r of {na + nv + nu} entries: per axis the suffix sums of y_alpha, k y_alpha and
   y_vel over the nodes after each interval, the vectors' chains interleaved (each its own
   operations in the same order: one chain alone waits on each addition before the next) */
static void {name}_st_times(const casadi_real* y, casadi_int sq, casadi_int count,
                            casadi_real* out, casadi_int ld) {{
  casadi_int i, j, k, r;
  casadi_real a[4], b[4], v[4], ya;
  for (i = 0; i < 3; ++i) {{
    for (r = 0; r < count; ++r) a[r] = b[r] = v[r] = 0;
    for (j = {lay.n - 1}; j >= 0; --j) {{
      k = j + 1;
      for (r = 0; r < count; ++r) {{
        ya = y[sq * r + 3 * k + i];
        a[r] += ya;
        b[r] += k * ya;
        v[r] += y[sq * r + {na} + 3 * k + i];
        out[r + ld * (3 * j + i)] = {lay.c_alpha!r} * (b[r] - (j + 0.5) * a[r])
                                    + {lay.c_vel!r} * v[r] + y[sq * r + {na + nv} + 3 * j + i];
      }}
    }}
  }}
}}
"""

    @cached_property
    def source(self) -> str:
        """C of the kernel in CasADi's external calling convention (self-contained)."""
        lay, name = self.layout, self.name
        na, nv, nu = lay.sizes
        nlim = self.gw_sp.size1()
        t, nw = self._tables, na + nv + nu
        # Hw, Y, 2 Jw' r, the suffix sums of Hw's or Gw's columns
        sz_w = self.hw_sp.nnz() + nw * (nu + 1) + 3 * max(nw, nlim)
        return f"""
/* agile-wrist: condensing on the double integrator (optimal/condensing.py) */
{C_PRELUDE}
{self._declarations()}

{self._s_products()}
CASADI_SYMBOL_EXPORT int {name}(const casadi_real** arg, casadi_real** res, casadi_int* iw,
                                casadi_real* w, int mem) {{
  const casadi_real *jw = arg[0], *r = arg[1], *gw = arg[2];
  casadi_real *h = res[0], *g = res[1], *gu = res[2];
  casadi_real *hw = w, *y = w + {self.hw_sp.nnz()}, *gw2 = y + {nw * nu}, *sums = gw2 + {nw};
  casadi_int p, q;
  (void) iw; (void) mem;
  /* Hw = 2 Jw' Jw on its pattern: the upper triangle, then the lower copied */
  memset(hw, 0, sizeof(casadi_real) * {self.hw_sp.nnz()});
  for (p = 0; p < {len(t["pair_x"])}; ++p)
    hw[{name}_pair_dst[p]] += 2 * jw[{name}_pair_x[p]] * jw[{name}_pair_y[p]];
  for (p = 0; p < {len(t["mirror_dst"])}; ++p)
    hw[{name}_mirror_dst[p]] = hw[{name}_mirror_src[p]];
  /* Y = Hw S ({nw} x {nu}, column-major; Hw's columns are its rows) */
  {name}_times_s(hw, {name}_hw_colind, {name}_hw_rows, {nw}, y, sums);
  /* H = S' Y, column by column of Y, four at a time (H is symmetric: its rows are S' Y's
     columns) */
  if (h)
    for (q = 0; q < {nu}; q += 4)
      {name}_st_times(y + {nw} * q, {nw}, q + 4 <= {nu} ? 4 : {nu} - q, h + q, {nu});
  /* g = S' (2 Jw' r) */
  if (g) {{
    memset(gw2, 0, sizeof(casadi_real) * {na + nv + nu});
    for (p = 0; p < {self.jw_sp.nnz()}; ++p)
      gw2[{name}_jw_col[p]] += 2 * jw[p] * r[{name}_jw_row[p]];
    {name}_st_times(gw2, 0, 1, g, 1);
  }}
  /* G = Gw S ({nlim} x {nu}, column-major) */
  if (gu) {name}_times_s(gw, {name}_gw_colind, {name}_gw_rows, {nlim}, gu, sums);
  return 0;
}}

{external_api(name, ["jw", "r", "gw"], ["h", "g", "gu"], sz_w)}
"""

    @cached_property
    def g_extent(self) -> list[int]:
        """Per limit, the number of leading columns of its row of G = Gw S that can be
        nonzero (a limit at node k depends on the accelerations before k): the rest are zero
        in the kernel's G."""
        s = self.layout.matrix() != 0
        last = np.array([np.flatnonzero(r).max() + 1 if r.any() else 0 for r in s])
        rows, cols = self.gw_sp.get_triplet()
        extent = np.zeros(self.gw_sp.size1(), int)
        np.maximum.at(extent, np.asarray(rows, int), last[np.asarray(cols, int)])
        return [int(e) for e in extent]

    def reference(self, jw: np.ndarray, r: np.ndarray, gw: np.ndarray):
        """(H, g, G) by dense products with S: what the kernel must give."""
        s = self.layout.matrix()
        return s.T @ (2 * jw.T @ jw) @ s, s.T @ (2 * jw.T @ r), gw @ s


class ChainKernel(CKernel):
    """(D, A, B) -> D + A B for sparse D (rows x n), A (rows x m) and B (m x n) of fixed
    patterns, on the pattern of the sum: the chain rule of the re-plan's linearisation (D the
    residuals' or limits' Jacobian in w directly, A theirs in the node outputs, B the node
    outputs' in w). A few thousand products a linearisation, where CasADi's generic sparse
    product and projection clear and scatter a dense column for every column of B (25 % of
    the instructions of a re-plan that binds no limit). Each entry of the product is summed
    over A's columns in order, then added to D's (CasADi's order)."""

    def __init__(self, d_sp: ca.Sparsity, a_sp: ca.Sparsity, b_sp: ca.Sparsity):
        if a_sp.size1() != d_sp.size1() or b_sp.size2() != d_sp.size2():
            raise ValueError("D + A B: D must have A's rows and B's columns")
        if a_sp.size2() != b_sp.size1():
            raise ValueError("D + A B: A's columns must be B's rows")
        self.d_sp, self.a_sp, self.b_sp = d_sp, a_sp, b_sp
        total = ca.MX.sym("d", d_sp) + ca.mtimes(ca.MX.sym("a", a_sp), ca.MX.sym("b", b_sp))
        self.sparsity = total.sparsity()
        key = repr([sparsity_array(sp) for sp in (d_sp, a_sp, b_sp)])
        self.name = "tracking_chain_" + hashlib.sha256(key.encode()).hexdigest()[:12]

    @cached_property
    def _tables(self) -> dict[str, list[int]]:
        """Per nonzero of the sum: D's nonzero there (or -1) and its products' (A, B) nonzero
        pairs, by A's column."""
        out_rows, out_cols = self.sparsity.get_triplet()
        index = {(r, c): k for k, (r, c) in enumerate(zip(out_rows, out_cols, strict=True))}
        d_src = [-1] * len(index)
        d_rows, d_cols = self.d_sp.get_triplet()
        for k, (r, c) in enumerate(zip(d_rows, d_cols, strict=True)):
            d_src[index[(r, c)]] = k
        a_rows, a_cols = self.a_sp.get_triplet()
        b_colind, b_row = self.b_sp.colind(), self.b_sp.row()
        b_by_row: dict[int, list[tuple[int, int]]] = {}
        for c in range(self.b_sp.size2()):
            for k in range(b_colind[c], b_colind[c + 1]):
                b_by_row.setdefault(b_row[k], []).append((c, k))
        pairs: list[list[tuple[int, int, int]]] = [[] for _ in index]
        for ka, (r, s) in enumerate(zip(a_rows, a_cols, strict=True)):
            for c, kb in b_by_row.get(s, []):
                pairs[index[(r, c)]].append((s, ka, kb))
        start, pa, pb = [0], [], []
        for entry in pairs:
            for _, ka, kb in sorted(entry):
                pa.append(ka)
                pb.append(kb)
            start.append(len(pa))
        return {"d_src": d_src, "start": start, "pa": pa, "pb": pb}

    @cached_property
    def source(self) -> str:
        name, t = self.name, self._tables
        sp_arrays = {
            key: sparsity_array(sp)
            for key, sp in (
                ("d", self.d_sp),
                ("a", self.a_sp),
                ("b", self.b_sp),
                ("o", self.sparsity),
            )
        }
        return f"""
/* agile-wrist: the linearisation's chain rule, D + A B on fixed patterns (optimal/condensing.py) */
{C_PRELUDE}
{arrays_c(name, t, sp_arrays)}

CASADI_SYMBOL_EXPORT int {name}(const casadi_real** arg, casadi_real** res, casadi_int* iw,
                                casadi_real* w, int mem) {{
  const casadi_real *d = arg[0], *a = arg[1], *b = arg[2];
  casadi_real *out = res[0], s;
  casadi_int o, k;
  (void) iw; (void) w; (void) mem;
  if (!out) return 0;
  for (o = 0; o < {self.sparsity.nnz()}; ++o) {{
    s = 0;
    if (a && b)
      for (k = {name}_start[o]; k < {name}_start[o + 1]; ++k)
        s += a[{name}_pa[k]] * b[{name}_pb[k]];
    out[o] = {name}_d_src[o] >= 0 && d ? d[{name}_d_src[o]] + s : s;
  }}
  return 0;
}}

{external_api(name, ["d", "a", "b"], ["o"], 0)}
"""

    def reference(self, d: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """D + A B, dense, by numpy."""
        return d + a @ b


class StepKernel(CKernel):
    """(H, g, G, reg, lba, uba) -> (d, G d, qp, U', gz) for the dense QP of `nu` variables and
    `nq` limits, min 1/2 d' (H + mu I) d + g' d s.t. lba <= G d <= uba, mu = reg max(1,
    trace(H) / nu) (so that the factor exists at any scale):

    - H + mu I = U U' by a dense Cholesky factorisation with U upper triangular (row major,
      right-looking, so that its updates run over contiguous memory), and d = -(H + mu I)^-1
      g, the unconstrained minimiser, with G d; all NaN and qp = 0 where a pivot is not
      positive;
    - qp = 1 where d breaks a limit (or G d is NaN). Only then the factor is given (as a
      CasADi matrix U', lower triangular: U row major), so that the QP in z = U' d is
      DAQP's least-distance problem: min 1/2 z'z + gz' z s.t. lba <= M z <= uba, with gz =
      U^-1 g and M = G U^-T, d = U^-T z (BackKernel), the multipliers the QP's. Given H = I,
      DAQP neither factors H nor forms M (its set-up was 40 % of a re-plan that binds a
      limit). M's rows are formed where the QP needs them, by triangular solves on U: those
      that can bind (SelectKernel), all of them where those are not enough (FormKernel).
      U^-T itself is never formed (it was half of this kernel's time). Where qp = 0, U' is
      left as it is.

    `extent`: see FormKernel."""

    def __init__(self, nu: int, nq: int, extent=None):
        self.nu, self.nq = nu, nq
        self.extent = _extent(nu, nq, extent)
        key = hashlib.sha256(repr(self.extent).encode()).hexdigest()[:8]
        self.name = f"tracking_qp_step_{nu}_{nq}_{key}"

    # the sparsity array of each input (h, g, a, reg, lba, uba) and output (d, G d, qp, U', gz)
    _inputs, _outputs = ["h", "g", "a", "s", "q", "q"], ["g", "q", "s", "h", "g"]

    @cached_property
    def source(self) -> str:
        name, nu, nq = self.name, self.nu, self.nq
        sp_c = dense_sparsities_c(
            name, {"h": (nu, nu), "g": (nu, 1), "a": (nq, nu), "s": (1, 1), "q": (nq, 1)}
        )
        return f"""
/* agile-wrist: the QP's unconstrained minimiser and least-distance form (optimal/condensing.py) */
{C_PRELUDE}
{sp_c}

{_lower_solve_c(name, nu)}
/* H + mu I = U U', U upper triangular, row major (u[i * nu + k], k >= i); 0 where a pivot
   is not positive. Right-looking, from the last column: each column's pivot, the column
   divided by it, then the rank-one update of the rows above, every inner loop an axpy over
   contiguous memory (no chain of dependent additions, which held the dot-product form to
   one addition per 4 cycles). */
static int {name}_factor(const casadi_real* h, casadi_real mu, casadi_real* restrict u,
                         casadi_real* restrict col) {{
  casadi_int i, j, k;
  casadi_real piv, c;
  for (i = 0; i < {nu}; ++i)
    for (k = i; k < {nu}; ++k) u[i * {nu} + k] = h[i + {nu} * k] + (i == k ? mu : 0);
  for (j = {nu - 1}; j >= 0; --j) {{
    if (!(u[j * {nu} + j] > 0)) return 0;
    piv = sqrt(u[j * {nu} + j]);
    u[j * {nu} + j] = piv;
    for (i = 0; i < j; ++i) col[i] = u[i * {nu} + j] = u[i * {nu} + j] / piv;
    for (i = 0; i < j; ++i) {{ /* rows above: a[i][k] -= U[i][j] U[k][j], i <= k < j */
      c = col[i];
      for (k = i; k < j; ++k) u[i * {nu} + k] -= c * col[k];
    }}
  }}
  return 1;
}}

{_dense_times_c(name, nq, nu)}
CASADI_SYMBOL_EXPORT int {name}(const casadi_real** arg, casadi_real** res, casadi_int* iw,
                                casadi_real* w, int mem) {{
  const casadi_real *h = arg[0], *g = arg[1], *a = arg[2], *lo = arg[4], *hi = arg[5];
  casadi_real *d = res[0], *ad = res[1], *qp = res[2], *wi = res[3], *gz = res[4];
  casadi_real *u = w, *y = w + {nu * nu}, *col = y + {nu}, *gd = col + {nu}, *rd = gd + {nq};
  casadi_real mu = 0, s;
  casadi_int i, k, need = 0;
  (void) iw; (void) mem;
  for (i = 0; i < {nu}; ++i) mu += h[i + {nu} * i];
  mu = arg[3][0] * fmax(1.0, mu / {nu});
  if (!{name}_factor(h, mu, u, col)) {{
    for (i = 0; i < {nu}; ++i) d[i] = NAN;
    if (ad) for (i = 0; i < {nq}; ++i) ad[i] = NAN;
    if (gz) for (i = 0; i < {nu}; ++i) gz[i] = NAN;
    if (qp) qp[0] = 0;
    return 0;
  }}
  for (i = {nu - 1}; i >= 0; --i) {{ /* U y = -g: y = -gz, the free step in z */
    s = -g[i];
    for (k = i + 1; k < {nu}; ++k) s -= u[i * {nu} + k] * y[k];
    y[i] = s / u[i * {nu} + i];
  }}
  for (i = 0; i < {nu}; ++i) d[i] = y[i];
  if (gz) for (i = 0; i < {nu}; ++i) gz[i] = -y[i];
  for (i = 0; i < {nu}; ++i) rd[i] = 1 / u[i * {nu} + i];
  {name}_lower_solve(u, rd, d, 0); /* U' d = y */
  {name}_times(a, d, gd);
  for (i = 0; i < {nq}; ++i) need |= !(gd[i] >= lo[i] && gd[i] <= hi[i]); /* NaN: false */
  if (ad) for (i = 0; i < {nq}; ++i) ad[i] = gd[i];
  if (qp) qp[0] = need;
  if (need && wi) /* U row major, its strict lower part zero (never written by the factor) */
    for (i = 0; i < {nu}; ++i)
      for (k = 0; k < {nu}; ++k) wi[i * {nu} + k] = k >= i ? u[i * {nu} + k] : 0;
  return 0;
}}

{external_api(name, self._inputs, self._outputs, nu * nu + 3 * nu + nq)}
"""

    def reference(self, h, g, a, reg):
        """(d, G d, U) by numpy: the minimiser and the factor the kernel must give."""
        nu = self.nu
        hr = h + reg * max(1.0, np.trace(h) / nu) * np.eye(nu)
        flip = np.eye(nu)[::-1]
        u = flip @ np.linalg.cholesky(flip @ hr @ flip) @ flip  # upper: hr = U U'
        d = -np.linalg.solve(hr, g)
        return d, a @ d, u


def _extent(nu: int, nq: int, extent) -> list[int]:
    out = [nu] * nq if extent is None else [int(e) for e in extent]
    if len(out) != nq or not all(0 <= e <= nu for e in out):
        raise ValueError(f"extent: {nq} column counts in [0, {nu}]")
    return out


def _lower_solve_c(name: str, nu: int) -> str:
    return f"""
/* U' x = b in place (U upper, row major; rd: the reciprocals of its diagonal, so that no
   division sits in the chain from one row to the next): x overwrites b, column by column */
static void {name}_lower_solve(const casadi_real* restrict u, const casadi_real* restrict rd,
                               casadi_real* restrict b, casadi_int from) {{
  casadi_int i, k;
  casadi_real piv;
  for (i = from; i < {nu}; ++i) {{
    piv = b[i] * rd[i];
    b[i] = piv;
    for (k = i + 1; k < {nu}; ++k) b[k] -= u[i * {nu} + k] * piv;
  }}
}}
"""


def _form_c(name: str, nu: int, nq: int, cap: int) -> str:
    """C of `name`_form: rows of M = G U^-T (G nq x nu, column-major; U upper triangular, row
    major: StepKernel's factor) for n rows of G sorted by extent, longest first (rows[i];
    cnt[l]: how many of them reach column l), row i of them written to out[dest[i] + ld j].
    mp (cap x nu) and acc (cap): work, cap >= n. Each row m of M solves U m' = g' from its
    last column: m_k = (g_k - sum_(l > k) U[k, l] m_l) / U[k, k], for all n rows at once,
    column by column of M, each term an axpy over the rows that reach column l (contiguous:
    the compiler vectorises them); m is zero after a row's extent, as g is. Each entry is
    summed in the order of l over its own row alone, so that a row's entries are the same
    bits whichever rows are formed with it."""
    return f"""
static void {name}_form(const casadi_real* restrict a, const casadi_real* restrict u,
                        const int* rows, casadi_int n, const int* cnt, const int* dest,
                        casadi_int ld, casadi_real* restrict out, casadi_real* restrict mp,
                        casadi_real* restrict acc) {{
  casadi_int i, k, l, m, c;
  casadi_real ukl, rk;
  const casadi_real* restrict ml;
  for (k = {nu - 1}; k >= 0; --k) {{
    m = cnt[k]; /* the rows that reach column k */
    for (i = 0; i < m; ++i) acc[i] = a[rows[i] + {nq} * k];
    for (l = k + 1; l < {nu}; ++l) {{ /* acc -= U[k, l] M[:, l] over the rows that reach l */
      c = cnt[l];
      ukl = u[k * {nu} + l];
      ml = mp + {cap} * l;
      for (i = 0; i < c; ++i) acc[i] -= ukl * ml[i];
    }}
    rk = 1 / u[k * {nu} + k];
    for (i = 0; i < m; ++i) mp[i + {cap} * k] = acc[i] * rk;
    for (i = 0; i < m; ++i) out[dest[i] + ld * k] = mp[i + {cap} * k];
    for (; i < n; ++i) out[dest[i] + ld * k] = 0;
  }}
}}
"""


class FormKernel(CKernel):
    """(G, U') -> M = G U^-T, the least-distance form's constraint matrix (StepKernel's
    factor U) for all `nq` rows of G.

    `extent[r]`: the number of leading columns of G's row r that can be nonzero (a limit at a
    node depends on the accelerations before it): with U^-T lower triangular, row r of M is
    zero after them too and costs extent[r]^2 / 2, not nu^2 / 2."""

    def __init__(self, nu: int, nq: int, extent=None):
        self.nu, self.nq = nu, nq
        self.extent = _extent(nu, nq, extent)
        key = hashlib.sha256(repr(self.extent).encode()).hexdigest()[:8]
        self.name = f"tracking_qp_form_{nu}_{nq}_{key}"

    @cached_property
    def source(self) -> str:
        name, nu, nq = self.name, self.nu, self.nq
        extent = np.asarray(self.extent)
        perm = np.argsort(-extent, kind="stable")  # the rows by extent, longest first
        count = [int((extent > col).sum()) for col in range(nu)]
        return f"""
/* agile-wrist: the least-distance form's M = G U^-T, every row (optimal/condensing.py) */
{C_PRELUDE}
{dense_sparsities_c(name, {"a": (nq, nu), "h": (nu, nu)})}
static const int {name}_perm[{nq}] = {c_ints(perm)};
static const int {name}_count[{nu}] = {c_ints(count)};
{_form_c(name, nu, nq, nq)}
CASADI_SYMBOL_EXPORT int {name}(const casadi_real** arg, casadi_real** res, casadi_int* iw,
                                casadi_real* w, int mem) {{
  (void) iw; (void) mem;
  if (!res[0]) return 0;
  {name}_form(arg[0], arg[1], {name}_perm, {nq}, {name}_count, {name}_perm, {nq}, res[0], w,
              w + {nq * nu});
  return 0;
}}

{external_api(name, ["a", "h"], ["a"], nq * nu + nq)}
"""


class SelectKernel(CKernel):
    """(G, U', G d, lba, uba, lam0) -> (M_s, lba_s, uba_s, lam0_s, rows, fits): the QP on the
    rows that can bind, in `capacity` slots: the rows the unconstrained step d breaks and
    those with a nonzero multiplier in lam0 (the working set DAQP starts from), their rows of
    M = G U^-T (the same bits as FormKernel's), bounds and multipliers, in slots by extent
    (longest first); rows[s] the row in slot s. An unused slot holds a unit row with infinite
    bounds (never active) and rows[s] = -1. Where more rows than slots are selected, fits = 0
    and every slot is unused. A QP on fewer rows has the larger feasible set: its minimiser is
    the whole QP's where it keeps the other rows (realtime._selected checks)."""

    def __init__(self, nu: int, nq: int, capacity: int, extent=None):
        self.nu, self.nq, self.capacity = nu, nq, int(capacity)
        if not 1 <= self.capacity <= nq:
            raise ValueError(f"capacity: between 1 and {nq} slots")
        self.extent = _extent(nu, nq, extent)
        key = hashlib.sha256(repr(self.extent).encode()).hexdigest()[:8]
        self.name = f"tracking_qp_select_{nu}_{nq}_{self.capacity}_{key}"

    _inputs = ["a", "h", "q", "q", "q", "q"]
    _outputs = ["m", "k", "k", "k", "k", "s"]

    @cached_property
    def source(self) -> str:
        name, nu, nq, cap = self.name, self.nu, self.nq, self.capacity
        extent = np.asarray(self.extent)
        perm = np.argsort(-extent, kind="stable")  # the rows by extent, longest first
        sp_c = dense_sparsities_c(
            name,
            {
                "a": (nq, nu),
                "h": (nu, nu),
                "q": (nq, 1),
                "m": (cap, nu),
                "k": (cap, 1),
                "s": (1, 1),
            },
        )
        return f"""
/* agile-wrist: the rows of the QP that can bind (optimal/condensing.py) */
{C_PRELUDE}
{sp_c}
static const int {name}_perm[{nq}] = {c_ints(perm)};
static const int {name}_extent[{nq}] = {c_ints(extent)};
{_form_c(name, nu, nq, cap)}
CASADI_SYMBOL_EXPORT int {name}(const casadi_real** arg, casadi_real** res, casadi_int* iw,
                                casadi_real* w, int mem) {{
  const casadi_real *a = arg[0], *u = arg[1], *gd = arg[2], *lo = arg[3], *hi = arg[4];
  const casadi_real *lam0 = arg[5];
  casadi_real *ms = res[0], *los = res[1], *his = res[2], *lams = res[3], *rows = res[4];
  int sel[{cap}], cnt[{nu}], dest[{cap}];
  casadi_int i, r, s, j, l, p, n = 0;
  (void) iw; (void) mem;
  for (i = 0; i < {nq}; ++i) {{ /* by extent, longest first: the order _form needs */
    r = {name}_perm[i];
    if (!(gd[r] >= lo[r] && gd[r] <= hi[r]) || (lam0 && lam0[r] != 0)) {{ /* NaN: selected */
      if (n < {cap}) sel[n] = (int) r;
      ++n;
    }}
  }}
  if (res[5]) res[5][0] = n <= {cap};
  if (n > {cap}) n = 0;
  for (p = n, l = 0; l < {nu}; ++l) {{ /* cnt[l]: the selected rows that reach column l */
    while (p > 0 && {name}_extent[sel[p - 1]] <= l) --p;
    cnt[l] = (int) p;
  }}
  for (s = 0; s < n; ++s) dest[s] = (int) s;
  if (ms) {{
    if (n) {name}_form(a, u, sel, n, cnt, dest, {cap}, ms, w, w + {cap * nu});
    for (s = n; s < {cap}; ++s)
      for (j = 0; j < {nu}; ++j) ms[s + {cap} * j] = j == s % {nu};
  }}
  for (s = 0; s < {cap}; ++s) {{
    r = s < n ? sel[s] : -1;
    if (los) los[s] = r < 0 ? -INFINITY : lo[r];
    if (his) his[s] = r < 0 ? INFINITY : hi[r];
    if (lams) lams[s] = r < 0 || !lam0 ? 0 : lam0[r];
    if (rows) rows[s] = (casadi_real) r;
  }}
  return 0;
}}

{external_api(name, self._inputs, self._outputs, cap * nu + cap)}
"""


class SpreadKernel(CKernel):
    """(rows, x) -> y (`nq`): y[rows[s]] = x[s] for the `capacity` slots of SelectKernel,
    unused slots (rows[s] < 0) skipped, the other entries of y zero."""

    def __init__(self, nq: int, capacity: int):
        self.nq, self.capacity = nq, int(capacity)
        self.name = f"tracking_qp_spread_{nq}_{self.capacity}"

    @cached_property
    def source(self) -> str:
        name, nq, cap = self.name, self.nq, self.capacity
        return f"""
/* agile-wrist: a QP's multipliers on its slots back to the rows (optimal/condensing.py) */
{C_PRELUDE}
{dense_sparsities_c(name, {"k": (cap, 1), "q": (nq, 1)})}
CASADI_SYMBOL_EXPORT int {name}(const casadi_real** arg, casadi_real** res, casadi_int* iw,
                                casadi_real* w, int mem) {{
  casadi_int i, r;
  (void) iw; (void) w; (void) mem;
  if (!res[0]) return 0;
  for (i = 0; i < {nq}; ++i) res[0][i] = 0;
  if (!arg[0] || !arg[1]) return 0;
  for (i = 0; i < {cap}; ++i) {{
    r = (casadi_int) arg[0][i];
    if (r >= 0 && r < {nq}) res[0][r] = arg[1][i];
  }}
  return 0;
}}

{external_api(name, ["k", "k"], ["q"], 0)}
"""


class BackKernel(CKernel):
    """(U', z) -> d = U^-T z: the least-distance QP's solution back to the step (StepKernel's
    factor U, upper triangular, row major), by one triangular solve U' d = z in place of
    the product with U^-T, which is never formed. A structural zero z gives zeros."""

    def __init__(self, nu: int):
        self.nu = nu
        self.name = f"tracking_qp_back_{nu}"

    @cached_property
    def source(self) -> str:
        name, nu = self.name, self.nu
        return f"""
/* agile-wrist: the least-distance QP's solution back to the step (optimal/condensing.py) */
{C_PRELUDE}
{dense_sparsities_c(name, {"h": (nu, nu), "g": (nu, 1)})}

{_lower_solve_c(name, nu)}
CASADI_SYMBOL_EXPORT int {name}(const casadi_real** arg, casadi_real** res, casadi_int* iw,
                                casadi_real* w, int mem) {{
  casadi_int i;
  (void) iw; (void) mem;
  if (!res[0]) return 0;
  for (i = 0; i < {nu}; ++i) res[0][i] = arg[1] ? arg[1][i] : 0;
  if (!arg[1]) return 0;
  if (!arg[0]) {{ /* no factor: no step */
    for (i = 0; i < {nu}; ++i) res[0][i] = NAN;
    return 0;
  }}
  for (i = 0; i < {nu}; ++i) w[i] = 1 / arg[0][i * {nu} + i];
  {name}_lower_solve(arg[0], w, res[0], 0);
  return 0;
}}

{external_api(name, ["h", "g"], ["g"], nu)}
"""


def _dense_times_c(name: str, rows: int, cols: int) -> str:
    """C of `name`_times(a, x, y): y = A x for a dense A (rows x cols, column-major), column
    by column of A (axpys over contiguous memory, which the compiler vectorises), each entry
    summed in the order of the columns."""
    return f"""
/* y = A x, column by column of A */
static void {name}_times(const casadi_real* restrict a, const casadi_real* restrict x,
                         casadi_real* restrict y) {{
  casadi_int i, j;
  for (i = 0; i < {rows}; ++i) y[i] = 0;
  for (j = 0; j < {cols}; ++j)
    for (i = 0; i < {rows}; ++i) y[i] += a[i + {rows} * j] * x[j];
}}
"""


class TimesKernel(CKernel):
    """(A, x) -> A x for a dense A of `rows` x `cols`, column by column of A (axpys over
    contiguous memory, which the compiler vectorises). CasADi's generated product runs along
    A's rows with a stride of a column and stores the sum at every step: G d at the bench's
    260 x 60 took 8 % of a re-plan that binds no limit."""

    def __init__(self, rows: int, cols: int):
        self.rows, self.cols = rows, cols
        self.name = f"tracking_times_{rows}_{cols}"

    @cached_property
    def source(self) -> str:
        name, rows, cols = self.name, self.rows, self.cols
        return f"""
/* agile-wrist: a dense matrix times a vector (optimal/condensing.py) */
{C_PRELUDE}
{dense_sparsities_c(name, {"a": (rows, cols), "x": (cols, 1), "y": (rows, 1)})}

{_dense_times_c(name, rows, cols)}
CASADI_SYMBOL_EXPORT int {name}(const casadi_real** arg, casadi_real** res, casadi_int* iw,
                                casadi_real* w, int mem) {{
  casadi_int i;
  (void) iw; (void) w; (void) mem;
  if (!res[0]) return 0;
  if (!arg[0] || !arg[1]) {{ /* a structural zero */
    for (i = 0; i < {rows}; ++i) res[0][i] = 0;
    return 0;
  }}
  {name}_times(arg[0], arg[1], res[0]);
  return 0;
}}

{external_api(name, ["a", "x"], ["y"], 0)}
"""
