"""What ``validate`` checks beyond the schema: the files a run will read.

``data.files``, ``data.activation.twitch``, ``length.file`` and the recorded flow chart's
recordings are read as the run reads them (so a missing, unreadable or malformed
recording, or one with NaN samples, is reported by ``validate`` and not only by ``run``).
"""

from __future__ import annotations

import warnings
from pathlib import Path

from ..core.errors import DataFileError, ScenarioError
from .datafiles import data_files


def check_data_files(scenario) -> int:
    """Read every named file; raises ``ScenarioError`` naming the key and the file's own
    error. Returns the number of files read."""
    from ..data.read import read_recording
    from ..system.samplefile import read_samples

    where = str(scenario.source) if scenario.source else None
    files = data_files(scenario.data)
    for key, name in files:
        section = scenario.data.get(key.split(".")[0]) or {}  # its units and format
        path = scenario.base_dir / name
        if not path.exists():
            raise ScenarioError(f"{path}: no such file (paths are relative to the scenario "
                                "file)", key=key, file=where)
        if key.startswith(("analysis.targets", "analysis.holdout")):  # a fit's target
            _check_fit_target(scenario, key, path, where)
            continue
        if key == "length.file":
            try:
                read_samples(path, key)
            except ScenarioError as exc:
                raise exc.in_file(where) if where else exc from None
            continue
        recordings = key.startswith(("data.files", "analysis."))
        fmt = section.get("format", "auto") if recordings else "auto"
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # units are the run's business, not errors
                read_recording(path, fmt, **_csv_options(section, path, fmt))
        except DataFileError as exc:
            raise ScenarioError(f"cannot use the recording: {exc}", key=key,
                                file=where) from None
    return len(files)


def _check_fit_target(scenario, key: str, path: Path, where: str | None) -> None:
    """Read a fit target as the fit will (its units, kept cycles; a recording on a model
    that can run it)."""
    from ..fitting.targets import is_recording, load_target
    from .specs.fit import check_recording_model

    group, _, index = key.removeprefix("analysis.").partition("[")
    item = scenario.data["analysis"][group][int(index.partition("]")[0])]
    try:
        if is_recording(path, item):
            check_recording_model(scenario.data["model"]["type"], key)
        load_target(path, item)
    except ScenarioError as exc:
        raise exc.in_file(where) if where else exc from None
    except DataFileError as exc:
        raise ScenarioError(f"cannot use the target: {exc}", key=key, file=where) from None


def _csv_options(section: dict, path: Path, fmt: str) -> dict:
    if fmt == "ddf" or (fmt == "auto" and path.suffix.lower() == ".ddf"):
        return {}
    return {k: section[k] for k in ("time_unit", "length_unit", "force_unit") if k in section}
