"""Run folders: atomic reservation, guarded replacement, temporaries and permissions.

A run reserves its folder by creating it (``os.mkdir`` is atomic: of N concurrent runs
exactly one gets each name), builds the results in a hidden temporary sibling
``.<name>.<pid>.<token>.tmp`` and, when complete, renames the temporary onto the empty
reserved folder. So N concurrent runs into ``runs/<name>`` give N complete folders
(``<name>``, ``<name>-2``, ...), an explicit ``--out`` that exists is never replaced
without ``--overwrite``, and ``--overwrite`` only replaces a hybridloop run folder.
Folders are made with ``os.mkdir`` (mode 0777 less the umask: the user's usual
permissions, not the 0700 of ``mkdtemp``). Temporaries of processes that are gone
(after ``kill -9``) are removed by the next run into the same parent, which says so.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import secrets
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

from ..core.errors import HybridloopError

RUN_FOLDER_FILES = ("summary.json", "scenario.toml")
_TMP = re.compile(r"^\.(?P<name>.+)\.(?P<pid>\d+)\.[0-9a-f]{8}\.tmp$")
_OLD = re.compile(r"^\.(?P<name>.+)\.old-(?P<pid>\d+)$")
# A temporary's name adds ".", ".<pid>.<token>.tmp" and a "-<k>" suffix may follow the name.
NAME_RESERVE = 40


def is_run_folder(path: Path) -> bool:
    """A folder hybridloop wrote: it holds ``summary.json`` and ``scenario.toml``."""
    return path.is_dir() and all((path / f).is_file() for f in RUN_FOLDER_FILES)


@dataclass
class Reservation:
    """The reserved ``out`` (an empty folder, or a run folder to replace) and its temporary."""

    out: Path
    tmp: Path
    replace: bool  # out is an existing run folder that --overwrite replaces

    def commit(self) -> Path:
        """Put the finished temporary in place; a folder that appeared in ``out`` meanwhile
        is kept, and the result goes to a fresh ``<out>-k`` instead (nothing is lost)."""
        if self.replace:
            _swap(self.tmp, self.out)
            return self.out
        try:
            os.rename(self.tmp, self.out)  # onto our own empty placeholder
            return self.out
        except OSError as exc:
            if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
                raise
        fresh = reserve_unique(self.out)
        os.rename(self.tmp, fresh)
        print(f"hybridloop: {self.out} was filled by someone else while the run worked; the "
              f"results are in {fresh}", file=sys.stderr)
        return fresh

    def abandon(self) -> None:
        """Remove the temporary and the empty placeholder (a failed or interrupted run)."""
        shutil.rmtree(self.tmp, ignore_errors=True)
        if not self.replace:
            with contextlib.suppress(OSError):  # only if still empty: never someone's files
                self.out.rmdir()


def reserve(out: Path, *, unique: bool = False, overwrite: bool = False) -> Reservation:
    """Reserve ``out`` (``unique``: the first free of ``out``, ``out-2``, ...) and make its
    temporary sibling. Raises ``HybridloopError`` (one line) when that is not possible."""
    out = check_out_path(out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _os_error(exc, out.parent, "cannot create the parent folder") from None
    remove_stale(out.parent)
    replace = False
    if unique:
        out = reserve_unique(out)
    else:
        try:
            os.mkdir(out)
        except FileExistsError:
            if not overwrite:
                raise HybridloopError(f"{out}: the output folder exists (choose another --out, "
                                      "or pass --overwrite)") from None
            if not is_run_folder(out):
                raise HybridloopError(f"{out}: --overwrite only replaces a hybridloop run folder "
                                      f"(one holding {' and '.join(RUN_FOLDER_FILES)}); this "
                                      "is not one, so it is left alone") from None
            replace = True
        except OSError as exc:
            raise _os_error(exc, out, "cannot create the output folder") from None
    tmp = out.parent / f".{out.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp"
    try:
        os.mkdir(tmp)
    except OSError as exc:
        if not replace:
            out.rmdir()
        raise _os_error(exc, tmp, "cannot create the temporary folder") from None
    return Reservation(out, tmp, replace)


def check_out_path(out: Path) -> Path:
    """Refuse output folders that cannot be a run folder: ``.``, ``..``, ``/``, a name too
    long for the file system, a parent that is a regular file, a read-only place."""
    if out.name in ("", ".", "..") or out.resolve() == Path(out.anchor or "/"):
        raise HybridloopError(f"{str(out)!r}: not usable as a run folder (expected a new folder "
                              "name such as runs/x, not '.', '..' or '/')")
    limit = _name_max(out.parent) - NAME_RESERVE
    if len(os.fsencode(out.name)) > limit:
        raise HybridloopError(f"{out.name[:40]}...: the run folder name is "
                              f"{len(os.fsencode(out.name))} bytes long; at most {limit} fit "
                              "(with the temporary's suffix) in a file name here")
    for parent in [out.parent, *out.parent.parents]:
        if parent.exists():
            if not parent.is_dir():
                raise HybridloopError(f"{out}: {parent} is a file, not a folder")
            if str(parent.resolve()).startswith(("/proc", "/sys")):
                raise HybridloopError(f"{out}: {parent} is a kernel file system, not a place "
                                      "for run folders")
            break
    return out


def _name_max(folder: Path) -> int:
    for candidate in (folder, *folder.parents):
        if candidate.is_dir():
            try:
                return int(os.pathconf(candidate, "PC_NAME_MAX"))
            except (OSError, ValueError):
                break
    return 255


def reserve_unique(base: Path) -> Path:
    """Create and return the first free of ``base``, ``base-2``, ... (``os.mkdir`` is atomic:
    concurrent callers get different folders)."""
    k = 1
    while True:
        candidate = base if k == 1 else base.with_name(f"{base.name}-{k}")
        try:
            os.mkdir(candidate)
            return candidate
        except FileExistsError:
            k += 1
        except OSError as exc:
            raise _os_error(exc, candidate, "cannot create the output folder") from None


def _swap(tmp: Path, out: Path) -> None:
    """Replace the run folder ``out`` by ``tmp``; the old one is set aside until then."""
    aside = out.with_name(f".{out.name}.old-{os.getpid()}")
    os.rename(out, aside)
    try:
        os.rename(tmp, out)
    except BaseException:
        os.rename(aside, out)
        raise
    shutil.rmtree(aside, ignore_errors=True)


def remove_stale(parent: Path) -> list[Path]:
    """Remove temporaries in ``parent`` whose process is gone, with their empty placeholder;
    say so on stderr. Returns what was removed."""
    removed = []
    try:
        entries = list(os.scandir(parent))
    except OSError:
        return removed
    for entry in entries:
        match = _TMP.match(entry.name) or _OLD.match(entry.name)
        if not match or not entry.is_dir(follow_symlinks=False):
            continue
        pid = int(match.group("pid"))
        if pid == os.getpid() or _alive(pid):
            continue
        path = Path(entry.path)
        original = parent / match.group("name")
        if _OLD.match(entry.name) and not original.exists():
            os.rename(path, original)  # it died mid-swap: the old run folder goes back
            print(f"hybridloop: restored {original} from {path}, set aside by process {pid}, "
                  "which is gone", file=sys.stderr)
            continue
        shutil.rmtree(path, ignore_errors=True)
        if _TMP.match(entry.name):
            with contextlib.suppress(OSError):  # the empty folder it had reserved, if empty
                original.rmdir()
        removed.append(path)
        print(f"hybridloop: removed {path}, a temporary folder left by process {pid}, which "
              "is gone", file=sys.stderr)
    return removed


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's process
    return True


def _os_error(exc: OSError, path: Path, what: str) -> HybridloopError:
    reason = exc.strerror or str(exc)
    if exc.errno == errno.EROFS:
        reason = "read-only file system"
    return HybridloopError(f"{path}: {what} ({reason})")
