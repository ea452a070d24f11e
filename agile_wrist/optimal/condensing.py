"""Condensing on the double integrator, as C loops: the Gauss-Newton QP of the tracker's
re-plan (optimal.realtime) in the accelerations u, from the sparse Jacobians in the full vector
w = (alpha, vel, acc) = S u + B x0,

    H = S' (2 Jw' Jw) S,   g = S' (2 Jw' r),   G = Gw S,

with S the exact integration of piecewise-constant accelerations (per axis i, interval j,
node k > j: d alpha_k / d u_j = c_a (k - j - 1/2), d vel_k / d u_j = c_v, with
c_a = U h^2 and c_v = U h / V, U and V the transcription's scales). CasADi's generic sparse
products spent 46 % of a re-plan here (1.7 million instructions an iteration at horizon 20,
measured with callgrind); the loops below use S's structure: a row of Jw, Gw or of
2 Jw' Jw times S touches only the intervals before its node, and S' Y is two suffix sums per
axis. StepKernel then regularises H and solves for the QP's unconstrained minimiser by a
dense Cholesky factorisation. Each kernel is a CasADi external (`function`) whose C
(`source`) goes into the re-plan's generated code (sources_for), so the compiled tracker and
`codegen --tracker` run the same loops.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from ..model import C_FLAGS, build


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


def _ints(values) -> str:
    return "{" + ", ".join(str(int(v)) for v in values) + "}" if len(values) else "{0}"


def _sparsity_array(sp: ca.Sparsity) -> list[int]:
    """CasADi's compressed column form of `sp`: nrow, ncol, colind, row."""
    return [sp.size1(), sp.size2(), *sp.colind(), *sp.row()]


def _rows_of(sp: ca.Sparsity):
    """(row, column, nonzero index) of every nonzero of `sp`, row by row."""
    rows, cols = sp.get_triplet()
    order = np.lexsort((np.asarray(cols), np.asarray(rows)))
    return np.asarray(rows)[order], np.asarray(cols)[order], order


# the C of every kernel built in this process, by its symbol: what generated code that calls
# one must be compiled with (sources_for)
_SOURCES: dict[str, str] = {}


def sources_for(code: str) -> str:
    """The C of the kernels that generated `code` declares (CasADi declares an external's
    symbol as `int name(const casadi_real** arg, ...`), to be compiled with it."""
    return "".join(src for name, src in _SOURCES.items() if f"int {name}(const" in code)


_PRELUDE = """
#ifndef casadi_real
#define casadi_real double
#endif
#ifndef casadi_int
#define casadi_int long long int
#endif
#ifndef CASADI_SYMBOL_EXPORT
#define CASADI_SYMBOL_EXPORT
#endif
#include <math.h>
#include <string.h>
"""


def _external_api(name: str, sparsity_in: list[str], sparsity_out: list[str], sz_w: int) -> str:
    """The functions besides `name` itself that casadi.external and CasADi's generated calls
    of an external expect, for a stateless kernel whose sparsity arrays are named
    `name`_sp_<key> and whose work vector has sz_w reals."""

    def cases(keys):
        return "\n".join(f"    case {i}: return {name}_sp_{k};" for i, k in enumerate(keys))

    n_in, n_out = len(sparsity_in), len(sparsity_out)
    return f"""
CASADI_SYMBOL_EXPORT casadi_int {name}_n_in(void) {{ return {n_in}; }}
CASADI_SYMBOL_EXPORT casadi_int {name}_n_out(void) {{ return {n_out}; }}
CASADI_SYMBOL_EXPORT const casadi_int* {name}_sparsity_in(casadi_int i) {{
  switch (i) {{
{cases(sparsity_in)}
    default: return 0;
  }}
}}
CASADI_SYMBOL_EXPORT const casadi_int* {name}_sparsity_out(casadi_int i) {{
  switch (i) {{
{cases(sparsity_out)}
    default: return 0;
  }}
}}
CASADI_SYMBOL_EXPORT int {name}_work(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw,
                                     casadi_int* sz_w) {{
  if (sz_arg) *sz_arg = {n_in};
  if (sz_res) *sz_res = {n_out};
  if (sz_iw) *sz_iw = 0;
  if (sz_w) *sz_w = {sz_w};
  return 0;
}}
CASADI_SYMBOL_EXPORT int {name}_checkout(void) {{ return 0; }}
CASADI_SYMBOL_EXPORT void {name}_release(int mem) {{ (void) mem; }}
CASADI_SYMBOL_EXPORT void {name}_incref(void) {{}}
CASADI_SYMBOL_EXPORT void {name}_decref(void) {{}}
"""


