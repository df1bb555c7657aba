"""Workflows of the switched models: the spliced periodic orbit (Fig 1 supplement) and work maps.

``orbit``: the Poincaré return map at a section gives the spliced orbit's fixed point,
multipliers and transient; the orbit is drawn in the phase space (L, dL/dt, F) with the
basis orbits of states A and B, the switching planes P_A, P_B and the jumps, beside the
loops and the convergence of the return-map iterates. The spliced orbit is compared with
the instantaneous splice of the two basis orbits.

``work_map``: the net work of the periodic orbit over a (φ_A, φ_B) grid and over a
frequency sweep, every orbit in one Taichi batch (``periodic_orbits``), beside the
instantaneous-splice prediction from the basis loops' moduli (eq. 9, Methods A).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from . import _figures as figs
from ._basis import SampledBasis
from ._errors import HybridloopError
from ._poincare import PoincareResult, find_orbit, section_time
from ._protocol import TWO_PI, ConstantStimulus, PulseTrain, SineLength
from ._runner import RunContext
from ._scenario import Scenario
from ._shape import splice_net_work
from ._splice import splice
from ._switched import SwitchedSystem
from ._switched_ref import Event, integrate
from ._trace import Loop, Trace
from ._work import pearson_r


@dataclass
class OrbitStudy:
    """Everything the orbit figure shows; phases in radians."""

    system: SwitchedSystem
    result: PoincareResult
    loop: Loop  # the spliced periodic orbit on the phase grid (extra: state_i)
    trace: Trace  # the same cycle as a trace from t = 0
    jumps: list[tuple[Event, float, float]]  # switch events with force before/after
    bases: dict[str, Loop]  # basis orbits by mode name ("A", "B")
    transient: tuple[np.ndarray, np.ndarray]  # (phase unwrapped, state 0) from the start
    switch_phases: dict[str, float]


def _cycle_samples(system: SwitchedSystem, x: np.ndarray, t0: float, n: int):
    """One cycle from the state ``x`` at ``t0`` (a multiple of T), sampled at 2πk/n."""
    T = system.period
    times = t0 + T * np.arange(n) / n
    sol = integrate(system, x, t0, t0 + T, dt=_dt(system, n), samples=times)
    return sol


def _dt(system: SwitchedSystem, n: int) -> float:
    return system.period / max(n, 64)


def periodic_loop(system: SwitchedSystem, result: PoincareResult, n: int):
    """(Loop, Trace, Solution) of the periodic orbit over the cycle [T, 2T) (phase 0 to 2π)."""
    T = system.period
    t_s = section_time(system, result.section_phase)
    to_zero = integrate(system, result.fixed_point, t_s, T, dt=_dt(system, n),
                        mode=system.mode_before(t_s)) if t_s > 0 else None
    x0 = to_zero.x_final if to_zero else result.fixed_point
    sol = _cycle_samples(system, x0, T, n)
    L, v = system.length(sol.t), system.length.velocity(sol.t)
    extra = {f"state_{i + 1}": sol.x[:, i] for i in range(system.dim)}
    extra["velocity"] = v
    loop = Loop(TWO_PI * np.arange(n) / n, L, sol.force, extra)
    mode_a = np.array([m == "A" for m in sol.mode], dtype=float)
    trace = Trace(sol.t - T, L, mode_a, sol.force, extra)
    return loop, trace, sol


def orbit_study(model, length, stimulus, phase: float, *, dt: float, n: int = 256,
                tolerance: float = 1e-6, max_cycles: int = 200,
                transient: int = 3) -> OrbitStudy:
    """Return map at ``phase``, the periodic orbit, its jumps, basis orbits and transient."""
    if hasattr(model, "orbit_study"):  # a model with its own (batched) orbit solver
        return model.orbit_study(length, stimulus, phase, dt=dt, n=n, tolerance=tolerance,
                                 max_cycles=max_cycles, transient=transient)
    system = model.system(length, stimulus)
    result = find_orbit(system, phase, model.initial_state(system), dt=dt, transient=transient,
                        tolerance=tolerance, max_cycles=max_cycles)
    loop, trace, sol = periodic_loop(system, result, n)
    jumps = [(ev, system.force(ev.mode_before, ev.t, ev.x_minus),
              system.force(ev.mode_after, ev.t, ev.x_plus))
             for ev in sol.events if ev.kind == "switch"]
    bases = {}
    if isinstance(stimulus, PulseTrain):
        for name, level in (("A", stimulus.high), ("B", stimulus.low)):
            basis_system = model.system(length, ConstantStimulus(level))
            basis = find_orbit(basis_system, 0.0, model.initial_state(basis_system), dt=dt,
                               transient=transient, tolerance=tolerance, max_cycles=2)
            bases[name] = periodic_loop(basis_system, basis, n)[0]
    converged = result.cycles_to_converge
    shown = min(max_cycles if converged is None else converged, 8) + 2
    t_s = section_time(system, phase)
    run = integrate(system, model.initial_state(system), t_s, t_s + shown * system.period,
                    dt=dt, mode=system.mode_before(t_s),
                    samples=t_s + system.period / n * np.arange(shown * n))
    switch_phases = {sw.name: float(np.mod(sw.phase, TWO_PI)) for sw in system.switches
                     if sw.target is not None}
    return OrbitStudy(system, result, loop, trace, jumps, bases,
                      (system.omega * run.t, run.x[:, 0]), switch_phases)


def section_phase(scenario: Scenario, degrees: float | None = None) -> float:
    """The section in radians: ``degrees`` if given, else the analysis's choice, else φ_A."""
    if degrees is not None:
        return math.radians(degrees % 360.0)
    stim = scenario["stimulus"]
    an = scenario["analysis"] if scenario["analysis"]["type"] == "orbit" else {"section": "on"}
    if an["section"] == "phase":
        return math.radians(an["section_phase"])
    if stim["type"] != "pulse-train":
        return 0.0
    return math.radians(stim["on"] if an["section"] == "on" else stim["off"])


