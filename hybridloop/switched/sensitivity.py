"""The return map of a parametrised switched system with its exact derivatives in x and p.

A family ``p ↦ SwitchedSystem`` (``Family``) has the return map ``P(x; p)``: the state one
length cycle (or ``cycles`` cycles) after the section ``ω t ≡ φ_s(p)``. Beside ``P`` and the
monodromy ``M = ∂P/∂x`` (``switched.integrate``'s variational equations: jump Jacobians at
switching planes, saltation matrices at state guards) this integrates the parameter
sensitivity ``s(t) = ∂x(t; p)/∂p`` along the same RK4 steps:

- between events ``ds/dt = f_x s + f_p`` (``f_p`` of the closed-form vector field by a
  4th-order central difference over the family: no simulation is differenced);
- a switching plane at ``τ = (φ_k + 2πj)/ω`` moves with ``τ' = (φ_k' − ω' τ)/ω``; the jump
  ``x⁺ = R(τ, x⁻)`` gives ``s⁺ = R_x s⁻ + R_p + (R_x f⁻ + R_t − f⁺) τ'`` (the
  switching-time sensitivity; ``f^∓`` the fields before and after);
- a state guard ``g(t, x; p) = 0`` is crossed at ``τ' = −(g_x s⁻ + g_p)/(g_x f⁻ + g_t)``,
  then the same jump rule (with ``g_p = 0`` it is the saltation matrix acting on ``s``);
- the section moves with ``t_0' = (φ_s' − ω' t_0)/ω``: ``s(t_0) = −f(t_0, x) t_0'`` and
  ``∂P/∂p = s(t_N⁻) + f(t_N⁻) t_N'`` with ``t_N = t_0 + 2π·cycles/ω``.

The sequence of events of the cycle (its *signature*) and the transversality
``ġ/(|∇g||f| + |g_t|)`` of each guard crossing are returned so a continuation can stop
where the switching structure changes or a crossing grazes.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import HybridloopError
from ..core.protocol import TWO_PI, SineLength
from .integrate import _Flow, _Run
from .jumps import IDENTITY
from .modes import LinearMode, inputs
from .system import SwitchedSystem

EVALUATIONS = [0]  # return maps evaluated so far (read by the benchmark)
_STENCIL = ((2.0, -1.0 / 12.0), (1.0, 8.0 / 12.0), (-1.0, -8.0 / 12.0), (-2.0, 1.0 / 12.0))


@dataclass(frozen=True)
class Family:
    """``make(p)`` builds the system at parameter ``p``; ``section(p)`` is the section phase.

    ``field_depends`` is False when ``p`` moves only phases or ω (then ``f_p``, ``R_p`` and
    ``g_p`` are zero and are not differenced); ``rel_step`` scales the difference step.
    """

    make: Callable[[float], SwitchedSystem]
    section: Callable[[float], float]
    name: str = "p"
    field_depends: bool = True
    rel_step: float = 1e-3


@dataclass
class MapValue:
    """P(x; p), ∂P/∂x, ∂P/∂p and what the cycle looked like."""

    p: float
    x: np.ndarray
    px: np.ndarray
    monodromy: np.ndarray
    dp: np.ndarray
    work: float
    mode: str
    signature: tuple[str, ...]
    transversality: float  # smallest normalised guard crossing speed (inf without guards)
    system: SwitchedSystem = field(repr=False, default=None)


class _Neighbours:
    """The family at p ± h, p ± 2h: phase/ω rates (exact for linear maps) and field rates."""

    def __init__(self, family: Family, p: float, system: SwitchedSystem):
        self.h = family.rel_step * max(1.0, abs(p))
        self.field = family.field_depends
        self.systems = [(w, family.make(p + k * self.h)) for k, w in _STENCIL]
        plus, minus = self.systems[1][1], self.systems[2][1]
        if len(plus.switches) != len(system.switches) or len(plus.guards) != len(system.guards):
            raise HybridloopError(f"the system's switches or guards change with {family.name}")
        self.omega_rate = (plus.omega - minus.omega) / (2 * self.h)
        self.phase_rates = [_wrapped(a.phase - b.phase) / (2 * self.h)
                            for a, b in zip(plus.switches, minus.switches, strict=True)]
        self.section_rate = _wrapped(family.section(p + self.h)
                                     - family.section(p - self.h)) / (2 * self.h)
        self.linear = _LinearRates.of(self, system) if self.field else None

    def _diff(self, fun) -> np.ndarray:
        return sum(w * np.asarray(fun(s), dtype=float) for w, s in self.systems) / self.h

    def rhs(self, mode: str, t: float, x: np.ndarray) -> np.ndarray:
        if not self.field:
            return np.zeros(x.size)
        if self.linear is not None:
            return self.linear.rhs(mode, t, x)
        return self._diff(lambda s: s.rhs(mode, t, x))

    def switch_jump(self, k: int, t: float, x: np.ndarray) -> np.ndarray:
        if not self.field:
            return np.zeros(x.size)
        return self._diff(lambda s: s.switches[k].jump(t, x))

    def guard(self, k: int, t: float, x: np.ndarray) -> tuple[float, np.ndarray]:
        """(g_p, R_p) of guard ``k``."""
        if not self.field:
            return 0.0, np.zeros(x.size)
        gp = float(self._diff(lambda s: s.guards[k](t, x)))
        return gp, self._diff(lambda s: (s.guards[k].jump or IDENTITY)(t, x))


class _LinearRates:
    """f_p = A_p x + B_p u + B u_p for linear modes under a sine length (no per-step
    differencing: A_p, B_p once per cycle, u_p = [0, L_p, v_p] in closed form)."""

    def __init__(self, nb: _Neighbours, system: SwitchedSystem):
        self.length = system.length
        self.B = {name: m.B for name, m in system.modes.items()}
        self.dA = {name: nb._diff(lambda s, k=name: s.modes[k].A) for name in system.modes}
        self.dB = {name: nb._diff(lambda s, k=name: s.modes[k].B) for name in system.modes}
        self.rates = nb._diff(lambda s: [s.length.amplitude, s.length.omega, s.length.offset])

    @classmethod
    def of(cls, nb: _Neighbours, system: SwitchedSystem) -> _LinearRates | None:
        systems = [system] + [s for _, s in nb.systems]
        if all(isinstance(s.length, SineLength) and all(isinstance(m, LinearMode)
                                                        for m in s.modes.values())
               for s in systems) and all(set(s.modes) == set(system.modes) for s in systems):
            return cls(nb, system)
        return None

    def rhs(self, mode: str, t: float, x: np.ndarray) -> np.ndarray:
        ln = self.length
        a, w, off = ln.amplitude, ln.omega, ln.offset
        da, dw, doff = self.rates
        c, s = math.cos(w * t), math.sin(w * t)
        u = np.array([1.0, off + a * s, a * w * c])
        du = np.array([0.0, da * s + a * t * c * dw + doff,
                       da * w * c + a * dw * c - a * w * t * s * dw])
        return self.dA[mode] @ x + self.dB[mode] @ u + self.B[mode] @ du


def _wrapped(dphi: float) -> float:
    return float(np.angle(np.exp(1j * dphi)))


class _SensFlow(_Flow):
    """z = [x, W, vec Φ, s]; the work integrand only when asked for."""

    def __init__(self, system: SwitchedSystem, nb: _Neighbours, work: bool):
        super().__init__(system, variational=True)
        self.nb, self.work = nb, work

    def deriv(self, mode, t, z):
        n = self.n
        m = self.system.modes[mode]
        L, v = inputs(self.system.length, t)
        x = z[:n]
        jac = m.jacobian(t, x, L, v)
        power = -m.force(t, x, L, v) * v if self.work else 0.0
        return np.concatenate([m.rhs(t, x, L, v), [power],
                               (jac @ z[n + 1:n + 1 + n * n].reshape(n, n)).ravel(),
                               jac @ z[n + 1 + n * n:] + self.nb.rhs(mode, t, x)])


class _SensRun(_Run):
    """_Run with the sensitivity column carried through every step, switch and guard."""

    def __init__(self, system, nb, x0, t0, mode, dt, t0_rate, work, max_events=100000):
        super().__init__(system, x0, t0, mode, dt, None, True, max_events)
        self.flow_ = _SensFlow(system, nb, work)
        self.nb, self.crossings = nb, []
        s0 = -system.rhs(mode, t0, x0) * t0_rate
        self.z = np.concatenate([self.z, s0])

    def _parts(self):
        n = self.n
        return self.z[:n], self.z[n + 1 + n * n:]

    def _left_multiply(self, M):
        n = self.n
        self.z[n + 1:n + 1 + n * n] = (M @ self.z[n + 1:n + 1 + n * n].reshape(n, n)).ravel()

    def _moved(self, jump, t, x_minus, s_minus, before, after, rate, r_p):
        """s⁺ = R_x s⁻ + R_p + (R_x f⁻ + R_t − f⁺) τ'."""
        x_plus = jump(t, x_minus)
        DR = jump.jacobian(t, x_minus)
        f_m = self.system.rhs(before, t, x_minus)
        f_p = self.system.rhs(after, t, x_plus)
        return DR @ s_minus + r_p + (DR @ f_m + jump.time_derivative(t, x_minus) - f_p) * rate

    def apply_switch(self, t, sw):
        k = self.system.switches.index(sw)
        x_minus, s_minus = (a.copy() for a in self._parts())
        before = self.mode
        rate = (self.nb.phase_rates[k] - self.nb.omega_rate * t) / self.system.omega
        s_plus = self._moved(sw.jump, t, x_minus, s_minus, before, sw.target or before, rate,
                             self.nb.switch_jump(k, t, x_minus))
        super().apply_switch(t, sw)
        self.z[self.n + 1 + self.n * self.n:] = s_plus

    def _reset(self, guard, value, direction):
        k = self.system.guards.index(guard)
        x_minus, s_minus = (a.copy() for a in self._parts())
        before, t = self.mode, self.t
        grad = guard.grad(t, x_minus)
        f_m = self.system.rhs(before, t, x_minus)
        g_t = guard.dtime(t, x_minus)
        speed = float(grad @ f_m + g_t)
        self.crossings.append(abs(speed) / (np.linalg.norm(grad) * np.linalg.norm(f_m)
                                            + abs(g_t) + 1e-300))
        g_p, r_p = self.nb.guard(k, t, x_minus)
        if speed == 0.0:
            raise HybridloopError(f"guard {guard.name!r} is crossed tangentially (grazing)")
        rate = -(float(grad @ s_minus) + g_p) / speed
        s_plus = self._moved(guard.jump or IDENTITY, t, x_minus, s_minus, before,
                             guard.target or before, rate, r_p)
        stop = super()._reset(guard, value, direction)
        self.z[self.n + 1 + self.n * self.n:] = s_plus
        return stop