class _Kernel:
    """A C kernel in CasADi's external calling convention: `name` and `source` given by the
    subclass; `function` builds it once (the cache) and records its C for sources_for."""

    name: str
    source: str

    @cached_property
    def function(self) -> ca.Function:
        """The kernel as a casadi Function (a shared library from the cache; raises
        CompilerUnavailable without a C compiler)."""
        library = build(self.source, self.name, C_FLAGS)
        _SOURCES[self.name] = self.source
        return ca.external(self.name, str(library))


class CondensingKernel(_Kernel):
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
        key = repr((layout, _sparsity_array(jw_sp), _sparsity_array(gw_sp)))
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
        pair_x, pair_y, pair_dst = [], [], []
        starts = np.flatnonzero(np.r_[True, jr[1:] != jr[:-1]])
        for s, e in zip(starts, np.r_[starts[1:], jr.size], strict=True):
            for p in range(s, e):
                for q in range(s, e):
                    pair_x.append(jnz[p])
                    pair_y.append(jnz[q])
                    pair_dst.append(hw_index[(jc[p], jc[q])])
        hr_s, hc_s, hnz = _rows_of(hw)
        gr, gc, gnz = _rows_of(gw)
        jw_triplet = jw.get_triplet()
        return {
            "pair_x": pair_x,
            "pair_y": pair_y,
            "pair_dst": pair_dst,
            "jw_col": list(np.asarray(jw_triplet[1])),
            "jw_row": list(np.asarray(jw_triplet[0])),
            "hw_row": list(hr_s),
            "hw_col": list(hc_s),
            "hw_nz": list(hnz),
            "gw_row": list(gr),
            "gw_col": list(gc),
            "gw_nz": list(gnz),
        }

    def _declarations(self) -> str:
        """The C arrays: the tables (_tables) and the inputs' and outputs' sparsities."""
        name, (_, _, nu) = self.name, self.layout.sizes
        tables = "\n".join(
            f"static const int {name}_{key}[{max(len(v), 1)}] = {_ints(v)};"
            for key, v in self._tables.items()
        )
        sp_arrays = {
            "jw": _sparsity_array(self.jw_sp),
            "r": [self.jw_sp.size1(), 1, 1],
            "gw": _sparsity_array(self.gw_sp),
            "h": [nu, nu, 1],
            "g": [nu, 1, 1],
            "gu": [self.gw_sp.size1(), nu, 1],
        }
        return (
            tables
            + "\n"
            + "\n".join(
                f"static const casadi_int {name}_sp_{key}[{len(v)}] = {_ints(v)};"
                for key, v in sp_arrays.items()
            )
        )

    def _s_products(self) -> str:
        """The C of the two products with S the kernel is made of: a row of S added into an
        output row, and S' times a vector by suffix sums."""
        lay, name = self.layout, self.name
        na, nv, nu = lay.sizes
        return f"""
/* out (nrow x {nu}, column-major, leading dimension ld) row `row` += v * (row b of S) */
static void {name}_add_s_row(casadi_real* out, casadi_int ld, casadi_int row, casadi_int b,
                             casadi_real v) {{
  casadi_int j, k, i;
  casadi_real vc, coef, *o;
  if (b < {na}) {{ /* alpha of node k, axis i: c_a (k - j - 1/2) for j < k */
    k = b / 3; i = b % 3;
    vc = v * {lay.c_alpha!r};
    for (j = 0, coef = k - 0.5, o = out + row + ld * i; j < k; ++j, coef -= 1, o += 3 * ld)
      *o += vc * coef;
  }} else if (b < {na + nv}) {{ /* vel of node k: c_v for j < k */
    k = (b - {na}) / 3; i = (b - {na}) % 3;
    vc = v * {lay.c_vel!r};
    for (j = 0, o = out + row + ld * i; j < k; ++j, o += 3 * ld) *o += vc;
  }} else {{ /* acc: the identity */
    out[row + ld * (b - {na + nv})] += v;
  }}
}}

/* row q of out (ld x {nu}) = (S' y)' for y of {na + nv + nu} entries with stride sy: per axis
   the suffix sums of y_alpha, k y_alpha and y_vel over the nodes after each interval */
static void {name}_st_times(const casadi_real* y, casadi_int sy, casadi_real* out,
                            casadi_int ld) {{
  casadi_int i, j, k;
  casadi_real a, b, v, ya;
  for (i = 0; i < 3; ++i) {{
    a = b = v = 0;
    for (j = {lay.n - 1}; j >= 0; --j) {{
      k = j + 1;
      ya = y[sy * (3 * k + i)];
      a += ya;
      b += k * ya;
      v += y[sy * ({na} + 3 * k + i)];
      out[ld * (3 * j + i)] = {lay.c_alpha!r} * (b - (j + 0.5) * a) + {lay.c_vel!r} * v
                              + y[sy * ({na + nv} + 3 * j + i)];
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
        t = self._tables
        sz_w = self.hw_sp.nnz() + (na + nv + nu) * (nu + 1)  # Hw, Y, 2 Jw' r
        return f"""
