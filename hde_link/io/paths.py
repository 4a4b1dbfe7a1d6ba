"""Paths: the files that sit beside a recording, and outputs checked before a long run, so
that a typo costs nothing."""

from __future__ import annotations

import contextlib
import contextvars
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

#: endings of recorded files; NAME names the files beside one (NAME.reference.csv, ...)
RECORDING_SUFFIXES = (".odom.log", ".imu.csv", ".intervals.csv", ".wheels.csv",
                      ".speed-yaw.csv", ".poses.csv")


def recording_name(path: Path) -> str:
    """NAME of a recording `NAME.odom.log`, `NAME.imu.csv`, `NAME.intervals.csv`,
    `NAME.wheels.csv`, `NAME.speed-yaw.csv` or `NAME.poses.csv`; of any other file its stem
    (`walk.csv`: `walk`)."""
    for suffix in RECORDING_SUFFIXES:
        if path.name.endswith(suffix) and path.name != suffix:
            return path.name.removesuffix(suffix)
    return path.stem


def beside(path: Path, suffix: str) -> Path:
    """The file NAME + `suffix` beside a recording (`NAME.reference.csv`, `NAME.truth.csv`)."""
    return path.with_name(recording_name(path) + suffix)


def check_output(option: str, path: Path, others: tuple[tuple[str, Path], ...] = (),
                 suffix: str | None = None) -> None:
    """Raise ValueError naming `option` when `path` cannot be written as a file: it is a
    folder, a part of its folder path is a file, it is one of the `others` ((name, path) of
    files read or written before it: they would be overwritten), it is an existing file with
    other names (hard links: one may be an input), or it, or the file it links to, does not
    end in `suffix`. Missing folders are fine (they are made when it is written)."""
    if suffix is not None and path.suffix.lower() != suffix:
        raise ValueError(f"{option}: {path} must end in {suffix}")
    if suffix is not None and path.resolve().suffix.lower() != suffix:  # a link to another file
        raise ValueError(f"{option}: {path} is a link to {path.resolve()}, which does not end "
                         f"in {suffix}: it would be overwritten")
    if path.is_dir():
        raise ValueError(f"{option}: {path} is a folder; give a file name")
    if path.exists() and not path.is_file():  # a device or a pipe, written as it is
        if not os.access(path, os.W_OK):
            raise ValueError(f"{option}: {path} is not writable")
    else:  # a file, put in place from a new one beside it: its folder is written
        check_output_folder(option, path.parent)
    for name, other in others:
        if path.resolve() == other.resolve():
            raise ValueError(f"{option}: {path} is {name} too: it would be overwritten")
    if _hard_links(path) > 1:
        raise ValueError(f"{option}: {path} is one file with {_hard_links(path) - 1} other "
                         "name(s) (hard links), perhaps an input: writing it would change "
                         "them too; give a new file name")


def profile_read(profile: str | None) -> tuple[tuple[str, Path], ...]:
    """("--profile", its file) when `profile` names a file (not a shipped profile's name):
    one of the `others` of `check_output`, never to be written."""
    return (("--profile", Path(profile)),) if profile and Path(profile).is_file() else ()


def check_output_folder(option: str, folder: Path) -> None:
    """Raise ValueError naming `option` when `folder`, or a folder of its path, is a file,
    or the nearest folder of its path that exists cannot be written (said before a
    simulation runs, not after it). Missing folders are fine (they are made)."""
    existing = next((q for q in (folder, *folder.parents) if q.exists()), None)
    if existing is None:
        return
    where = "" if existing == folder else f" (in the path {folder})"
    if not existing.is_dir():
        raise ValueError(f"{option}: {existing} is a file, not a folder{where}")
    if not os.access(existing, os.W_OK | os.X_OK):  # said before the work, not after it
        raise ValueError(f"{option}: the folder {existing} is not writable{where}")


def _hard_links(path: Path) -> int:
    """How many names the file at `path` has (0 if there is none)."""
    try:
        return path.stat().st_nlink if path.is_file() else 0
    except (OSError, ValueError):
        return 0


