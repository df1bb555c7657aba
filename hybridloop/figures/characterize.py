"""Figures of the `characterize` analysis: force–stimulus, force– and power–velocity, T1/T2,
the ktr trace, and the frequency response (Bode and Nyquist).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .axes import subplots

FONT = 9  # points: every text of these figures stays readable at 130 dpi


def force_stimulus_figure(title: str, levels: np.ndarray, force: np.ndarray,
                          sem: np.ndarray | None, fit: Callable[[np.ndarray], np.ndarray] | None,
                          units: dict[str, str], reference: float | None = None):
    """Isometric force against the stimulus level (log axis where every level is > 0)."""
    fig, axes = subplots(1, 1, size=4.0)
    ax = axes[0, 0]
    ax.errorbar(levels, force, yerr=sem, fmt="o", color="k", ms=4, capsize=2,
                label="steady isometric force")
    log = bool(np.all(levels > 0)) and levels.max() / levels.min() > 20
    if fit is not None:
        lo = levels[levels > 0].min() if log else 0.0
        grid = np.geomspace(lo, levels.max(), 200) if log else np.linspace(lo, levels.max(), 200)
        ax.plot(grid, fit(grid), color="C0", label="Hill equation fit")
    if reference is not None:
        ax.axhline(reference, color="C3", ls=":", label=f"ε = 1 closed form {reference:.5f}")
    if log:
        ax.set_xscale("log")
    ax.set_xlabel(f"stimulus level ({units['stimulus']})", fontsize=FONT)
    return _force_axes(fig, ax, title, units)


def frequency_response_figure(title: str, omega: np.ndarray, storage: np.ndarray,
                              loss: np.ndarray, storage_sem: np.ndarray | None,
                              loss_sem: np.ndarray | None, units: dict[str, str],
                              marks: dict[str, float] | None = None):
    """Bode plot (E′ and E″ against ω, log ω) beside the Nyquist plot (E″ against E′)."""
    fig, axes = subplots(1, 2, size=4.0)
    bode, nyq = axes[0]
    modulus = f"modulus ({units['force']}/{units['length']})"
    bode.errorbar(omega, storage, yerr=storage_sem, fmt="o-", ms=3, capsize=2, color="C0",
                  label="storage E′")
    bode.errorbar(omega, loss, yerr=loss_sem, fmt="s-", ms=3, capsize=2, color="C1",
                  label="loss E″")
    for name, w in (marks or {}).items():
        bode.axvline(w, color="0.5", ls=":", lw=1)
        bode.annotate(name, (w, 1.0), xycoords=("data", "axes fraction"), fontsize=FONT - 1,
                      ha="left", va="top", rotation=90, color="0.3")
    bode.set_xscale("log")
    bode.set_xlabel(f"ω ({units['omega']})", fontsize=FONT)
    bode.set_ylabel(modulus, fontsize=FONT)
    bode.legend(fontsize=FONT - 1, loc="best")
    bode.set_title("Bode", fontsize=FONT + 1)
    nyq.plot(storage, loss, "o-", ms=3, color="k")
    nyq.annotate(f"ω = {omega[0]:g}", (storage[0], loss[0]), fontsize=FONT - 1,
                 textcoords="offset points", xytext=(4, 4))
    nyq.annotate(f"ω = {omega[-1]:g}", (storage[-1], loss[-1]), fontsize=FONT - 1,
                 textcoords="offset points", xytext=(4, -10))
    nyq.set_xlabel(f"storage E′ ({units['force']}/{units['length']})", fontsize=FONT)
    nyq.set_ylabel(f"loss E″ ({units['force']}/{units['length']})", fontsize=FONT)
    nyq.set_title("Nyquist", fontsize=FONT + 1)
    nyq.margins(0.1)
    for ax in (bode, nyq):
        ax.tick_params(labelsize=FONT)
    fig.suptitle(title, fontsize=FONT + 1)
    return fig


def force_velocity_figure(title: str, velocity: np.ndarray, force: np.ndarray,
                          sem: np.ndarray | None, fit: Callable[[np.ndarray], np.ndarray] | None,
                          units: dict[str, str], velocity_sem: np.ndarray | None = None,
                          isotonic: bool = False):
    """Force (left axis) and power F·v (right axis) against the shortening velocity; with
    ``isotonic`` the points are force clamps and the velocity carries the error bar too."""
    fig, axes = subplots(1, 1, size=4.2)
    ax = axes[0, 0]
    ax.errorbar(velocity, force, yerr=sem, xerr=velocity_sem, fmt="o", color="k", ms=4,
                capsize=2, label="isotonic clamps" if isotonic else "steady force")
    vel_unit = f"{units['length']} per {units.get('time', 'model time')}"
    if fit is not None:
        grid = np.linspace(velocity.min(), velocity.max(), 200)
        ax.plot(grid, fit(grid), color="C0", label="Hill hyperbola fit")
    ax.set_xlabel(f"shortening velocity ({vel_unit})", fontsize=FONT)
    ax.set_ylabel(f"force ({units['force']})", fontsize=FONT)
    pax = ax.twinx()
    pax.plot(velocity, force * velocity, "s--", color="C1", ms=3, label="power F·v")
    pax.set_ylabel(f"power ({units['force']} · {vel_unit})", fontsize=FONT, color="C1")
    for a in (ax, pax):
        a.tick_params(labelsize=FONT)
        a.margins(0.05)
    handles = ax.get_legend_handles_labels()
    extra = pax.get_legend_handles_labels()
    ax.legend(handles[0] + extra[0], handles[1] + extra[1], fontsize=FONT - 1, loc="center right")
    ax.set_title(title, fontsize=FONT + 1)
    return fig


def length_steps_figure(title: str, steps: np.ndarray, t1: np.ndarray, t2: np.ndarray,
                        t1_sem: np.ndarray | None, t2_sem: np.ndarray | None,
                        units: dict[str, str]):
    """T1 (end of the step) and T2 (after the quick recovery) against the step size."""
    fig, axes = subplots(1, 1, size=4.0)
    ax = axes[0, 0]
    ax.errorbar(steps, t1, yerr=t1_sem, fmt="o-", ms=4, capsize=2, color="C0", label="T1")
    ax.errorbar(steps, t2, yerr=t2_sem, fmt="s-", ms=4, capsize=2, color="C1", label="T2")
    ax.axvline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel(f"length step ({units['length']}; < 0 release)", fontsize=FONT)
    return _force_axes(fig, ax, title, units)


def ktr_figure(title: str, runs, units: dict[str, str]):
    """Force and length of each release–restretch replica, the fitted exponential over the
    redevelopment."""
    fig, axes = subplots(2, 1, size=3.0, sharex=True, height_ratios=(2, 1))
    fig.set_size_inches(5.6, 4.6)
    fax, lax = axes[0, 0], axes[1, 0]
    time_unit = units.get("time", "model time")
    for k, r in enumerate(runs):
        fax.plot(r.t, r.force, color="0.4", lw=0.8, label="force" if k == 0 else None)
        lax.plot(r.t, r.length, color="k", lw=0.8)
        if r.ktr is not None:
            tau = r.t[r.t >= r.restretched] - r.restretched
            fax.plot(tau + r.restretched, r.f_ss - r.amplitude * np.exp(-r.ktr * tau),
                     color="C3", ls="--", lw=1.2,
                     label=f"single exponential, ktr = {r.ktr:.3g} per {time_unit}"
                     if k == 0 else None)
    fax.set_ylabel(f"force ({units['force']})", fontsize=FONT)
    lax.set_ylabel(f"length ({units['length']})", fontsize=FONT)
    lax.set_xlabel(f"time ({time_unit})", fontsize=FONT)
    fax.set_title(title, fontsize=FONT + 1)
    fax.legend(fontsize=FONT - 1, loc="upper right")
    for ax in (fax, lax):
        ax.tick_params(labelsize=FONT)
        ax.margins(0.05)
    return fig


def _force_axes(fig, ax, title: str, units: dict):
    """The force axis, title, ticks, legend and margins that the single-panel figures share."""
    ax.set_ylabel(f"force ({units['force']})", fontsize=FONT)
    ax.set_title(title, fontsize=FONT + 1)
    ax.tick_params(labelsize=FONT)
    ax.legend(fontsize=FONT - 1, loc="best")
    ax.margins(0.05)
    return fig