/* agile-wrist: condensing on the double integrator (optimal/condensing.py) */
{_PRELUDE}
{self._declarations()}

{self._s_products()}
CASADI_SYMBOL_EXPORT int {name}(const casadi_real** arg, casadi_real** res, casadi_int* iw,
                                casadi_real* w, int mem) {{
  const casadi_real *jw = arg[0], *r = arg[1], *gw = arg[2];
  casadi_real *h = res[0], *g = res[1], *gu = res[2];
  casadi_real *hw = w, *y = w + {self.hw_sp.nnz()}, *gw2 = y + {(na + nv + nu) * nu};
  casadi_int p, q;
  (void) iw; (void) mem;
  /* Hw = 2 Jw' Jw on its pattern */
  memset(hw, 0, sizeof(casadi_real) * {self.hw_sp.nnz()});
  for (p = 0; p < {len(t["pair_x"])}; ++p)
    hw[{name}_pair_dst[p]] += 2 * jw[{name}_pair_x[p]] * jw[{name}_pair_y[p]];
  /* Y = Hw S ({na + nv + nu} x {nu}, column-major), row by row of Hw */
  memset(y, 0, sizeof(casadi_real) * {(na + nv + nu) * nu});
  for (p = 0; p < {self.hw_sp.nnz()}; ++p)
    {name}_add_s_row(y, {na + nv + nu}, {name}_hw_row[p], {name}_hw_col[p],
                     hw[{name}_hw_nz[p]]);
  /* H = S' Y, column by column of Y (H is symmetric: its rows are S' Y's columns) */
  if (h) for (q = 0; q < {nu}; ++q) {name}_st_times(y + {na + nv + nu} * q, 1, h + q, {nu});
  /* g = S' (2 Jw' r) */
  if (g) {{
    memset(gw2, 0, sizeof(casadi_real) * {na + nv + nu});
    for (p = 0; p < {self.jw_sp.nnz()}; ++p)
      gw2[{name}_jw_col[p]] += 2 * jw[p] * r[{name}_jw_row[p]];
    {name}_st_times(gw2, 1, g, 1);
  }}
  /* G = Gw S ({nlim} x {nu}, column-major), nonzero by nonzero of Gw */
  if (gu) {{
    memset(gu, 0, sizeof(casadi_real) * {nlim * nu});
    for (p = 0; p < {self.gw_sp.nnz()}; ++p)
      {name}_add_s_row(gu, {nlim}, {name}_gw_row[p], {name}_gw_col[p], gw[{name}_gw_nz[p]]);
  }}
  return 0;
}}

