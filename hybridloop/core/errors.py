"""The project's exceptions: each names where the problem is and what was expected."""

from __future__ import annotations


def one_line(text: str) -> str:
    """``text`` with every non-printable character escaped (``\\x1e``, ``\\n``, ...): a
    message stays one line whatever a file's keys or values hold (``str.splitlines`` also
    breaks at \\x1c-\\x1e, \\x85 and \\u2028)."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


class HybridloopError(Exception):
    """Base class of every error hybridloop raises on purpose."""


class ScenarioError(HybridloopError, ValueError):
    """A scenario file (or a --set override) is malformed or out of range.

    ``str(err)`` is one line: ``FILE: key 'a.b': what was expected, got what``.
    """

    def __init__(self, message: str, *, file: str | None = None, key: str | None = None):
        self.file = file
        self.key = key
        self.message = message
        super().__init__(self._line())

    def _line(self) -> str:
        where = f"{self.file}: " if self.file else ""
        what = f"key '{self.key}': " if self.key else ""
        return one_line(f"{where}{what}{self.message}")

    def in_file(self, file: str) -> ScenarioError:
        """The same error, attributed to ``file``."""
        return ScenarioError(self.message, file=file, key=self.key)


class DataFileError(HybridloopError, ValueError):
    """A recording cannot be read: names the file, the line and what was expected."""

    def __init__(self, message: str, *, file: str | None = None, line: int | None = None):
        self.file = file
        self.line = line
        where = f"{file}" if file else ""
        if line is not None:
            where += f":{line}"
        super().__init__(one_line(f"{where}: {message}" if where else message))


class DegenerateProtocolError(HybridloopError, ValueError):
    """A stimulus protocol for which a shape-space quantity is undefined (the cause is named)."""