@contextlib.contextmanager
def written(path: Path, mode: str = "w", **open_kw: Any) -> Iterator[IO[Any]]:
    """A file to write `path` with: a new file beside it, put in its place (os.replace) when
    the block ends without an error (inside `all_or_none`: when that ends), and removed when
    it raises. A write that fails part way (a full disk) leaves no half-written file, and
    the file that was there as it was. The folders are made. A link there is replaced, the
    file it links to left as it is (a link left in an output folder never leads a write
    outside it); a device or pipe that is there (/dev/null) is written as it is."""
    if path.exists() and not path.is_file():
        with open(path, mode, **open_kw) as fh:
            yield fh
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    try:  # the new file's name is short: a file name near the longest allowed is fine too
        fd, part = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name[:32]}.",
                                    suffix=".part")
    except OSError as exc:  # a folder not writable: name the file asked for, not ours
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    try:
        with os.fdopen(fd, mode, **open_kw) as fh:
            yield fh
        os.chmod(part, stat.S_IMODE(path.stat().st_mode) if path.exists() else _MODE)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(part)
        if isinstance(exc, OSError) and exc.filename is None:  # a full disk: name the file
            raise OSError(exc.errno, exc.strerror, str(path)) from None
        raise
    pending = _PENDING.get()
    if pending is None:
        _put_in_place([(part, path)])
    else:
        pending.append((part, path))


@contextlib.contextmanager
def all_or_none() -> Iterator[None]:
    """The files `written` inside the block are put in place together when it ends without
    an error, and none of them when it raises (a command that fails leaves no output)."""
    pending: list[tuple[str, Path]] = []
    token = _PENDING.set(pending)
    try:
        yield
    except BaseException:
        for part, _ in pending:
            with contextlib.suppress(OSError):
                os.unlink(part)
        raise
    finally:
        _PENDING.reset(token)
    _put_in_place(pending)


def _put_in_place(parts: list[tuple[str, Path]]) -> None:
    """Each new file onto its place; if one cannot be put there, the rest are removed."""
    try:
        for part, target in parts:
            os.replace(part, target)
    except OSError:
        for part, _ in parts:  # those put in place are no longer there to remove
            with contextlib.suppress(OSError):
                os.unlink(part)
        raise


_PENDING: contextvars.ContextVar[list[tuple[str, Path]] | None] = contextvars.ContextVar(
    "pending_outputs", default=None)


def _default_mode() -> int:
    """The permissions a new file gets (0666 less the umask), which mkstemp's 0600 is not."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


_MODE = _default_mode()


def recorded_data_dir() -> Path:
    """The recorded data of ../shared/data (its README): beside the project's folder, or
    where the environment variable HDE_LINK_DATA says (a clone elsewhere)."""
    given = os.environ.get("HDE_LINK_DATA")
    return Path(given) if given else Path(__file__).resolve().parents[2].parent / "shared" / "data"


def no_input(folder: Path, wanted: str) -> ValueError:
    """The error for a folder that holds none of the `wanted` files, is a file, or is not
    there (saying so when HDE_LINK_DATA put it there), or cannot be read."""
    if folder.is_dir() and not os.access(folder, os.R_OK | os.X_OK):  # its files unseen
        return ValueError(f"{folder}: the folder cannot be read (permission denied), so no "
                          f"{wanted} was found in it")
    if folder.is_dir():
        return ValueError(f"{folder}: no {wanted}")
    if folder.exists():
        return ValueError(f"{folder}: a file, not a folder: give the folder that holds "
                          f"{wanted} (`hde-link replay FILE` reads one file)")
    given = os.environ.get("HDE_LINK_DATA")
    if given:
        why = f" (HDE_LINK_DATA is {given})" if folder.is_relative_to(given) else ""
    else:  # ../shared/data asked for from a clone that is not beside it
        why = (" (the recorded data: from a clone elsewhere, give their folder, or set "
               "HDE_LINK_DATA to it for the tests and benches)"
               if {"shared", "data"} <= set(folder.parts) else "")
    return ValueError(f"{folder}: no such folder{why}")
