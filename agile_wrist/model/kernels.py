"""Hand-written C kernels in CasADi's external calling convention: the plumbing they share.

A kernel is a stateless C function `name(arg, res, iw, w, mem)` with the entry points
`casadi.external` and CasADi's generated calls of an external expect (external_api). CKernel
builds it once into the cache (compiled.build) and records its C, so that generated code that
calls it can be compiled with it (kernel_sources). The tracker's condensing, QP-step and chain
rule kernels (optimal.condensing) and the controller's plan sampling (simulation) are such
kernels.
"""

from __future__ import annotations

from functools import cached_property

import casadi as ca

from .compiled import FLAGS, build

# the C of every kernel built in this process, by its symbol: what generated code that calls
# one must be compiled with (kernel_sources)
_SOURCES: dict[str, str] = {}


def kernel_sources(code: str) -> str:
    """The C of the kernels that generated `code` declares (CasADi declares an external's
    symbol as `int name(const casadi_real** arg, ...`), to be compiled with it."""
    return "".join(src for name, src in _SOURCES.items() if f"int {name}(const" in code)


C_PRELUDE = """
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


def c_ints(values) -> str:
    """A C initialiser of integers ({0} for none: C has no empty arrays)."""
    return "{" + ", ".join(str(int(v)) for v in values) + "}" if len(values) else "{0}"


def sparsity_array(sp: ca.Sparsity) -> list[int]:
    """CasADi's compressed column form of `sp`: nrow, ncol, colind, row."""
    return [sp.size1(), sp.size2(), *sp.colind(), *sp.row()]


def arrays_c(name: str, tables: dict[str, list[int]], sparsities: dict[str, list[int]]) -> str:
    """C of a kernel's constant arrays: its integer tables `name`_<key> and its sparsity
    arrays `name`_sp_<key> (sparsity_array's form), which external_api's functions return."""
    return "\n".join(
        [
            *(
                f"static const int {name}_{key}[{max(len(v), 1)}] = {c_ints(v)};"
                for key, v in tables.items()
            ),
            *(
                f"static const casadi_int {name}_sp_{key}[{len(v)}] = {c_ints(v)};"
                for key, v in sparsities.items()
            ),
        ]
    )


def dense_sparsities_c(name: str, shapes: dict[str, tuple[int, int]]) -> str:
    """C of the compressed sparsity arrays `name`_sp_<key> of dense matrices (rows, cols):
    CasADi's short form {rows, cols, 1}, which external_api's sparsity functions return."""
    return "\n".join(
        f"static const casadi_int {name}_sp_{k}[3] = {{{r}, {c}, 1}};"
        for k, (r, c) in shapes.items()
    )


def external_api(name: str, sparsity_in: list[str], sparsity_out: list[str], sz_w: int) -> str:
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


class CKernel:
    """A C kernel in CasADi's external calling convention: `name` and `source` given by the
    subclass; `function` builds it once (the cache) and records its C for kernel_sources."""

    name: str
    source: str
    flags: tuple[str, ...] = FLAGS

    @cached_property
    def function(self) -> ca.Function:
        """The kernel as a casadi Function (a shared library from the cache; raises
        CompilerUnavailable without a C compiler)."""
        library = build(self.source, self.name, self.flags)
        _SOURCES[self.name] = self.source
        return ca.external(self.name, str(library))
