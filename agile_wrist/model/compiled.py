"""Compiled evaluation: CasADi-generated C, built with the system compiler and cached.

- `generate_c(f)`: C source and header of a casadi.Function in CasADi's calling convention
  (loadable with `casadi.external(name, library)`), plus `<name>_batch`, a loop over samples
  stored row by row (numpy's (n, k) C layout), for callers outside CasADi.
- `build(code, name)`: a shared library in the cache folder (AGILE_WRIST_CACHE, default
  ~/.cache/agile-wrist), named by a hash of the code and flags, so each is compiled once.
- `CompiledFunction`: the library as a casadi Function (`.function`) and as a batch call on
  numpy arrays with no copies (`.batch`).
- `native_flags()`: the flags that build for this machine's CPU (its vector units), where the
  compiler takes them, with the numbers of the portable build, bit for bit.
- `with_compiler(build, fallback, mode)`: the one policy for a missing C compiler, which
  every caller follows: `false` never compiles; `true` fails with the compiler's reason;
  `auto` falls back to the CasADi virtual machine and says so once in the log.
- `BufferedCall(f)`: a casadi Function called into preallocated numpy arrays, for the
  tracker's calls of a few microseconds, where CasADi's conversions cost more than the work.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import logging
import os
import platform
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

from ..config import CompileMode
from ..errors import AgileWristError
from ..publish import atomic_file

log = logging.getLogger(__name__)
FLAGS = ("-O3", "-fPIC", "-shared")


class CompilerUnavailable(AgileWristError):
    """No working C compiler (set CC, or install gcc/clang)."""


_WARNED: set[str] = set()


def with_compiler(build, fallback, mode: CompileMode = CompileMode.AUTO, what: str = "the model"):
    """(`build()`, None) where C can be compiled, else (`fallback()`, the reason): `mode` OFF
    never calls `build`, ON lets CompilerUnavailable through, AUTO falls back to the CasADi
    virtual machine and logs it once per `what`."""
    if mode is CompileMode.OFF:
        return fallback(), None
    try:
        return build(), None
    except CompilerUnavailable as exc:
        if mode is CompileMode.ON:  # OPTIMIZED falls back as AUTO does
            raise
        if what not in _WARNED:
            _WARNED.add(what)
            log.warning("%s on the CasADi virtual machine (slower): %s", what, exc)
        return fallback(), exc


def _batch_source(f: ca.Function) -> str:
    """C of `<name>_batch(n, in_0, ..., out_0, ...)`: f on n samples, each input and output a
    row-major (n, size) array."""
    name = f.name()
    n_in, n_out = f.n_in(), f.n_out()
    params = ", ".join(
        [f"const casadi_real* in{i}" for i in range(n_in)]
        + [f"casadi_real* out{i}" for i in range(n_out)]
    )
    sizes_in = [f.nnz_in(i) for i in range(n_in)]
    sizes_out = [f.nnz_out(i) for i in range(n_out)]
    set_args = "\n".join(f"    arg[{i}] = in{i} + k * {sizes_in[i]};" for i in range(n_in))
    set_res = "\n".join(f"    res[{i}] = out{i} + k * {sizes_out[i]};" for i in range(n_out))
    return f"""
