"""NumPy/SciPy reference integrators of switched systems (the Taichi batch is tested against them).

``integrate`` is fixed-step RK4 with segment-exact stepping: every known switching time is
a step boundary, each segment is cut into equal steps no longer than ``dt``. State guards
are located inside a step: the guard is sampled on the cubic Hermite dense output (with a
check of each local extremum, so a dip below the threshold and back inside one step is
not missed), then the root is polished on the true RK4 sub-step from the step start, so
the state used after the event satisfies the guard to round-off. With ``variational`` the
fundamental matrix Φ is integrated alongside (``dΦ/dt = ∂f/∂x Φ``) and multiplied by the
jump Jacobian at switching planes and by the saltation matrix at state guards.
The net work ``W = −∫F v dt`` is integrated as an extra RK4 component.

``integrate_scipy`` uses ``scipy.integrate.solve_ivp``, restarting at every switch.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.errors import HybridloopError
from ..core.phase import steps_for
from .jumps import IDENTITY
from .modes import inputs
from .system import StateGuard, Switch, SwitchedSystem

_SUB = 8  # guard samples per step on the dense output


@dataclass
class Event:
    t: float
    name: str
    kind: str  # "switch", "guard" or "section"
    mode_before: str
    mode_after: str
    x_minus: np.ndarray
    x_plus: np.ndarray
    guard_value: float = 0.0
    direction: float = 0.0


@dataclass
class Solution:
    """End state, work, events, optional samples and fundamental matrix of one integration."""

    t_final: float
    x_final: np.ndarray
    mode_final: str
    work: float
    events: list[Event] = field(default_factory=list)
    t: np.ndarray | None = None
    x: np.ndarray | None = None
    force: np.ndarray | None = None
    mode: list[str] | None = None
    monodromy: np.ndarray | None = None
    terminated: bool = False


class _Flow:
    """Augmented state z = [x, W, vec Φ] of one mode and its RK4 step."""

    def __init__(self, system: SwitchedSystem, variational: bool):
        self.system = system
        self.n = system.dim
        self.variational = variational

    def deriv(self, mode: str, t: float, z: np.ndarray) -> np.ndarray:
        n = self.n
        m = self.system.modes[mode]
        L, v = inputs(self.system.length, t)
        x = z[:n]
        out = [m.rhs(t, x, L, v), [-m.force(t, x, L, v) * v]]
        if self.variational:
            out.append((m.jacobian(t, x, L, v) @ z[n + 1:].reshape(n, n)).ravel())
        return np.concatenate(out)

    def step(self, mode: str, t: float, z: np.ndarray, h: float,
             k1: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(z(t+h), k1): one classical RK4 step."""
        k1 = self.deriv(mode, t, z) if k1 is None else k1
        k2 = self.deriv(mode, t + 0.5 * h, z + 0.5 * h * k1)
        k3 = self.deriv(mode, t + 0.5 * h, z + 0.5 * h * k2)
        k4 = self.deriv(mode, t + h, z + h * k3)
        return z + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4), k1


def integrate(system: SwitchedSystem, x0, t0: float, t1: float, *, dt: float,
              mode: str | None = None, samples=None, variational: bool = False,
              max_events: int = 100000) -> Solution:
    """Integrate from ``t0`` (events at ``t0`` are applied first) to ``t1`` (events at ``t1`` not).

    ``mode`` defaults to the mode active just before ``t0``. ``samples`` (sorted times in
    [t0, t1)) records state, force and mode; a sample at a switching time is taken after the
    jump. Returns a ``Solution``; ``monodromy`` is ∂x(t1)/∂x(t0) when ``variational``.
    """
    run = _Run(system, np.asarray(x0, dtype=float), t0, mode or system.mode_before(t0),
               dt, samples, variational, max_events)
    for t_ev, switches in [*system.schedule(t0, t1), (t1, [])]:
        if run.flow(t_ev):
            break
        for sw in switches:
            run.apply_switch(t_ev, sw)
    return run.solution()