def cycle_map(family: Family, x, p: float, *, dt: float, cycles: int = 1, work: bool = True,
              max_events: int = 100000) -> MapValue:
    """P(x; p) over ``cycles`` length cycles with ∂P/∂x and ∂P/∂p (see the module docstring)."""
    EVALUATIONS[0] += 1
    system = family.make(p)
    nb = _Neighbours(family, p, system)
    x = np.asarray(x, dtype=float)
    omega = system.omega
    t0 = float(np.mod(family.section(p), TWO_PI)) / omega
    t1 = t0 + cycles * TWO_PI / omega
    t0_rate = (nb.section_rate - nb.omega_rate * t0) / omega
    t1_rate = t0_rate - cycles * TWO_PI * nb.omega_rate / omega**2
    mode = system.mode_before(t0)
    run = _SensRun(system, nb, x, t0, mode, dt, t0_rate, work, max_events)
    for t_ev, switches in [*system.schedule(t0, t1), (t1, [])]:
        if run.flow(t_ev):
            raise HybridloopError("a terminal guard stopped the cycle: no return map")
        for sw in switches:
            run.apply_switch(t_ev, sw)
    if run.mode != mode:
        raise HybridloopError(f"the cycle ends in mode {run.mode!r}, not the mode at the "
                              f"section ({mode!r}): no periodic return")
    n = system.dim
    px, s_end = run.z[:n].copy(), run.z[n + 1 + n * n:].copy()
    dp = s_end + system.rhs(run.mode, t1, px) * t1_rate
    mono = run.z[n + 1:n + 1 + n * n].reshape(n, n).copy()
    signature = tuple(ev.name for ev in run.events)
    trans = min(run.crossings) if run.crossings else float("inf")
    return MapValue(p, x, px, mono, dp, float(run.z[n]) / cycles, mode, signature, trans,
                    system)