def orbit(scenario: Scenario, ctx: RunContext) -> None:
    """The ``orbit`` analysis: metrics of the return map, the orbit's trace, one figure."""
    an = scenario["analysis"]
    study = orbit_study(scenario.model(), scenario.length_protocol(),
                        scenario.stimulus_protocol(), section_phase(scenario),
                        dt=scenario["run"]["dt"], n=scenario["run"]["samples_per_cycle"],
                        tolerance=an["tolerance"], max_cycles=an["max_cycles"],
                        transient=an["transient"])
    ctx.metrics.update(study.result.to_json())
    ctx.metrics["jumps"] = [{"plane": ev.name, "phase_deg": math.degrees(
        float(np.mod(ev.t * study.system.omega, TWO_PI))), "force_before": f0,
        "force_after": f1, "state_before": ev.x_minus.tolist(),
        "state_after": ev.x_plus.tolist()} for ev, f0, f1 in study.jumps]
    ctx.write_trace("periodic_orbit", study.trace, net_work=study.loop.net_work)
    if set(study.bases) == {"A", "B"}:
        stim = scenario.stimulus_protocol()
        amp = getattr(scenario.length_protocol(), "amplitude", 1.0) or 1.0
        basis_a, basis_b = (SampledBasis.from_loop(study.bases[k], amp) for k in "AB")
        spliced = splice(basis_a, basis_b, stim.phi_on, stim.phi_off,
                         n=study.loop.phase.size, offset=study.loop.length.mean())
        ctx.compare("periodic orbit vs instantaneous splice of the basis orbits",
                    pearson_r(study.loop.force, spliced.force), study.loop.net_work,
                    spliced.net_work)
        for name, lp in study.bases.items():
            ctx.metrics[f"basis_{name}_net_work"] = lp.net_work
    ctx.save_figure("orbit", orbit_figure(study, scenario.name))


# ------------------------------------------------------------------ the orbit figure

_COLORS = {"A": "#1f77b4", "B": "#ff7f0e"}


def orbit_figure(study: OrbitStudy, title: str):
    """2×2: phase space (L, dL/dt, F); loops; state vs phase with iterates; convergence."""
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(10.5, 8.6), constrained_layout=True)
    ax3 = fig.add_subplot(2, 2, 1, projection="3d")
    _draw_phase_space(ax3, study)
    _draw_loops(fig.add_subplot(2, 2, 2), study)
    _draw_state(fig.add_subplot(2, 2, 3), study)
    _draw_convergence(fig.add_subplot(2, 2, 4), study)
    r = study.result
    fig.suptitle(f"{title}: spliced periodic orbit, W = {r.work:.4g} per cycle; "
                 f"max|μ| = {r.max_abs_multiplier:.3g}, slowest τ = "
                 f"{r.slowest_time_constant:.3g} (model time)", fontsize=10)
    figs.footnote(fig)
    return fig


