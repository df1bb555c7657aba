"""ARCHITECTURE.md's module tables, generated from the module docstrings; a size report.

    python tests/tools/architecture.py write      # regenerate the tables between the markers
    python tests/tools/architecture.py check      # exit 1, with a diff, if they are stale
    python tests/tools/architecture.py sizes [N]  # the N longest modules and functions

A module's row is the first paragraph of its docstring (PEP 257's summary, joined into one
line; ``code`` becomes `code`), so the table says what the code says and cannot drift from
it: change the docstring, then rerun ``write``. Folders appear in the order of the layer
table of ARCHITECTURE.md ("| rank | subpackage | ..."), modules alphabetically, those of a
folder before those of its subfolders. Only ``ast`` reads the source: nothing is imported.

``sizes`` is a report for review, not a rule: no length of module or function is enforced.
"""

from __future__ import annotations

import ast
import difflib
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
START, END = "<!-- modules:start -->", "<!-- modules:end -->"
LAYER_ROW = re.compile(r"^\|\s*(?:\d+|–|-)\s*\|\s*`(\w+)/`")
LONG_SUMMARY = 200  # characters; longer first paragraphs are reported by `check`


def layer_folders(architecture: str) -> list[str]:
    """The subpackages of the layer table, in its order (kernels/ included)."""
    return [m.group(1) for line in architecture.splitlines() if (m := LAYER_ROW.match(line))]


def tree(root: Path = ROOT) -> dict[str, list[tuple[str, Path]]]:
    """Per folder (``core``, ..., ``kernels``), its modules as (path within the folder, file);
    ``__init__.py`` files are left out (a package's docstring describes the folder)."""
    out: dict[str, list[tuple[str, Path]]] = {}
    files = [(p.relative_to(root / "hybridloop"), p) for p in (root / "hybridloop").rglob("*.py")]
    files += [(p.relative_to(root), p) for p in (root / "kernels").glob("*.py")]
    for rel, path in files:
        if len(rel.parts) < 2 or rel.name == "__init__.py":
            continue
        inner = Path(*rel.parts[1:])
        out.setdefault(rel.parts[0], []).append((inner.as_posix(), path))
    for rows in out.values():
        rows.sort(key=lambda row: (len(Path(row[0]).parts) > 1, row[0]))
    return out


def summary(path: Path) -> str | None:
    """The first paragraph of the module's docstring as one Markdown line (None: none)."""
    doc = ast.get_docstring(ast.parse(path.read_text()))
    if not doc or not doc.strip():
        return None
    first = " ".join(doc.strip().split("\n\n", 1)[0].split())
    return first.replace("``", "`").replace("|", r"\|")


def module_tables(root: Path = ROOT) -> str:
    """The Markdown between the markers: one table per folder, one row per module."""
    folders = tree(root)
    order = layer_folders((root / "ARCHITECTURE.md").read_text())
    unranked = sorted(set(folders) - set(order))
    if unranked:
        raise ValueError(f"ARCHITECTURE.md's layer table lacks {unranked}")
    missing = [str(p.relative_to(root)) for rows in folders.values() for _, p in rows
               if summary(p) is None]
    if missing:
        raise ValueError(f"modules without a docstring: {missing}")
    out = []
    for folder in (f for f in order if f in folders):
        title = f"**`{folder}/`**" + (" (`hybridloop.kernels`)" if folder == "kernels" else "")
        out += [title, "", "| module | |", "|---|---|"]
        out += [f"| `{inner}` | {summary(path)} |" for inner, path in folders[folder]]
        out.append("")
    return "\n".join(out).rstrip("\n")


def current_tables(architecture: str) -> str:
    """What ARCHITECTURE.md holds between the markers now."""
    if START not in architecture or END not in architecture:
        raise ValueError(f"ARCHITECTURE.md lacks the markers {START} ... {END}")
    return architecture.split(START, 1)[1].split(END, 1)[0].strip("\n")


def updated(architecture: str, tables: str) -> str:
    """``architecture`` with ``tables`` between the markers."""
    current_tables(architecture)  # checks the markers
    head, rest = architecture.split(START, 1)
    return f"{head}{START}\n{tables}\n{END}{rest.split(END, 1)[1]}"


def long_summaries(root: Path = ROOT) -> list[str]:
    """Modules whose summary is long for a table row: a hint to split the docstring's first
    paragraph, never an error."""
    return [f"{p.relative_to(root)}: {len(text)} characters" for rows in tree(root).values()
            for _, p in rows if (text := summary(p)) and len(text) > LONG_SUMMARY]


def sizes(root: Path = ROOT, most: int = 15) -> str:
    """The longest modules (lines) and functions (lines), for review."""
    modules, functions = [], []
    paths = [*(root / "hybridloop").rglob("*.py"), *(root / "kernels").glob("*.py")]
    for path in paths:
        text = path.read_text()
        rel = path.relative_to(root).as_posix()
        modules.append((text.count("\n"), rel))
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                functions.append((node.end_lineno - node.lineno + 1,
                                  f"{rel}:{node.lineno} {node.name}"))
    total = sum(n for n, _ in modules)
    out = [f"{total} lines in {len(modules)} modules (hybridloop/ and kernels/)", "",
           f"longest modules (of {len(modules)}):"]
    out += [f"  {n:5d}  {name}" for n, name in sorted(modules, reverse=True)[:most]]
    out += ["", f"longest functions (of {len(functions)}):"]
    out += [f"  {n:5d}  {name}" for n, name in sorted(functions, reverse=True)[:most]]
    return "\n".join(out)


def main(argv: list[str]) -> int:
    command = argv[0] if argv else ""
    page = ROOT / "ARCHITECTURE.md"
    if command == "sizes":
        print(sizes(most=int(argv[1]) if len(argv) > 1 else 15))
        return 0
    if command not in ("write", "check"):
        print("usage: python tests/tools/architecture.py write | check | sizes [N]",
              file=sys.stderr)
        return 2
    text = page.read_text()
    new = updated(text, module_tables())
    for line in long_summaries():
        print(f"long summary (split the docstring's first paragraph?): {line}",
              file=sys.stderr)
    if command == "write":
        if new != text:
            page.write_text(new)
            print(f"updated {page.relative_to(ROOT)}")
        return 0
    if new == text:
        return 0
    sys.stdout.writelines(difflib.unified_diff(text.splitlines(True), new.splitlines(True),
                                               "ARCHITECTURE.md", "generated"))
    print("the module tables are stale: run `python tests/tools/architecture.py write`",
          file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
