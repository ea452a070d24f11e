"""Base parameters: the combinations of the parameters that the closed chain can identify.

Y (stacked at many states) is reduced by QR with column pivoting: the first r pivots are the
independent columns Y_b, the others depend on them, Y_d = Y_b K, so Y pi = Y_b beta with
beta = pi_b + K pi_d. Each base parameter is named by its lead parameter and what merges
into it ("distal_A.Izz + 0.0049 platform.mx"); a parameter whose column is zero everywhere
never enters the drive torques and vanishes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

RANK_TOL = 1e-9  # relative to the largest pivot


def pivoted_qr(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R, permutation) of A P = Q R, the largest remaining column first (Businger-Golub, by
    Householder reflections)."""
    r = np.array(a, float, copy=True)
    m, n = r.shape
    perm = np.arange(n)
    norms = (r**2).sum(axis=0)
    for k in range(min(m, n)):
        j = k + int(np.argmax(norms[k:]))
        r[:, [k, j]], perm[[k, j]], norms[[k, j]] = r[:, [j, k]], perm[[j, k]], norms[[j, k]]
        x = r[k:, k]
        alpha = -np.copysign(np.linalg.norm(x), x[0] if x[0] != 0 else 1.0)
        v = x.copy()
        v[0] -= alpha
        vv = v @ v
        if vv > 0:
            r[k:, k:] -= np.outer(2 * v / vv, v @ r[k:, k:])
        norms[k + 1 :] = (r[k + 1 :, k + 1 :] ** 2).sum(axis=0)
    return np.triu(r[: min(m, n)]), perm


@dataclass(frozen=True)
class BaseParameters:
    """independent: indices of the lead parameters; dependent: the others; K (r x d):
    beta = pi[independent] + K pi[dependent]; names of the base parameters; vanished: the
    parameters that never enter."""

    independent: np.ndarray
    dependent: np.ndarray
    K: np.ndarray
    names: tuple[str, ...]
    vanished: tuple[str, ...]

    @property
    def count(self) -> int:
        return self.independent.size

    def of(self, pi: np.ndarray) -> np.ndarray:
        """beta of a parameter vector."""
        return pi[self.independent] + self.K @ pi[self.dependent]

    def columns(self, y: np.ndarray) -> np.ndarray:
        """The base regressor Y_b of a regressor Y (rows, p)."""
        return y[:, self.independent]


def base_parameters(y: np.ndarray, names: tuple[str, ...], tol: float = RANK_TOL):
    """The base parameters of the stacked regressor y (rows, p), named from `names`."""
    scale = np.sqrt((y**2).sum(axis=0))
    zero = scale <= tol * scale.max()
    r_mat, perm = pivoted_qr(y / np.where(zero, 1.0, scale))
    diag = np.abs(np.diag(r_mat))
    rank = int((diag > tol * diag.max()).sum())
    lead, rest = perm[:rank], perm[rank:]
    k_scaled = np.linalg.solve(r_mat[:rank, :rank], r_mat[:rank, rank:])
    k = k_scaled * scale[rest][None, :] / scale[lead][:, None]
    k[np.abs(k) < 1e-12 * max(1.0, np.abs(k).max(initial=0.0))] = 0.0
    base_names = []
    for i, j in enumerate(lead):
        terms = [names[j]]
        for c, d in zip(k[i], rest, strict=True):
            if c != 0.0 and not zero[d]:
                terms.append(f"{'-' if c < 0 else '+'} {abs(c):.4g} {names[d]}")
        base_names.append(" ".join(terms))
    vanished = tuple(names[d] for d in rest if zero[d])
    return BaseParameters(lead, rest, k, tuple(base_names), vanished)