/* agile-wrist: {name} on n samples, row-major (n, size) arrays; returns 0 on success. */
CASADI_SYMBOL_EXPORT int {name}_batch(casadi_int n, {params}) {{
  casadi_int sz_arg, sz_res, sz_iw, sz_w, k;
  const casadi_real** arg; casadi_real** res; casadi_int* iw; casadi_real* w;
  int flag = 0;
  {name}_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  arg = (const casadi_real**) malloc(sizeof(casadi_real*) * (sz_arg > 0 ? sz_arg : 1));
  res = (casadi_real**) malloc(sizeof(casadi_real*) * (sz_res > 0 ? sz_res : 1));
  iw = (casadi_int*) malloc(sizeof(casadi_int) * (sz_iw > 0 ? sz_iw : 1));
  w = (casadi_real*) malloc(sizeof(casadi_real) * (sz_w > 0 ? sz_w : 1));
  if (!arg || !res || !iw || !w) flag = 1;
  for (k = 0; k < n && !flag; ++k) {{
{set_args}
{set_res}
    if ({name}(arg, res, iw, w, 0)) flag = 1;
  }}
  free(arg); free(res); free(iw); free(w);
  return flag;
}}
"""


# CasADi's casadi_fmax calls libm's fmax, which GCC and Clang do not inline without
# -ffinite-math-only: in the tracker's re-plan 7,400 calls, 2 % of its time (perf, the C
# driver). Inline, the values of glibc's fmax (x where x > y or y is a NaN, else y: at equal
# zeros the second), signed zeros and NaN included (tests/tracker/test_realtime.py).
FMAX_INLINE = (
    "casadi_real casadi_fmax(casadi_real x, casadi_real y) {\n"
    "/* Pre-c99 compatibility */\n"
    "#if __STDC_VERSION__ < 199901L\n"
    "  return x>y ? x : y;\n"
    "#else\n"
    "  return fmax(x, y);\n"
    "#endif\n"
    "}\n",
    "casadi_real casadi_fmax(casadi_real x, casadi_real y) {\n"
    "  return x > y || y != y ? x : y; /* agile-wrist: fmax(x, y), inline */\n"
    "}\n",
)


def generate_c(
    functions: list[ca.Function], basename: str, *, batch: bool = True, options=None
) -> tuple[str, str]:
    """(C source, header) of `functions` in one file named `basename`.c, CasADi's calling
    convention, with `<name>_batch` helpers for the first function when `batch`; `options`:
    more of CasADi's CodeGenerator options. CasADi's fmax is made inline (FMAX_INLINE)."""
    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator(f"{basename}.c", {"with_header": True, **(options or {})})
        for f in functions:
            cg.add(f)
        cg.generate(tmp + os.sep)
        code = Path(tmp, f"{basename}.c").read_text()
        header = Path(tmp, f"{basename}.h").read_text()
    code = code.replace(*FMAX_INLINE)  # where a graph takes a maximum (the re-plan does)
    if batch:
        f = functions[0]
        code += "\n#include <stdlib.h>\n" + _batch_source(f)
        params = ", ".join(
            [f"const casadi_real* in{i}" for i in range(f.n_in())]
            + [f"casadi_real* out{i}" for i in range(f.n_out())]
        )
        decl = f"int {f.name()}_batch(casadi_int n, {params});\n"
        marker = '#ifdef __cplusplus\n} /* extern "C" */'
        header = header.replace(marker, decl + marker) if marker in header else header + decl
    return code, header


def cache_dir() -> Path:
    return Path(os.environ.get("AGILE_WRIST_CACHE", Path.home() / ".cache" / "agile-wrist"))


def compiler() -> str:
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if not cc:
        raise CompilerUnavailable("no C compiler found (set CC or install gcc)")
    return cc


# for this machine's CPU (AVX2 on a recent x86-64: the tracker's re-plan measured 13-19 %
# faster), without fused multiply-adds: GCC and Clang then keep the portable build's rounding
# (checked bit for bit on the re-plan), as they reorder no sum without -ffast-math
NATIVE_FLAGS = ("-march=native", "-ffp-contract=off")
# and 256-bit vectors where the compiler takes the option (x86): GCC tunes an AMD EPYC that
# a virtual machine reports as the first Zen (family 23, model 1) for 128-bit vectors, and
# the re-plan's loops (the Cholesky update, the triangular solves) ran 8-10 % faster with
# 256 (the C driver, p50, eight alternated runs); the same bits, as no sum is reordered
WIDE_VECTORS = ("-mprefer-vector-width=256",)


def _takes(cc: str, flags: tuple[str, ...]) -> bool:
    """Whether the C compiler `cc` compiles a probe with `flags`."""
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp, "probe.c")
        src.write_text("int main(void) { return 0; }\n")
        cmd = [cc, *flags, "-c", str(src), "-o", str(Path(tmp, "probe.o"))]
        return subprocess.run(cmd, capture_output=True).returncode == 0


@functools.cache
def native_flags() -> tuple[str, ...]:
    """NATIVE_FLAGS, with WIDE_VECTORS where the C compiler takes those too; () where it does
    not take NATIVE_FLAGS (then the portable build)."""
    cc = compiler()
    if not _takes(cc, NATIVE_FLAGS):
        log.info("%s does not take %s: the portable build", cc, " ".join(NATIVE_FLAGS))
        return ()
    wide = (*NATIVE_FLAGS, *WIDE_VECTORS)
    return wide if _takes(cc, wide) else NATIVE_FLAGS


@functools.cache
def _host_cpu() -> str:
    """What -march=native builds for, in the cache key: a cache folder shared by machines
    must not give one CPU's build to another."""
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        lines = []
    keys = ("model name", "flags", "Features", "CPU implementer", "CPU part")
    return "\n".join(sorted({ln for ln in lines if ln.startswith(keys)})) or str(platform.uname())


