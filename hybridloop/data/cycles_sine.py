"""Former home of the sine cycles (now ``data.cycles``) and of stimulus trains (now
``data.stimulus``): these names are kept here only for code that still imports them."""

from __future__ import annotations

from .cycles import phase_average, phase_zero_bounds, sine_cycle_bounds
from .stimulus import longest_pulse, pulses, train_spikes, trains, trains_in

__all__ = ["longest_pulse", "phase_average", "phase_zero_bounds", "pulses",
           "sine_cycle_bounds", "train_spikes", "trains", "trains_in"]
