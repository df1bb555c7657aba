"""The release files agree with the package: CITATION.cff and CHANGELOG.md name the version
``hybridloop.__version__`` holds, LICENSE is the MIT text, and the installed metadata carries it."""

from __future__ import annotations

import datetime
import importlib.metadata
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml  # a dependency of dask, so every install of hybridloop has it

import hybridloop

ROOT = Path(__file__).resolve().parents[1]
MIT_GRANT = ("Permission is hereby granted, free of charge, to any person obtaining a copy of this "
             "software and associated documentation files (the \"Software\"), to deal in the "
             "Software without restriction")
MIT_WARRANTY = "THE SOFTWARE IS PROVIDED \"AS IS\", WITHOUT WARRANTY OF ANY KIND"


def _load_toml(text: str) -> dict:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib
    return tomllib.loads(text)


def _words(text: str) -> str:
    return " ".join(text.split())


@pytest.fixture(scope="module")
def citation() -> dict:
    return yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))


def test_citation_is_cff_1_2_0_software_at_the_package_version(citation):
    assert citation["cff-version"] == "1.2.0"
    assert citation["type"] == "software"
    assert str(citation["version"]) == hybridloop.__version__
    assert isinstance(citation["date-released"], datetime.date)
    assert citation["license"] == "MIT"
    for key in ("message", "title", "abstract"):
        assert isinstance(citation[key], str) and citation[key].strip(), key
    assert citation["authors"] and all("name" in a or "family-names" in a
                                       for a in citation["authors"])


def test_citation_references_the_paper_it_implements(citation):
    (paper,) = [r for r in citation["references"]
                if r["title"] == "Rheological basis of skeletal muscle work loops"]
    assert [a["family-names"] for a in paper["authors"]] == ["Nguyen", "Venkadesan"]
    assert paper["type"] == "article"


def test_the_changelog_tops_with_the_package_version_and_has_every_release():
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    releases = re.findall(r"^## \[(\d+\.\d+\.\d+)\] - (\d{4}-\d{2}-\d{2})$", text, re.M)
    assert releases, "no '## [X.Y.Z] - YYYY-MM-DD' entry"
    assert releases[0][0] == hybridloop.__version__
    assert [v for v, _ in releases] == sorted((v for v, _ in releases),
                                              key=lambda v: tuple(map(int, v.split("."))),
                                              reverse=True)
    dates = [datetime.date.fromisoformat(d) for _, d in releases]
    assert dates == sorted(dates, reverse=True)


def test_the_top_changelog_date_is_the_citation_date(citation):
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    top = re.search(r"^## \[\d+\.\d+\.\d+\] - (\S+)$", text, re.M).group(1)
    assert datetime.date.fromisoformat(top) == citation["date-released"]


def test_the_license_is_the_mit_text_with_the_projects_copyright():
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("MIT License\n")
    assert "Copyright (c) 2026 the hybridloop authors" in text
    assert MIT_GRANT in _words(text) and MIT_WARRANTY in _words(text)


def test_the_project_declares_the_license_and_its_file():
    project = _load_toml((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert project["license"] == "MIT"  # an SPDX expression
    assert project["license-files"] == ["LICENSE"]


def test_the_cli_prints_the_package_version():
    done = subprocess.run([sys.executable, "-m", "hybridloop", "--version"], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == f"hybridloop {hybridloop.__version__}"


def test_the_installed_metadata_carries_the_license():
    """Checked on the installed distribution (CI's ``pip install .``; an editable install has
    metadata too). An install built from another version of the sources has stale metadata."""
    try:
        dist = importlib.metadata.distribution("hybridloop")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("hybridloop is not installed (a bare source tree has no metadata)")
    if dist.version != hybridloop.__version__:
        pytest.skip(f"the installed metadata is of hybridloop {dist.version}, the sources are "
                    f"{hybridloop.__version__}: reinstall to check it")
    meta = dist.metadata
    assert meta["License-Expression"] == "MIT"
    assert "LICENSE" in (meta.get_all("License-File") or [])
    (licence,) = [f for f in dist.files or [] if f.name == "LICENSE"]
    assert licence.read_text(encoding="utf-8") == (ROOT / "LICENSE").read_text(encoding="utf-8")