def build(code: str, basename: str, flags=FLAGS, link: tuple[str, ...] = (), before=None) -> Path:
    """The shared library of `code`, compiled once into the cache and reused after; `link`:
    libraries and options after the source (static libraries of solvers the code calls);
    `before()` is called just before a compile (not on a cache hit)."""
    cc = compiler()
    host = [_host_cpu()] if "-march=native" in flags else []
    key = hashlib.sha256("\0".join([code, cc, *flags, *link, *host]).encode()).hexdigest()[:20]
    folder = cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    lib = folder / f"{basename}-{key}.so"
    if lib.exists():
        return lib
    if before is not None:
        before()
    # atomic: concurrent builders race harmlessly, and a failed build leaves nothing
    with tempfile.TemporaryDirectory(dir=folder) as tmp, atomic_file(lib, executable=True) as out:
        src = Path(tmp, f"{basename}.c")
        src.write_text(code)
        proc = subprocess.run(
            [cc, *flags, str(src), "-o", str(out), *link, "-lm"], capture_output=True, text=True
        )
        if proc.returncode != 0:
            raise CompilerUnavailable(f"{cc} failed on generated code: {proc.stderr[-2000:]}")
    log.info("compiled %s", lib)
    return lib


DERIVATIVE_FLAGS = ("-O0", "-fPIC", "-shared")
# solver.compile: optimized. GCC at -O1 on CasADi's straight-line derivative code spends most
# of 18 s in register allocation on one function of 38,000 statements (the Hessian's piece of
# the paper's robot, where -O0 builds in 2 s); with its work values in CasADi's work array
# (avoid_stack) and the function cut into pieces of PIECE_STATEMENTS statements that GCC may
# not inline back, the same -O1 code builds in about 8 s and runs 3.3x faster than -O0's
# (measured on the paper's robot: the Hessian's piece at 51 states 2.2 -> 0.66 ms). No
# contraction into fused multiply-adds, as -O0 has none.
OPTIMIZED_DERIVATIVE_FLAGS = ("-O1", "-ffp-contract=off", "-fPIC", "-shared")
PIECE_STATEMENTS = 250
_BODY = re.compile(
    r"^static int (casadi_f\d+)\(const casadi_real\*\* arg, casadi_real\*\* res, "
    r"casadi_int\* iw, casadi_real\* w, int mem\) \{\n(.*?)\n  return 0;\n\}$",
    re.M | re.S,
)


def split_functions(code: str, statements: int = PIECE_STATEMENTS) -> str:
    """CasADi's generated C with every function body longer than `statements` statements run
    as a sequence of noinline functions of at most that many: the same statements in the same
    order. Only bodies of plain statements (one per line, no declarations or blocks: what
    CasADi writes for an SX Function with avoid_stack) are cut; any other is left whole."""

    def cut(match: re.Match) -> str:
        name, body = match.group(1), match.group(2).split("\n")
        plain = all(
            line.startswith("  ")
            and line.endswith(";")
            and not set("{}") & set(line)
            and not line.lstrip().startswith(("casadi_real ", "casadi_int ", "const "))
            for line in body
        )
        if not plain or len(body) <= statements:
            return match.group(0)
        pieces = [body[k : k + statements] for k in range(0, len(body), statements)]
        signature = "(const casadi_real** arg, casadi_real** res, casadi_real* w)"
        out = [
            f"static __attribute__((noinline)) void {name}_piece{p}{signature} {{\n"
            + "\n".join(piece)
            + "\n}"
            for p, piece in enumerate(pieces)
        ]
        calls = "\n".join(f"  {name}_piece{p}(arg, res, w);" for p in range(len(pieces)))
        head = match.group(0)[: match.group(0).index("\n")]
        return "\n".join(out) + f"\n{head}\n{calls}\n  return 0;\n}}"

    return _BODY.sub(cut, code)


