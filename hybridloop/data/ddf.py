"""Reader of Aurora Scientific DMC data files (``.ddf``): header, calibration, protocol, data.

The format (tab-separated text): line 1 ``DMCv5.3 Data File`` (other instruments also use
the ``.ddf`` extension, so this line is checked); ``Sample Frequency (Hz): 10000``;
``Calibration Data:`` with rows Channel, Units, Scale (units/V), Offset (volts), TADs over
channels AI0…AI7, AO0, AO1; ``Protocol Array:`` rows ``wait_s, action, port,
comma-separated params``; ``Test Data in Volts:`` then a header ``Sample AI0 … AO1 Stim``
and one row per sample. AI0 is the measured length, AI1 the force; a physical value is
``(volts + offset) × scale``.

Malformed files raise ``DataFileError`` naming the file and line; non-standard units and a
non-numeric cell in a channel that is not used (AI2…AO1) only warn.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np

from ..core.errors import DataFileError
from .recording import InstrumentStep, Recording, warn_units

STIMULUS_ACTIONS = {"Stimulus-Train": "workloop", "Stimulus-Twitch": "twitch",
                    "Stimulus-Tetanus": "tetanus"}
# Parameter names of the protocol actions this reader interprets (README of workloopR data).
PARAMS = {"Stimulus-Train": ("offset", "frequency", "width", "pulses", "cycle_frequency"),
          "Stimulus-Twitch": ("offset", "width"),
          "Stimulus-Tetanus": ("offset", "frequency", "width", "duration"),
          "Sine Wave": ("frequency", "amplitude", "cycles")}
LENGTH_CHANNEL, FORCE_CHANNEL = "AI0", "AI1"
_FIRST_LINE = re.compile(r"^DMC.*Data File")


class _Lines:
    """The file's lines with 1-based numbers, and errors that name them."""

    def __init__(self, path: Path):
        self.file = str(path)
        try:
            self.text = path.read_text(errors="replace").splitlines()
        except OSError as exc:
            raise DataFileError(f"cannot read file ({exc.strerror})", file=self.file) from None

    def error(self, message: str, line: int | None) -> DataFileError:
        return DataFileError(message, file=self.file, line=line)

    def error_at(self, message: str, line: int | None = None) -> DataFileError:
        return self.error(message, line)

    def find(self, prefix: str, after: int = 0) -> int:
        """1-based number of the first line at or after ``after + 1`` starting with prefix."""
        for i in range(after, len(self.text)):
            if self.text[i].strip().startswith(prefix):
                return i + 1
        raise self.error(f"no '{prefix}' section (the file has {len(self.text)} lines)", None)

    def cells(self, number: int) -> list[str]:
        return self.text[number - 1].rstrip("\r\n").split("\t")


def read_ddf(path: str | Path, *, drop_artefact: bool = True) -> Recording:
    """Read a DMC ``.ddf`` file into a ``Recording`` (time s, length mm, force mN).

    ``drop_artefact`` removes the all-zero row DMC writes after the last sample (workloopR
    keeps it; it adds nothing to the length, force and stimulus columns).
    """
    path = Path(path)
    lines = _Lines(path)
    if not lines.text or not _FIRST_LINE.match(lines.text[0]):
        got = lines.text[0][:60] if lines.text else "an empty file"
        raise lines.error(f"not a DMC data file: expected a first line like 'DMCv5.3 Data "
                          f"File', got {got!r}", 1)
    rate = _sample_rate(lines)
    calibration, units_line = _calibration(lines)
    length_unit = calibration[LENGTH_CHANNEL]["unit"]
    force_unit = calibration[FORCE_CHANNEL]["unit"]
    warn_units(lines.file, units_line, length_unit, force_unit)
    protocol = _protocol(lines)
    kind = next((STIMULUS_ACTIONS[s.action] for s in protocol if "Stim" in s.action), "unknown")
    columns = _data(lines, calibration, drop_artefact)
    n = columns["Stim"].size
    time = np.arange(1, n + 1) / rate
    sine = _first(protocol, "Sine Wave")
    train = _first(protocol, "Stimulus-Train", nonzero=True)
    return Recording(
        time, columns[LENGTH_CHANNEL], columns[FORCE_CHANNEL], columns["Stim"], rate,
        {"time": "s", "length": length_unit, "force": force_unit}, kind=kind,
        cycle_frequency=sine["frequency"] if sine else None,
        amplitude=sine["amplitude"] if sine else None, protocol=tuple(protocol),
        stimulus_train=train or {}, file=str(path), mtime=path.stat().st_mtime)


def _sample_rate(lines: _Lines) -> float:
    number = lines.find("Sample Frequency")
    text = lines.text[number - 1].partition(":")[2].strip()
    try:
        rate = float(text)
    except ValueError:
        raise lines.error(f"sample frequency: expected a number of Hz, got {text!r}",
                          number) from None
    if not rate > 0:
        raise lines.error(f"sample frequency must be > 0 Hz, got {rate:g}", number)
    return rate


