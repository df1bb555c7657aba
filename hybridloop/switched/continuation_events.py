"""The stepping loop of a continuation: step control, special points, structure changes, ends.

``Tracker.run`` advances the branch point by point (see ``continuation``). A sign change
of a test function between two points is located by Illinois regula falsi on the predictor
step ``σ ∈ (0, h)``; the located orbit is corrected onto the branch with the same
hyperplane, so it is a point of the branch, not an interpolation. A change of the cycle's
event sequence (a switching plane passing another, or the section; a guard crossing
appearing or vanishing) is bracketed by bisection of the step and ends the branch there,
as does a guard crossing whose normalised speed falls below ``GRAZE``. Leaving the range
between ``start`` and ``stop`` ends it with a final orbit solved at the end value exactly.
"""

from __future__ import annotations

import numpy as np

from .branch import GRAZE, BranchPoint, SpecialPoint, _Solver, make_point

_KINDS = ("fold", "period-doubling", "neimark-sacker")


class Tracker:
    def __init__(self, solver: _Solver, signature: tuple[str, ...]):
        self.solver, self.st = solver, solver.st
        self.signature = signature
        self.points: list[BranchPoint] = []
        self.special: list[SpecialPoint] = []
        self.reason = ""
        lo, hi = sorted((self.st.start, self.st.stop))
        self.lo, self.hi = lo, hi

    def add(self, point: BranchPoint) -> None:
        self.points.append(point)

    # ------------------------------------------------------------------ the loop
    def run(self, u: np.ndarray, t: np.ndarray) -> None:
        sp = self.solver.sp
        h = self.st.step / sp
        h_min, h_max = self.st.min_step / sp, self.st.max_step / sp
        while len(self.points) < self.st.max_points:
            found = self.solver.correct(u + h * t, t)
            if found is not None and found[1].signature != self.signature:
                self._structure_change(u, t, h)
                return
            if found is None:
                h *= 0.5
                if h < h_min:
                    self.reason = (f"step below min_step at {self.solver.family.name} = "
                                   f"{self.points[-1].p:.10g} (the corrector did not converge)")
                    return
                continue
            u_new, mv = found
            if mv.transversality < GRAZE:
                self.reason = (f"grazing: a guard is crossed almost tangentially at "
                               f"{self.solver.family.name} = {u_new[-1] * sp:.10g}")
                return
            iterations = self.solver.iterations
            t_new = self.solver.tangent(mv, t, 1.0)
            point = make_point(self.solver, u_new, mv, t_new)
            self._detect(u, t, h, point)
            if not self.lo <= point.p <= self.hi:
                self._finish(t, point)
                return
            self.add(point)
            u, t = u_new, t_new
            if iterations <= 2:  # quick corrections: lengthen the step
                h = min(h * 1.5, h_max)
            elif iterations >= 5:
                h = max(h * 0.7, h_min)
        self.reason = f"max_points ({self.st.max_points}) reached"

    # ------------------------------------------------------------------ special points
    def _detect(self, u: np.ndarray, t: np.ndarray, h: float, point: BranchPoint) -> None:
        prev = self.points[-1]
        found = []
        for index, kind in enumerate(_KINDS):
            a, b = prev.tests[index], point.tests[index]
            if a == 0.0 or np.sign(a) == np.sign(b):
                continue
            located = self._locate(u, t, h, index, a, b)
            if located is None:
                continue
            if kind == "fold" and prev.tangent[-1] * point.tangent[-1] > 0:
                kind = "branch-point"
            if kind == "neimark-sacker" and not _complex_pair_on_circle(located.multipliers):
                continue
            if not self.lo <= located.p <= self.hi:
                continue
            located.special = kind
            found.append((kind, located))
        # the located orbits are branch points in their own right, in arclength order
        for kind, located in sorted(found, key=lambda item: item[1].sigma):
            self.add(located)
            self.special.append(SpecialPoint(kind, located, len(self.points) - 1))

    def _locate(self, u, t, h, index, fa, fb) -> BranchPoint | None:
        """Root of test function ``index`` in σ ∈ (0, h) (Illinois regula falsi)."""
        lo, hi, best = 0.0, h, None
        side = 0
        for _ in range(40):
            sigma = hi - fb * (hi - lo) / (fb - fa)
            found = self.solver.correct(u + sigma * t, t)
            if found is None:
                return best
            best = make_point(self.solver, found[0], found[1],
                              self.solver.tangent(found[1], t, 1.0))
            best.sigma = sigma
            fs = best.tests[index]
            if fs == 0.0 or abs(hi - lo) < 1e-12 * max(h, 1e-300):
                return best
            if np.sign(fs) == np.sign(fb):
                hi, fb = sigma, fs
                fa = fa / 2 if side == 1 else fa
                side = 1
            else:
                lo, fa = sigma, fs
                fb = fb / 2 if side == -1 else fb
                side = -1
            if abs(hi - lo) < 1e-10 * h:
                return best
        return best

    # ------------------------------------------------------------------ ends
    def _structure_change(self, u: np.ndarray, t: np.ndarray, h: float) -> None:
        """Bisect the step between the last point (old structure) and the changed one."""
        lo, hi, new = 0.0, h, None
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            found = self.solver.correct(u + mid * t, t)
            if found is not None and found[1].signature == self.signature:
                lo = mid
            else:
                hi, new = mid, (found[1].signature if found is not None else new)
            if hi - lo < 1e-9 * h:
                break
        p = (u[-1] + 0.5 * (lo + hi) * t[-1]) * self.solver.sp
        after = "no periodic orbit" if new is None else f"events {list(new)}"
        self.reason = (f"switching structure changed at {self.solver.family.name} ≈ {p:.8g}: "
                       f"events {list(self.signature)} → {after}")

    def _finish(self, t: np.ndarray, point: BranchPoint) -> None:
        """The branch left [start, stop]: the orbit at the end value it crossed."""
        prev = self.points[-1]
        end = self.hi if point.p > self.hi else self.lo
        frac = (end - prev.p) / (point.p - prev.p)
        x = prev.x + frac * (point.x - prev.x)
        found = self.solver.natural(x, end)
        name = self.solver.family.name
        if found is not None:
            u_end, mv = found
            self.add(make_point(self.solver, u_end, mv, self.solver.tangent(mv, t, 1.0)))
        which = "stop" if end == self.st.stop else "start"
        self.reason = f"reached {which} ({name} = {end:g})"


def _complex_pair_on_circle(mu: np.ndarray, tol: float = 1e-3) -> bool:
    return bool(np.any((np.abs(np.imag(mu)) > tol) & (np.abs(np.abs(mu) - 1.0) < tol)))