def with_derivatives(f: ca.Function, optimized: bool = False, before=None) -> ca.Function:
    """`f` compiled with its Jacobian (jac_<name>, for the constraint Jacobian), its reverse
    derivative (adj1_<name>) and that one's Jacobian (jac_adj1_<name>), which CasADi calls
    for the Hessian of the Lagrangian: 39k instructions per point for the inverse dynamics,
    against 71k for the Jacobian of the Jacobian (measured: Hessian 4.6 ms against 12 ms per
    Ipopt iteration at 50 nodes). At -O0 (a build of about 2 s; whole at -O1, 18 s), or
    with `optimized` at -O1 in short pieces (OPTIMIZED_DERIVATIVE_FLAGS: about 8 s);
    `before()` is called before a compile (build)."""
    adj = f.reverse(1)
    functions = [f, f.jacobian(), adj, adj.jacobian()]
    name = f"{f.name()}_derivatives"
    if optimized:
        code, _ = generate_c(functions, name, batch=False, options={"avoid_stack": True})
        lib = build(split_functions(code), name, OPTIMIZED_DERIVATIVE_FLAGS, before=before)
    else:
        code, _ = generate_c(functions, name, batch=False)
        lib = build(code, name, DERIVATIVE_FLAGS, before=before)
    return ca.external(f.name(), str(lib))


class CompiledFunction:
    """A casadi Function compiled to C: `.function` (casadi.external, same name and calling
    convention) and `.batch(*arrays)` on row-major numpy arrays of n samples."""

    def __init__(self, f: ca.Function, basename: str | None = None):
        self.name = f.name()
        self._sizes_in = [f.nnz_in(i) for i in range(f.n_in())]
        self._sizes_out = [f.nnz_out(i) for i in range(f.n_out())]
        code, _ = generate_c([f], basename or self.name)
        self.library = build(code, basename or self.name)
        self.function = ca.external(self.name, str(self.library))
        lib = ctypes.CDLL(str(self.library))
        self._batch = getattr(lib, f"{self.name}_batch")
        pointer = ctypes.POINTER(ctypes.c_double)
        self._batch.argtypes = [ctypes.c_longlong] + [pointer] * (
            len(self._sizes_in) + len(self._sizes_out)
        )
        self._batch.restype = ctypes.c_int

    def batch(self, *inputs: np.ndarray) -> list[np.ndarray]:
        """Evaluate on n samples: inputs of shape (n, size_in), outputs (n, size_out)."""
        arrays = [np.ascontiguousarray(x, dtype=np.float64) for x in inputs]
        n = arrays[0].shape[0]
        for x, size in zip(arrays, self._sizes_in, strict=True):
            if x.shape != (n, size):
                raise ValueError(f"expected an array of shape ({n}, {size}), got {x.shape}")
        outs = [np.empty((n, size)) for size in self._sizes_out]
        pointer = ctypes.POINTER(ctypes.c_double)
        flag = self._batch(n, *[x.ctypes.data_as(pointer) for x in arrays + outs])
        if flag:
            raise RuntimeError(f"{self.name}_batch failed")
        return outs


class BufferedCall:
    """A casadi.Function evaluated into preallocated numpy arrays (Function.buffer): no
    conversion of its arguments or outputs, which costs more than the arithmetic at these
    sizes. Arguments: arrays of the inputs' shapes (or their column-major ravel). Returns
    scalars as floats, vectors as 1-D arrays and matrices as 2-D (dense inputs and outputs
    only)."""

    def __init__(self, f: ca.Function):
        self.f = f
        self._buffer, self._trigger = f.buffer()
        self._in = [np.zeros(f.nnz_in(i)) for i in range(f.n_in())]
        self._out = []
        for i in range(f.n_out()):
            rows, cols = f.size_out(i)
            out = np.zeros((rows, cols), order="F") if cols > 1 else np.zeros(rows)
            self._out.append(out)
            self._buffer.set_res(i, memoryview(out.reshape(-1, order="F")))
        for i, arr in enumerate(self._in):
            self._buffer.set_arg(i, memoryview(arr))

    def __call__(self, *args):
        for buf, arg in zip(self._in, args, strict=True):
            buf[:] = np.ravel(arg, order="F")  # CasADi stores matrices column by column
        self._trigger()
        if self._buffer.ret():
            raise RuntimeError(f"{self.f.name()} failed (return code {self._buffer.ret()})")
        return [float(out[0]) if out.size == 1 else out.copy() for out in self._out]
