"""The documentation stands on its own: links resolve, figures are small committed PNGs,
ARCHITECTURE.md's module tables are the module docstrings (``tests/tools/architecture.py``),
and no page cites files outside the project."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path
from urllib.parse import unquote

import pytest
from tools.architecture import END, START, current_tables, module_tables, updated

ROOT = Path(__file__).resolve().parents[1]
PAGES = [*(ROOT / p for p in ("README.md", "ARCHITECTURE.md", "CONTRIBUTING.md", "CHANGELOG.md")),
         *sorted((ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
FENCE = re.compile(r"^(```|~~~).*?^\1", re.M | re.S)
FIGURE_LIMIT = 200_000  # bytes per PNG under docs/figures/


def _prose(text: str) -> str:
    """The page without its fenced code blocks (links there are examples, not links)."""
    return FENCE.sub("", text)


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*]|<[^>]+>", "", heading.strip().lower())
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", text)
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    seen: dict[str, int] = {}
    out = set()
    for line in _prose(page.read_text()).splitlines():
        m = re.match(r"#{1,6}\s+(.*)", line)
        if not m:
            continue
        slug = _slug(m.group(1))
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        out.add(slug if n == 0 else f"{slug}-{n}")
    return out


def _links(page: Path) -> list[str]:
    return LINK.findall(_prose(page.read_text()))


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_relative_link_points_to_an_existing_file(page: Path):
    bad = []
    for target in _links(page):
        if re.match(r"[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto:
            continue
        path, _, anchor = unquote(target).partition("#")
        dest = (page.parent / path).resolve() if path else page
        if not dest.exists():
            bad.append(f"{target} (no such file)")
        elif anchor and dest.suffix == ".md" and anchor not in _anchors(dest):
            bad.append(f"{target} (no such heading in {dest.name})")
    assert not bad, f"{page.name}: broken links: {bad}"


def test_the_readme_shows_figures_that_are_small_pngs_in_docs_figures():
    images = [t for t in LINK.findall(_prose((ROOT / "README.md").read_text()))
              if t.endswith(".png")]
    assert len(images) >= 6, "one figure per capability in the tour"
    for target in images:
        path = (ROOT / target).resolve()
        assert path.parent == ROOT / "docs" / "figures", f"{target}: keep figures in docs/figures/"
    for png in (ROOT / "docs" / "figures").glob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png.name
        assert png.stat().st_size < FIGURE_LIMIT, f"{png.name}: re-save it under 200 KB"


def _tracked_docs() -> list[Path]:
    """Every Markdown file git tracks, plus the documentation pages (tracked or not yet)."""
    try:
        out = subprocess.run(["git", "ls-files", "*.md"], cwd=ROOT, capture_output=True,
                             text=True, check=True).stdout.split()
    except (OSError, subprocess.CalledProcessError):
        out = []
    return sorted({*(ROOT / p for p in out), *PAGES})


def test_no_file_cites_files_outside_the_project():
    """Docs and code stand on their own (the pattern is assembled so this file passes too)."""
    outside = re.compile("|".join(["DESIGN" + r"\.md", r"\.\./" + "shared", "/work/" + "shared"]))
    files = [*_tracked_docs(), *ROOT.glob("hybridloop/**/*.py"), *ROOT.glob("kernels/*.py"),
             *ROOT.glob("tests/*.py")]
    bad = [f"{p.relative_to(ROOT)}: {m.group(0)}" for p in files if p.exists()
           for m in outside.finditer(p.read_text(errors="replace"))]
    assert not bad, f"the project must stand on its own: {bad}"


def test_the_module_tables_are_the_module_docstrings():
    """ARCHITECTURE.md's module tables are generated: one row per module of the tree, its
    docstring's first paragraph, so the page cannot drift from the code."""
    assert current_tables((ROOT / "ARCHITECTURE.md").read_text()) == module_tables(), (
        "run `python tests/tools/architecture.py write`")


def _fake_tree(root: Path) -> None:
    for rel, text in {
        "hybridloop/core/__init__.py": "",
        "hybridloop/core/zeta.py": '"""Zeta ``z`` | pipes.\n\nLonger description."""\n',
        "hybridloop/core/alpha.py": '"""Alpha, on two\n    lines."""\nx = 1\n',
        "hybridloop/core/sub/beta.py": '"""Beta."""\n',
        "kernels/__init__.py": '"""Kernels."""\n',
        "kernels/k.py": '"""A kernel."""\n',
    }.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    (root / "ARCHITECTURE.md").write_text(
        "| rank | subpackage | why |\n|---|---|---|\n| – | `kernels/` (k) | k |\n"
        f"| 0 | `core/` | c |\n\nbefore\n{START}\nstale\n{END}\nafter\n")


def test_the_generator_orders_folders_by_the_layer_table_and_refuses_gaps(tmp_path):
    _fake_tree(tmp_path)
    tables = module_tables(tmp_path)
    assert tables == "\n".join([
        "**`kernels/`** (`hybridloop.kernels`)", "", "| module | |", "|---|---|",
        "| `k.py` | A kernel. |", "",
        "**`core/`**", "", "| module | |", "|---|---|",
        "| `alpha.py` | Alpha, on two lines. |",
        r"| `zeta.py` | Zeta `z` \| pipes. |",
        "| `sub/beta.py` | Beta. |"])
    page = (tmp_path / "ARCHITECTURE.md").read_text()
    assert current_tables(page) == "stale"
    assert updated(page, tables).endswith(f"before\n{START}\n{tables}\n{END}\nafter\n")
    (tmp_path / "hybridloop" / "core" / "bare.py").write_text("x = 1\n")
    with pytest.raises(ValueError, match=r"without a docstring: \['hybridloop/core/bare.py'\]"):
        module_tables(tmp_path)
    (tmp_path / "hybridloop" / "core" / "bare.py").unlink()
    (tmp_path / "hybridloop" / "extra").mkdir()
    (tmp_path / "hybridloop" / "extra" / "c.py").write_text('"""C."""\n')
    with pytest.raises(ValueError, match=r"layer table lacks \['extra'\]"):
        module_tables(tmp_path)


def test_every_module_path_named_in_the_docs_exists():
    """`hybridloop/x/y.py` and `kernels/x.py` paths in the docs are files of the tree."""
    named = re.compile(r"\b((?:hybridloop|kernels)/[\w/]+\.py)\b")
    files = [ROOT / "README.md", ROOT / "ARCHITECTURE.md", *ROOT.glob("docs/*.md")]
    missing = [f"{p.name}: {m}" for p in files for m in named.findall(p.read_text())
               if not (ROOT / m).is_file()]
    assert not missing, missing