{_external_api(name, ["jw", "r", "gw"], ["h", "g", "gu"], sz_w)}
"""

    def reference(self, jw: np.ndarray, r: np.ndarray, gw: np.ndarray):
        """(H, g, G) by dense products with S: what the kernel must give."""
        s = self.layout.matrix()
        return s.T @ (2 * jw.T @ jw) @ s, s.T @ (2 * jw.T @ r), gw @ s


class StepKernel(_Kernel):
    """(H, g, G, reg) -> (H + mu I, d, G d) for the dense QP of `nu` variables and `nq`
    limits: mu = reg max(1, trace(H) / nu) (DAQP's Cholesky factor then exists at any scale),
    d = -(H + mu I)^-1 g the unconstrained minimiser by a dense Cholesky factorisation (row
    major, so that its inner products run over contiguous memory), all NaN where a pivot is
    not positive. In place of CasADi's sparse LDL' on the dense pattern: 0.38 million
    instructions an iteration at 60 variables (callgrind)."""

    def __init__(self, nu: int, nq: int):
        self.nu, self.nq = nu, nq
        self.name = f"tracking_qp_free_{nu}_{nq}"

    @cached_property
    def source(self) -> str:
        name, nu, nq = self.name, self.nu, self.nq
        return f"""
/* agile-wrist: the QP's unconstrained minimiser (optimal/condensing.py) */
{_PRELUDE}
static const casadi_int {name}_sp_h[3] = {{{nu}, {nu}, 1}};
static const casadi_int {name}_sp_g[3] = {{{nu}, 1, 1}};
static const casadi_int {name}_sp_a[3] = {{{nq}, {nu}, 1}};
static const casadi_int {name}_sp_s[3] = {{1, 1, 1}};
static const casadi_int {name}_sp_q[3] = {{{nq}, 1, 1}};

CASADI_SYMBOL_EXPORT int {name}(const casadi_real** arg, casadi_real** res, casadi_int* iw,
                                casadi_real* w, int mem) {{
  const casadi_real *h = arg[0], *g = arg[1], *a = arg[2];
  casadi_real *hr = res[0], *d = res[1], *ad = res[2];
  casadi_real *l = w, *y = w + {nu * nu};
  casadi_real mu = 0, s, piv;
  casadi_int i, j, k, ok = 1;
  (void) iw; (void) mem;
  for (i = 0; i < {nu}; ++i) mu += h[i + {nu} * i];
  mu = arg[3][0] * fmax(1.0, mu / {nu});
  for (i = 0; i < {nu * nu}; ++i) hr[i] = h[i];
  for (i = 0; i < {nu}; ++i) hr[i + {nu} * i] += mu;
  /* H + mu I = L L', L row by row (l[i * nu + k], k <= i) */
  for (i = 0; i < {nu} && ok; ++i) {{
    for (j = 0; j <= i; ++j) {{
      s = hr[i + {nu} * j];
      for (k = 0; k < j; ++k) s -= l[i * {nu} + k] * l[j * {nu} + k];
      if (j < i) {{
        l[i * {nu} + j] = s / l[j * {nu} + j];
      }} else {{
        if (!(s > 0)) {{ ok = 0; break; }}
        l[i * {nu} + i] = sqrt(s);
      }}
    }}
  }}
  if (ok) {{
    for (i = 0; i < {nu}; ++i) {{ /* L y = -g */
      s = -g[i];
      for (k = 0; k < i; ++k) s -= l[i * {nu} + k] * y[k];
      y[i] = s / l[i * {nu} + i];
    }}
    for (i = {nu - 1}; i >= 0; --i) {{ /* L' d = y, column by column of L' */
      piv = y[i] / l[i * {nu} + i];
      d[i] = piv;
      for (k = 0; k < i; ++k) y[k] -= l[i * {nu} + k] * piv;
    }}
    if (ad) {{
      for (i = 0; i < {nq}; ++i) ad[i] = 0;
      for (j = 0; j < {nu}; ++j)
        for (i = 0; i < {nq}; ++i) ad[i] += a[i + {nq} * j] * d[j];
    }}
  }} else {{
    for (i = 0; i < {nu}; ++i) d[i] = NAN;
    if (ad) for (i = 0; i < {nq}; ++i) ad[i] = NAN;
  }}
  return 0;
}}

{_external_api(name, ["h", "g", "a", "s"], ["h", "g", "q"], nu * nu + nu)}
"""