def _calibration(lines: _Lines) -> tuple[dict[str, dict], int]:
    """Per channel: unit, scale, offset; and the number of the Units line."""
    start = lines.find("Calibration Data")
    rows: dict[str, tuple[int, list[str]]] = {}
    for number in range(start + 1, len(lines.text) + 1):
        cells = lines.cells(number)
        label = cells[0].strip()
        if label.startswith(("Test Comments", "Protocol Array")):
            break
        if label:
            rows[label.split(" ")[0]] = (number, cells)
    for need in ("Channel", "Units", "Scale", "Offset"):
        if need not in rows:
            raise lines.error(f"calibration table lacks the '{need}' row", start)
    ch_line, channels = rows["Channel"]
    names = [c.strip() for c in channels[1:]]
    for need in (LENGTH_CHANNEL, FORCE_CHANNEL):
        if need not in names:
            raise lines.error(f"calibration has no channel {need} (found {', '.join(names)})",
                              ch_line)
    table: dict[str, dict] = {name: {} for name in names}
    for key, row in (("scale", "Scale"), ("offset", "Offset")):
        number, cells = rows[row]
        for j, name in enumerate(names, start=1):
            text = cells[j].strip() if j < len(cells) else ""
            try:
                table[name][key] = float(text)
            except ValueError:
                raise lines.error(f"calibration {row} of channel {name}: expected a number, "
                                  f"got {text!r}", number) from None
    units_line, units = rows["Units"]
    for j, name in enumerate(names, start=1):
        table[name]["unit"] = units[j].strip() if j < len(units) else ""
    return table, units_line


def _protocol(lines: _Lines) -> list[InstrumentStep]:
    start = lines.find("Protocol Array")
    stop = lines.find("Test Data", after=start)
    steps = []
    for number in range(start + 1, stop):
        cells = lines.cells(number)
        if not "".join(cells).strip():
            continue
        if len(cells) < 2:
            raise lines.error("protocol row: expected wait, action, port and parameters "
                              "separated by tabs", number)
        try:
            wait = float(cells[0])
        except ValueError:
            raise lines.error(f"protocol wait time: expected seconds, got {cells[0]!r}",
                              number) from None
        action = cells[1].strip()
        if "Stim" in action and action not in STIMULUS_ACTIONS:
            raise lines.error(f"unknown stimulus action {action!r} (expected one of "
                              f"{', '.join(STIMULUS_ACTIONS)})", number)
        port = cells[2].strip() if len(cells) > 2 else ""
        text = cells[3].strip() if len(cells) > 3 else ""
        params = _params(lines, number, action, text)
        steps.append(InstrumentStep(wait, action, port, params, number))
    return steps


def _params(lines: _Lines, number: int, action: str, text: str) -> tuple[float, ...]:
    if not text:
        return ()
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        if action in PARAMS:
            raise lines.error(f"{action} parameters: expected comma-separated numbers, got "
                              f"{text!r}", number) from None
        return ()  # an action this reader does not interpret keeps no parameters
    expected = PARAMS.get(action)
    if expected and len(values) != len(expected):
        raise lines.error(f"{action} expects {len(expected)} parameters "
                          f"({', '.join(expected)}), got {len(values)}", number)
    return values


def _first(protocol: list[InstrumentStep], action: str, nonzero: bool = False) -> dict | None:
    for step in protocol:
        if step.action == action and step.params and (not nonzero or any(step.params)):
            return dict(zip(PARAMS[action], step.params, strict=True))
    return None


def _data(lines: _Lines, calibration: dict[str, dict], drop_artefact: bool
          ) -> dict[str, np.ndarray]:
    """Physical columns AI0 (length), AI1 (force) and Stim from the data section."""
    start = lines.find("Test Data")
    head = next((k for k in range(start + 1, len(lines.text) + 1) if lines.text[k - 1].strip()),
                None)
    if head is None:
        raise lines.error("no data header after 'Test Data in Volts:'", start)
    names = [c.strip() for c in lines.cells(head)]
    for need in ("Sample", LENGTH_CHANNEL, FORCE_CHANNEL, "Stim"):
        if need not in names:
            raise lines.error(f"data header lacks column {need!r}", head)
    used = {names.index(c) for c in ("Sample", LENGTH_CHANNEL, FORCE_CHANNEL, "Stim")}
    numbers = [k for k in range(head + 1, len(lines.text) + 1) if lines.text[k - 1].strip()]
    if not numbers:
        raise lines.error("the data section has no rows", head)
    table = np.empty((len(numbers), len(names)))
    for i, number in enumerate(numbers):
        cells = lines.cells(number)
        if len(cells) != len(names):
            raise lines.error(f"expected {len(names)} tab-separated cells, got {len(cells)}",
                              number)
        for j, cell in enumerate(cells):
            try:
                table[i, j] = float(cell)
            except ValueError:
                if j in used:
                    raise lines.error(f"column {names[j]}: expected a number, got {cell!r}",
                                      number) from None
                warnings.warn(f"{lines.file}:{number}: non-numeric cell {cell!r} in unused "
                              f"channel {names[j]} (read as NaN)", UserWarning, stacklevel=4)
                table[i, j] = np.nan
    sample = names.index("Sample")
    if drop_artefact and table.shape[0] > 1 and not np.any(np.delete(table[-1], sample)):
        table = table[:-1]  # every channel zero: the row DMC appends after the last sample
    from ..system.textio import finite_table

    cols = [names.index(c) for c in (LENGTH_CHANNEL, FORCE_CHANNEL, "Stim")]
    finite_table(table[:, cols], [LENGTH_CHANNEL, FORCE_CHANNEL, "Stim"], numbers,
                 lines.error_at)
    out = {"Stim": table[:, names.index("Stim")]}
    for name in (LENGTH_CHANNEL, FORCE_CHANNEL):
        cal = calibration[name]
        out[name] = (table[:, names.index(name)] + cal["offset"]) * cal["scale"]
    return out
