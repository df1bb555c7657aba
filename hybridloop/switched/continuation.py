"""Pseudo-arclength continuation of periodic orbits of switched systems: ``P(x; p) − x = 0``.

Unknowns ``u = (x/s_x, p/s_p)`` (state and parameter scaled to comparable size). From a
point ``u_k`` with unit tangent ``t_k`` (the null vector of ``J = [M − I, ∂P/∂p]``, ``M`` the
monodromy with jump Jacobians and saltation matrices, ``∂P/∂p`` exact from the switching-time
sensitivity, see ``sensitivity``) the **predictor** is ``u_k + h t_k`` and the **corrector**
is Newton's method on ``[P(x; p) − x; t_k·(u − u_k − h t_k)] = 0``. The step ``h`` grows
after quick corrections and halves after failed ones (``min_step`` ends the branch).

Along the branch the test functions ``det(M − I)`` (a multiplier through +1),
``det(M + I)`` (through −1) and ``∏_{i<j}(μ_i μ_j − 1)`` (a pair with ``μ_i μ_j = 1``) are
watched; a sign change between two points is located by a root in the predictor step
(Illinois regula falsi, each trial corrected onto the branch). A root of ``det(M − I)``
where the tangent's ``dp`` changes sign is a **fold**, else a **branch point**; a root of
the pair product is a **Neimark–Sacker** point when the pair is complex (else a neutral
saddle, not reported). The branch stops where the cycle's event sequence changes or a
guard is crossed almost tangentially (``grazing``), naming the reason. At a period
doubling, ``period_two_branch`` starts the branch of ``P∘P`` along the −1 eigenvector.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import HybridloopError
from .branch import Branch, Settings, SpecialPoint, _Solver, first_point, make_point
from .continuation_events import Tracker
from .sensitivity import Family, cycle_map


def continue_branch(family: Family, x0, st: Settings, *, x_scale: float | None = None,
                    start: tuple[np.ndarray, np.ndarray, float] | None = None) -> Branch:
    """The branch of periodic orbits from ``x0`` at ``st.start`` towards ``st.stop``.

    ``start`` = (x, tangent in scaled coordinates, p) begins elsewhere (a branch switch):
    the first point is corrected on the hyperplane through (x, p) normal to the tangent.
    """
    x = first_point(family, x0, st)[0] if start is None else np.asarray(start[0], float)
    solver = _Solver(family, st, x_scale or max(1.0, float(np.max(np.abs(x)))))
    if start is None:
        u, mv = solver.natural(x, st.start)
        t = solver.tangent(mv, None, np.sign(st.stop - st.start) or 1.0)
    else:
        found = solver.correct(np.append(x / solver.sx, start[2] / solver.sp), start[1])
        if found is None:
            raise HybridloopError("the branch switch did not converge onto the new branch")
        u, mv = found
        t = solver.tangent(mv, start[1], 1.0)
    tracker = Tracker(solver, mv.signature)
    tracker.add(make_point(solver, u, mv, t))
    tracker.run(u, t)
    return Branch(family.name, tracker.points, tracker.special, tracker.reason, st.cycles,
                  mv.signature)


def period_two_branch(family: Family, branch: Branch, special: SpecialPoint, st: Settings,
                      epsilon: float | None = None) -> Branch:
    """The period-2 branch born at a period doubling: ``P∘P`` continued from the −1 direction."""
    if special.kind != "period-doubling":
        raise HybridloopError(f"a period-2 branch starts at a period doubling, not a "
                              f"{special.kind}")
    pt = special.point
    mv = cycle_map(family, pt.x, pt.p, dt=st.dt, cycles=branch.cycles)
    mu, vecs = np.linalg.eig(mv.monodromy)
    v = np.real(vecs[:, int(np.argmin(np.abs(mu + 1.0)))])
    scale = max(1.0, float(np.max(np.abs(pt.x))))
    v = v / np.linalg.norm(v)
    eps = epsilon if epsilon is not None else st.step / (abs(st.stop - st.start) or 1.0)
    st2 = Settings(**{**st.__dict__, "cycles": 2 * branch.cycles})
    tangent = np.append(v, 0.0)
    branch2 = continue_branch(family, None, st2, x_scale=scale,
                              start=(pt.x + eps * scale * v, tangent, pt.p))
    return branch2