class _Run:
    def __init__(self, system, x0, t0, mode, dt, samples, variational, max_events):
        self.system, self.flow_ = system, _Flow(system, variational)
        n = system.dim
        if x0.shape != (n,):
            raise HybridloopError(f"initial state has shape {x0.shape}, expected ({n},)")
        self.z = np.concatenate([x0, [0.0], np.eye(n).ravel() if variational else []])
        self.t, self.mode, self.dt, self.n = t0, mode, dt, n
        self.events: list[Event] = []
        self.samples = np.asarray([] if samples is None else samples, dtype=float)
        self.rec_t, self.rec_x, self.rec_f, self.rec_m = [], [], [], []
        self.si, self.max_events, self.terminated = 0, max_events, False
        self.fired: set[int] = set()

    # -- smooth flow with state guards
    def flow(self, t_end: float) -> bool:
        """Integrate to ``t_end``; True if a terminal guard stopped the run."""
        guards = self.system.guards
        while self.t < t_end - 1e-13 * max(1.0, abs(t_end)):
            nsteps = steps_for(t_end - self.t, self.dt)
            h = (t_end - self.t) / nsteps
            restart = False
            for _ in range(nsteps):
                z_new, k1 = self.flow_.step(self.mode, self.t, self.z, h)
                for theta, guard, value, direction in self._hits(guards, h, k1, z_new):
                    if not guard.resets:  # a section: record, keep the step sequence
                        z_hit = self.flow_.step(self.mode, self.t, self.z, theta * h)[0]
                        self._section(guard, self.t + theta * h, z_hit[:self.n], value,
                                      direction)
                        if guard.terminal:
                            self._record_samples(self.t, theta * h)
                            self.z, self.t = z_hit, self.t + theta * h
                            return True
                        continue
                    self._record_samples(self.t, theta * h)
                    self.z = self.flow_.step(self.mode, self.t, self.z, theta * h)[0]
                    self.t += theta * h
                    if self._reset(guard, value, direction):
                        return True
                    restart = True
                    break
                if restart:
                    break
                self._record_samples(self.t, h)
                self.z, self.t = z_new, self.t + h
                self.fired.clear()
            if not restart:
                self.t = t_end
        return False

    def _hits(self, guards, h, k1, z_new) -> list:
        """Crossings of the active guards in this step, sorted by θ."""
        active = [(i, g) for i, g in enumerate(guards) if g.active(self.mode)]
        if not active:
            return []
        f0, f1 = k1[:self.n], self.flow_.deriv(self.mode, self.t + h, z_new)[:self.n]
        hits = [(theta, g, value, direction) for i, g in active
                for theta, value, direction in self._crossings(i, g, h, f0, z_new[:self.n], f1)]
        return sorted(hits, key=lambda item: item[0])

    def _crossings(self, index: int, guard: StateGuard, h: float, f0, x1, f1):
        """Sorted (θ, residual, direction) of this guard's crossings in (0, 1] of the step."""
        x0, t0 = self.z[:self.n], self.t

        def hermite(theta):
            a, b = theta, theta * theta
            c = b * theta
            return ((2 * c - 3 * b + 1) * x0 + (c - 2 * b + a) * h * f0
                    + (-2 * c + 3 * b) * x1 + (c - b) * h * f1)

        def g_dense(theta):
            return guard(t0 + theta * h, hermite(theta))

        thetas = np.linspace(0.0, 1.0, _SUB + 1)
        if index in self.fired:
            thetas[0] = 1e-6  # just reset on this guard: sign from just after the event
        vals = np.array([g_dense(th) for th in thetas])
        brackets = []
        for j in range(_SUB):
            if vals[j] == 0.0 and j > 0:
                continue
            if np.sign(vals[j]) != np.sign(vals[j + 1]) or vals[j + 1] == 0.0:
                brackets.append((thetas[j], thetas[j + 1]))
            elif (j + 2 <= _SUB and np.sign(vals[j + 1]) == np.sign(vals[j + 2])
                  and abs(vals[j + 1]) < min(abs(vals[j]), abs(vals[j + 2]))):
                brackets.extend(self._dip(g_dense, thetas[j], thetas[j + 2], vals[j + 1]))
        out = []
        for lo, hi in sorted(set(brackets)):
            theta, value = self._polish(guard, h, g_dense, lo, hi)
            direction = np.sign(g_dense(min(1.0, theta + 1e-6)) - g_dense(max(0.0, theta - 1e-6)))
            if guard.direction == 0 or direction == np.sign(guard.direction):
                out.append((theta, value, float(direction)))
        return sorted(out, key=lambda item: item[0])

    @staticmethod
    def _dip(g_dense, lo, hi, g_mid):
        """Two brackets if the extremum between lo and hi crosses zero (a double crossing)."""
        from scipy.optimize import minimize_scalar  # lazy: keeps `import hybridloop` light

        sign = np.sign(g_mid)
        res = minimize_scalar(lambda th: sign * g_dense(th), bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-10})
        if res.fun < 0.0:
            return [(lo, res.x), (res.x, hi)]
        return []

    def _polish(self, guard, h, g_dense, lo, hi):
        """Root on the RK4 sub-step (residual ≈ round-off); else the Hermite root."""
        from scipy.optimize import brentq

        z0, t0 = self.z, self.t

        def g_true(theta):
            return guard(t0 + theta * h, self.flow_.step(self.mode, t0, z0, theta * h)[0][:self.n])

        a, b = g_true(lo), g_true(hi)
        if a * b <= 0.0:
            theta = lo if a == 0.0 else (hi if b == 0.0 else
                                         brentq(g_true, lo, hi, xtol=1e-15, rtol=1e-15))
        else:
            theta = brentq(g_dense, lo, hi, xtol=1e-15, rtol=1e-15)
        return theta, g_true(theta)

    def _reset(self, guard: StateGuard, value: float, direction: float) -> bool:
        x_minus = self.z[:self.n].copy()
        before = self.mode
        jump = guard.jump or IDENTITY
        after = guard.target or before
        x_plus = jump(self.t, x_minus)
        if self.flow_.variational:
            S = saltation(self.system, guard, self.t, x_minus, x_plus, before, after, jump)
            self._left_multiply(S)
        self.z[:self.n] = x_plus
        self.mode = after
        self.fired = {self.system.guards.index(guard)}
        self._event(Event(self.t, guard.name, "guard", before, after, x_minus, x_plus.copy(),
                          value, direction))
        self.terminated = guard.terminal
        return guard.terminal

    def _section(self, guard: StateGuard, t: float, x: np.ndarray, value: float,
                 direction: float) -> None:
        self._event(Event(t, guard.name, "section", self.mode, self.mode, x.copy(), x.copy(),
                          value, direction))
        self.terminated = guard.terminal

    def apply_switch(self, t: float, sw: Switch) -> None:
        x_minus = self.z[:self.n].copy()
        before = self.mode
        x_plus = sw.jump(t, x_minus)
        if self.flow_.variational:
            self._left_multiply(sw.jump.jacobian(t, x_minus))
        self.z[:self.n] = x_plus
        self.mode = sw.target or before
        self._event(Event(t, sw.name, "switch", before, self.mode, x_minus, x_plus.copy()))

    def _left_multiply(self, M: np.ndarray) -> None:
        n = self.n
        self.z[n + 1:] = (M @ self.z[n + 1:].reshape(n, n)).ravel()

    def _event(self, event: Event) -> None:
        self.events.append(event)
        if len(self.events) > self.max_events:
            raise HybridloopError(f"more than {self.max_events} events: a guard is chattering "
                                  f"(last: {event.name!r} at t = {event.t:.6g})")

    def _record_samples(self, t: float, h: float) -> None:
        while self.si < self.samples.size and self.samples[self.si] < t + h - 1e-13:
            ts = self.samples[self.si]
            zs = self.flow_.step(self.mode, t, self.z, ts - t)[0] if ts > t else self.z
            xs = zs[:self.n]
            self.rec_t.append(ts)
            self.rec_x.append(xs.copy())
            self.rec_f.append(self.system.force(self.mode, ts, xs))
            self.rec_m.append(self.mode)
            self.si += 1

    def solution(self) -> Solution:
        n = self.n
        mono = self.z[n + 1:].reshape(n, n).copy() if self.flow_.variational else None
        sampled = self.samples.size > 0
        return Solution(self.t, self.z[:n].copy(), self.mode, float(self.z[n]), self.events,
                        np.array(self.rec_t) if sampled else None,
                        np.array(self.rec_x).reshape(-1, n) if sampled else None,
                        np.array(self.rec_f) if sampled else None,
                        self.rec_m if sampled else None, mono, self.terminated)


