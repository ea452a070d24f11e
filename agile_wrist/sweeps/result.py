"""What a sweep returns: its rows, the counts by status, the best case per metric and the
Pareto fronts of its plots."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..config import SweepSpec

STATUSES = ("ok", "infeasible", "singular", "late", "bad_input", "error")


def pareto(rows: list[dict], x: str, y: str) -> list[dict]:
    """The rows no other row beats in both x and y (both minimised), by x."""
    points = [r for r in rows if _number(r.get(x)) and _number(r.get(y))]
    points.sort(key=lambda r: (r[x], r[y]))
    front, best_y = [], math.inf
    for r in points:
        if r[y] < best_y:
            front.append(r)
            best_y = r[y]
    return front


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


@dataclass
class SweepResult:
    spec: SweepSpec
    rows: list[dict]
    total: int
    ran: int
    interrupted: bool
    wall_s: float
    workers: int
    fronts: dict[int, list[dict]] = field(default_factory=dict)

    @property
    def ran_any(self) -> bool:
        """Whether any case computed something (ok, infeasible, singular or late)."""
        return any(r["status"] in ("ok", "infeasible", "singular", "late") for r in self.rows)

    def failures(self) -> list[dict]:
        return [r for r in self.rows if r["status"] in ("bad_input", "error")]

    def most_common_failure(self) -> tuple[int, str]:
        """(how many, the message) of the commonest failure."""
        from collections import Counter

        messages = Counter(str(r.get("message") or r["status"]) for r in self.failures())
        if not messages:
            return 0, ""
        message, count = messages.most_common(1)[0]
        return count, message

    def counts(self) -> dict[str, int]:
        out = dict.fromkeys(STATUSES, 0)
        for r in self.rows:
            out[r["status"]] = out.get(r["status"], 0) + 1
        return out

    def best(self) -> dict[str, dict]:
        """Per metric, the ok case with the smallest value (the largest for feasibility,
        margins and conditioning, where more is better)."""
        larger = ("feasible", "margin", "min_margin", "conditioning", "reachable")
        out = {}
        ok = [r for r in self.rows if r["status"] == "ok"]
        for m in self.spec.metrics:
            candidates = [r for r in ok if _number(r.get(m))]
            if candidates:
                pick = max if m.startswith(larger) else min
                out[m] = pick(candidates, key=lambda r, m=m: r[m])
        return out
