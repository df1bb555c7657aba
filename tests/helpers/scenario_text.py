"""Fragments of scenario TOML that several test files build small scenarios from."""

from __future__ import annotations

# The flow chart's work-loop protocol (a sine of amplitude 1 and a 45°-180° pulse train, the
# low level e⁻⁵), for crossbridge scenarios small enough for a test.
PROTOCOL = """
[length]
type = "sine"
amplitude = 1.0
[stimulus]
type = "pulse-train"
high = 0.15
low = 0.006737946999085467
on = 45.0
off = 180.0
"""