def saltation(system: SwitchedSystem, guard: StateGuard, t: float, x_minus, x_plus,
              mode_minus: str, mode_plus: str, jump) -> np.ndarray:
    """``S = ∂R + (f⁺ − ∂R f⁻ − ∂_t R) ∇gᵀ / (∇g·f⁻ + ∂_t g)`` at a state-guard crossing."""
    DR = jump.jacobian(t, x_minus)
    f_m = system.rhs(mode_minus, t, x_minus)
    f_p = system.rhs(mode_plus, t, x_plus)
    grad = guard.grad(t, x_minus)
    denom = float(grad @ f_m + guard.dtime(t, x_minus))
    if abs(denom) < 1e-300:
        raise HybridloopError(f"guard {guard.name!r} is crossed tangentially at t = {t:.6g}: "
                              "the saltation matrix is undefined")
    return DR + np.outer(f_p - DR @ f_m - jump.time_derivative(t, x_minus), grad) / denom


def integrate_scipy(system: SwitchedSystem, x0, t0: float, t1: float, *, rtol: float = 1e-8,
                    atol: float = 1e-10, mode: str | None = None,
                    method: str = "RK45") -> Solution:
    """solve_ivp between switching times (restarting at each), state guards as its events.

    Resetting guards are made terminal for solve_ivp, the jump is applied and the
    integration restarts; section guards are recorded from ``t_events``.
    """
    from scipy.integrate import solve_ivp  # 0.3 s to import: only the scipy path pays it

    n = system.dim
    flow = _Flow(system, variational=False)
    z = np.concatenate([np.asarray(x0, dtype=float), [0.0]])
    mode = mode or system.mode_before(t0)
    t, events = t0, []
    for t_ev, switches in [*system.schedule(t0, t1), (t1, [])]:
        while t < t_ev - 1e-13 * max(1.0, abs(t_ev)):
            guards = [g for g in system.guards if g.active(mode)]
            evs = [_scipy_event(g, n, t) for g in guards]
            sol = solve_ivp(lambda s, y, m=mode: flow.deriv(m, s, y), (t, t_ev), z,
                            method=method, rtol=rtol, atol=atol, events=evs or None)
            z, t = sol.y[:, -1].copy(), float(sol.t[-1])
            found = []
            for g, te, ye in zip(guards, sol.t_events or [], sol.y_events or [], strict=False):
                for tk, yk in zip(te, ye, strict=True):
                    kind = "guard" if g.resets else "section"
                    found.append((g, Event(float(tk), g.name, kind, mode, g.target or mode,
                                           yk[:n].copy(), yk[:n].copy(), g(tk, yk[:n]))))
            found.sort(key=lambda item: item[1].t)  # guards report one by one: order by time
            events.extend(event for _, event in found)
            if sol.status == 1:  # a resetting guard fired: the last resetting event, at t
                g, reset = next((g, ev) for g, ev in reversed(found)
                                if g.resets and np.isclose(ev.t, t))
                z[:n] = (g.jump or IDENTITY)(t, z[:n])
                reset.x_plus = z[:n].copy()
                mode = g.target or mode
                if g.terminal:
                    return Solution(t, z[:n].copy(), mode, float(z[n]), events, terminated=True)
        t = t_ev
        for sw in switches:
            x_minus = z[:n].copy()
            z[:n] = sw.jump(t, x_minus)
            before, mode = mode, sw.target or mode
            events.append(Event(t, sw.name, "switch", before, mode, x_minus, z[:n].copy()))
    return Solution(t, z[:n].copy(), mode, float(z[n]), events)


def _scipy_event(guard: StateGuard, n: int, t_start: float):
    """Wrap a guard for solve_ivp (state part of z); ignore a root at the restart time."""
    def ev(t, z):
        value = guard(t, z[:n])
        if t - t_start <= 1e-12 * max(1.0, abs(t_start)) and abs(value) < 1e-12:
            return float(np.sign(guard.direction) or 1.0) * -1e-12
        return value

    ev.terminal = guard.resets
    ev.direction = guard.direction
    return ev