def _draw_phase_space(ax, study: OrbitStudy) -> None:
    lp = study.loop
    for name, basis in study.bases.items():
        ax.plot(*_closed(basis.length, basis.extra["velocity"], basis.force), ls="--", lw=1.0,
                color=_COLORS.get(name, "0.5"), label=f"basis orbit {name}")
    ax.plot(*_closed(lp.length, lp.extra["velocity"], lp.force), color="k", lw=1.6,
            label="spliced orbit")
    length = study.system.length
    amp = getattr(length, "amplitude", 0.0)
    center, vmax = float(getattr(length, "offset", 0.0)), amp * study.system.omega
    forces = [lp.force] + [b.force for b in study.bases.values()]
    zlo, zhi = min(f.min() for f in forces), max(f.max() for f in forces)
    r = np.array([0.0, 1.2])
    for name, phi in study.switch_phases.items():
        xs = center + amp * r * np.sin(phi)
        ys = vmax * r * np.cos(phi)
        X, Z = np.meshgrid(xs, [zlo, zhi])
        Y, _ = np.meshgrid(ys, [zlo, zhi])
        ax.plot_surface(X, Y, Z, alpha=0.15, color="0.4")
        ax.text(xs[1], ys[1], zhi, f"{name}: {math.degrees(phi):.1f}°", fontsize=7)
    for ev, f0, f1 in study.jumps:
        L, v = float(length(ev.t)), float(length.velocity(ev.t))
        ax.plot([L, L], [v, v], [f0, f1], color="#d62728", lw=2.0)
        ax.scatter([L], [v], [f1], color="#d62728", s=12)
    ax.set_xlabel("L (model length)", fontsize=8)
    ax.set_ylabel("dL/dt (length/time)", fontsize=8)
    ax.set_zlabel("F (model force)", fontsize=8)
    ax.set_title("phase space: switching planes (grey), jumps (red)", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")


def _closed(*arrays):
    return [np.append(a, a[0]) for a in arrays]


def _draw_loops(ax, study: OrbitStudy) -> None:
    for name, basis in study.bases.items():
        figs.plot_loop(ax, basis.length, basis.force, ls="--", lw=1.0,
                       color=_COLORS.get(name, "0.5"), label=f"basis {name}: W = "
                       f"{basis.net_work:.3g}")
    lp = study.loop
    figs.plot_loop(ax, lp.length, lp.force, shade=True, color="k", lw=1.5,
                   label=f"spliced: W = {study.result.work:.3g}")
    for ev, f0, f1 in study.jumps:
        L = float(study.system.length(ev.t))
        ax.plot([L, L], [f0, f1], color="#d62728", lw=1.5)
        ax.annotate(ev.name, (L, f1), fontsize=7, color="#d62728", xytext=(3, 3),
                    textcoords="offset points")
    figs.label_loop_axes(ax, note=False)
    ax.set_title("work loops (green: W > 0, red: W < 0)", fontsize=9)
    ax.legend(fontsize=7)


def _draw_state(ax, study: OrbitStudy) -> None:
    phase, x = study.transient
    r = study.result
    deg = np.degrees(phase - phase[0]) + math.degrees(r.section_phase)
    ax.plot(deg, x, color="0.6", lw=0.8, label="from the initial state")
    cycles = int(np.ceil((deg[-1] - deg[0]) / 360.0)) + 1
    base = math.degrees(r.section_phase) // 360 * 360
    for k in range(cycles):
        ax.plot(np.degrees(study.loop.phase) + base + 360 * k, study.loop.extra["state_1"],
                color="k", lw=1.0, label="periodic orbit" if k == 0 else None)
        for name, phi in study.switch_phases.items():
            at = math.degrees(phi) + base + 360 * k
            ax.axvline(at, color="0.4", ls=":", lw=0.8)
            if deg[0] <= at <= deg[-1]:
                ax.text(at, 1.0, f" {name}", fontsize=7, va="top",
                        transform=ax.get_xaxis_transform())
    it = r.iterates[:, 0]
    ax.scatter(math.degrees(r.section_phase) + 360 * np.arange(it.size), it, color="#d62728",
               s=14, zorder=3, label="return-map iterates")
    ax.set_xlim(deg[0], deg[-1])
    ax.set_xlabel("phase ωt (degrees)")
    ax.set_ylabel("internal state x₁ (model units)")
    ax.set_title("state on the section: iterates converge to the fixed point", fontsize=9)
    ax.legend(fontsize=7)


def _draw_convergence(ax, study: OrbitStudy) -> None:
    r = study.result
    k = np.arange(r.distances.size)
    scale = max(1.0, float(np.linalg.norm(r.fixed_point)))
    floor = 1e-17 * scale
    ax.semilogy(k, np.maximum(r.distances, floor), "o-", color="#d62728", ms=3,
                label="|x_k − x*|")
    mu = r.max_abs_multiplier
    if 0 < mu < 1 and r.distances[0] > 0:
        ax.semilogy(k, np.maximum(r.distances[0] * mu**k, floor), "--", color="0.4",
                    label=f"max|μ|^k, μ = {mu:.3g}")
    ax.axhline(r.tolerance * scale, color="0.6", ls=":", label="tolerance")
    ax.set_xlabel("cycle k (return-map iteration)")
    ax.set_ylabel("distance to the fixed point (model units)")
    conv = r.cycles_to_converge
    ax.set_title(f"converged after {conv if conv is not None else '>max'} cycles", fontsize=9)
    ax.legend(fontsize=7)


# ------------------------------------------------------------------ work maps


def work_map(scenario: Scenario, ctx: RunContext) -> None:
    """The ``work-map`` analysis: one batch for the grid and the sweep; CSVs, metrics, a figure."""
    from ._switched_batch import periodic_orbits

    an, model = scenario["analysis"], scenario.model()
    length, stim = scenario.length_protocol(), scenario.stimulus_protocol()
    n = an["grid"]
    phases = TWO_PI * np.arange(n) / n
    pa, pb = (g.ravel() for g in np.meshgrid(phases, phases, indexing="ij"))
    off_diag = pa != pb
    pa, pb = pa[off_diag], pb[off_diag]
    omegas = np.geomspace(an["omega_min"], an["omega_max"], an["frequencies"])
    systems = [model.system(length, PulseTrain(stim.high, stim.low, a, b, length.omega))
               for a, b in zip(pa, pb, strict=True)]
    sweep_lengths = [SineLength(length.amplitude, w, length.offset) for w in omegas]
    systems += [model.system(sl, PulseTrain(stim.high, stim.low, stim.phi_on, stim.phi_off,
                                            sl.omega)) for sl in sweep_lengths]
    ctx.progress.note(f"work map: {len(systems)} periodic orbits in one Taichi batch")
    started = time.perf_counter()
    try:
        solve = getattr(model, "periodic_orbits", periodic_orbits)
        _, works = solve(systems, 0.0, steps_per_cycle=an["steps_per_cycle"],
                         arch=scenario.taichi_arch, threads=ctx.threads)
    except np.linalg.LinAlgError as exc:  # a singular return map (multiplier exactly 1)
        raise HybridloopError(f"work map: a periodic orbit could not be solved ({exc})") from None
    batch_s = time.perf_counter() - started
    K = an["harmonics"]
    ma, mb = (b.moduli(K) for b in _level_bases(model, length, stim))
    pred = np.array([splice_net_work(ma, mb, a, b) for a, b in zip(pa, pb, strict=True)])
    sweep_pred = []
    for sl in sweep_lengths:
        ma_w, mb_w = (b.moduli(K) for b in _level_bases(model, sl, stim))
        sweep_pred.append(splice_net_work(ma_w, mb_w, stim.phi_on, stim.phi_off))
    grid_sim = np.full((n, n), np.nan)
    grid_pred = np.full((n, n), np.nan)
    idx = np.flatnonzero(off_diag)
    grid_sim.ravel()[idx], grid_pred.ravel()[idx] = works[:pa.size], pred
    sweep_sim = works[pa.size:]
    _write_csvs(ctx, pa, pb, works[:pa.size], pred, omegas, sweep_sim, np.array(sweep_pred))
    diff = works[:pa.size] - pred
    best = int(np.argmax(works[:pa.size]))
    ctx.metrics.update({
        "grid": n, "orbits": len(systems), "steps_per_cycle": an["steps_per_cycle"],
        "batch_seconds": round(batch_s, 3),
        "net_work_max": float(works[best]), "phi_a_deg_at_max": math.degrees(pa[best]),
        "phi_b_deg_at_max": math.degrees(pb[best]), "net_work_min": float(works[:pa.size].min()),
        "max_abs_difference_vs_splice": float(np.abs(diff).max()),
        "rms_difference_vs_splice": float(np.sqrt(np.mean(diff**2))),
        "frequency_sweep": {"omega": omegas.tolist(), "net_work": sweep_sim.tolist(),
                            "net_work_splice": sweep_pred},
    })
    fig = _work_map_figure(phases, grid_sim, grid_pred, omegas, sweep_sim, sweep_pred,
                           scenario, stim)
    ctx.save_figure("work_map", fig)


def _level_bases(model, length, stim):
    """Basis loops of the two stimulus levels (exact closed forms where the model has them)."""
    if hasattr(model, "level_bases"):  # sampled periodic orbits at the two levels
        return (SampledBasis.from_loop(lp, length.amplitude)
                for lp in model.level_bases(length, stim))
    if hasattr(model, "state"):  # viscoelastic: exact ellipses at the levels high and low
        return model.state(stim.high).basis(length), model.state(stim.low).basis(length)
    if hasattr(model, "level"):  # Hill: F(a, L(φ), v(φ)) at the two levels
        from dataclasses import replace

        from ._hill import HillState

        at = replace(model, A=HillState(model.level(stim.high)),
                     B=HillState(model.level(stim.low)))
        return at.bases(length)
    return model.bases(length)




def _write_csvs(ctx, pa, pb, sim, pred, omegas, sweep_sim, sweep_pred) -> None:
    header = "phi_a_deg,phi_b_deg,net_work,net_work_splice"
    np.savetxt(ctx.folder / "work_map.csv", np.column_stack(
        [np.degrees(pa), np.degrees(pb), sim, pred]), delimiter=",", header=header,
        comments="", fmt="%.10g")
    np.savetxt(ctx.folder / "frequency_sweep.csv", np.column_stack(
        [omegas, sweep_sim, sweep_pred]), delimiter=",", header="omega,net_work,net_work_splice",
        comments="", fmt="%.10g")
    ctx.metrics["files"] = ["work_map.csv", "frequency_sweep.csv"]


def _work_map_figure(phases, grid_sim, grid_pred, omegas, sweep_sim, sweep_pred, scenario,
                     stim):
    from matplotlib.colors import TwoSlopeNorm

    fig, axes = figs.subplots(1, 4, size=3.4)
    lim = float(np.nanmax(np.abs(np.concatenate([grid_sim.ravel(), grid_pred.ravel()]))))
    norm = TwoSlopeNorm(vcenter=0.0, vmin=-lim, vmax=lim)
    deg = np.degrees(phases)
    diff = grid_sim - grid_pred
    dlim = float(np.nanmax(np.abs(diff))) or 1e-16
    label = "net work W (force·length)"
    panels = ((grid_sim, "simulated periodic orbit", norm, "RdYlGn", label),
              (grid_pred, "instantaneous splice (eq. 9)", norm, "RdYlGn", label),
              (diff, "simulated − splice", TwoSlopeNorm(0.0, -dlim, dlim), "PuOr",
               "W_simulated − W_splice (force·length)"))
    for ax, (data, title, nrm, cmap, label) in zip(axes[0, :3], panels, strict=True):
        im = ax.pcolormesh(deg, deg, data.T, norm=nrm, cmap=cmap, shading="nearest")
        ax.plot(math.degrees(stim.phi_on), math.degrees(stim.phi_off), "k*", ms=9)
        ax.set_xlabel("φ_A, switch on (degrees)")
        ax.set_ylabel("φ_B, switch off (degrees)")
        ax.set_title(title, fontsize=9)
        fig.colorbar(im, ax=ax, shrink=0.8, label=label)
    ax = axes[0, 3]
    if omegas.size:
        ax.semilogx(omegas, sweep_sim, "k-", label="simulated")
        ax.semilogx(omegas, sweep_pred, "--", color="#1f77b4", label="splice (eq. 9)")
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.legend(fontsize=7)
    ax.set_xlabel("ω (rad per model time)")
    ax.set_ylabel("net work W (force·length)")
    ax.set_title(f"at φ_A = {math.degrees(stim.phi_on):.1f}°, "
                 f"φ_B = {math.degrees(stim.phi_off):.1f}°", fontsize=9)
    fig.suptitle(f"{scenario.name}: net work per cycle (green: W > 0, the muscle does work)",
                 fontsize=10)
    figs.footnote(fig)
    return fig
