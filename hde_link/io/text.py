"""Reading a text input file: UTF-8 with or without a byte-order mark, or a clear error."""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator
from pathlib import Path

from hde_link.core.types import shown
from hde_link.io.errors import InputError


def read_text(path: str | Path, lenient: bool = False) -> str:
    """The whole file as text (UTF-8; a leading byte-order mark, as spreadsheet programs
    write it, is dropped). `lenient`: bytes that are not UTF-8 read as U+FFFD, which no
    number holds (the readers skip a row with one in a cell they read, or, IMU CSVs, repair
    the cell as a NaN).

    Raises:
        InputError: the file is not UTF-8 text (names the line of the first bad byte;
            not when `lenient`), or not a regular file (`regular_file`).
        OSError: the file cannot be read.
    """
    data = regular_file(path).read_bytes()
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        if lenient:
            return data.decode("utf-8-sig", errors="replace")
        line = data.count(b"\n", 0, e.start) + 1
        raise InputError(str(path), line, f"not UTF-8 text (byte 0x{data[e.start]:02x} at "
                                          f"offset {e.start})") from None


def regular_file(path: str | Path) -> Path:
    """`path`, if it names a regular file (or a link to one). A folder, a device or a pipe
    is refused: /dev/zero never ends and a pipe with no writer never answers; so is a
    compressed file (gzip, bzip2, xz, zip, zstd), named as such.

    Raises:
        InputError: it exists but is not a regular file, or it is compressed. OSError: it
            does not exist or cannot be read.
    """
    p = Path(path)
    if not p.is_file() and p.exists():
        raise InputError(str(p), 0, "not a regular file (a folder, a device or a pipe)")
    if p.is_file():
        with open(p, "rb") as fh:
            magic = fh.read(4)
        for head, kind, tool in _COMPRESSED:
            if magic.startswith(head):
                raise InputError(str(p), 0, f"{kind}-compressed: uncompress it first ({tool})")
    return p


#: the first bytes of compressed files a recording may come as: (magic, kind, tool)
_COMPRESSED = ((b"\x1f\x8b", "gzip", "gunzip"), (b"BZh", "bzip2", "bunzip2"),
               (b"\xfd7zX", "xz", "unxz"), (b"PK\x03\x04", "zip", "unzip"),
               (b"\x28\xb5\x2f\xfd", "zstd", "unzstd"))


def parse_number(cell: str) -> float:
    """A stripped cell of a text file as a float ('' = NaN).

    Raises:
        ValueError: anything float() would not read, and also what Python alone reads and
            no instrument writes: `1_000`, digits of other scripts (a fullwidth `１`).
    """
    if "_" in cell or not cell.isascii():
        raise ValueError(cell)
    return float(cell) if cell else float("nan")


def header_sizes(header: list[str]) -> tuple[int, int]:
    """(least, most) cells of a data row under `header`: its named columns (empty names at
    its end, a trailing comma's, need no cell) and all its cells, for `row_values`."""
    named = len(header)
    while named and not header[named - 1].strip():
        named -= 1
    return named, len(header)


def data_rows(records: Iterable[tuple[int, list[str]]]
              ) -> Iterator[tuple[int, list[str], bool]]:
    """(line, cells, last) of each CSV record that is not blank; `last`: no such record
    follows (where a logger that stopped mid-line cut it)."""
    held: tuple[int, list[str]] | None = None
    for line, cells in records:
        if not cells or all(not c.strip() for c in cells):
            continue
        if held is not None:
            yield (*held, False)
        held = line, cells
    if held is not None:
        yield (*held, True)


def row_values(cells: list[str], sizes: tuple[int, int], columns: tuple[str, ...],
               idx: list[int], line: int, name: str, last: bool = False) -> list[float]:
    """`finite_cells` of a data row under a header of `sizes` (`header_sizes`), which it may
    not outgrow (a decimal comma splits a number in two; empty cells after it are fine),
    and, the `last` row, not fall short of in a cell that is read (a logger stopped
    mid-line there may have cut the number; rows before it may leave cells off)."""
    least, most = sizes
    if last and len(cells) < least and len(cells) - 1 in idx:
        raise InputError(name, line, f"a truncated row ({len(cells)} cells, the header "
                                     f"names {least})")
    longer = longer_than_header(cells, most)
    if longer:
        raise InputError(name, line, longer)
    return finite_cells(cells, columns, idx, line, name)


def longer_than_header(cells: list[str], most: int) -> str:
    """Why a data row has outgrown a header of `most` cells (a decimal comma splits a number
    in two; empty cells after the header's are fine), "" when it has not."""
    if len(cells) > most and any(c.strip() for c in cells[most:]):
        return f"more cells than the header has ({len(cells)}, the header {most}: a decimal comma?)"
    return ""


def finite_cells(cells: list[str], columns: tuple[str, ...], idx: list[int], line: int,
                 name: str) -> list[float]:
    """The cells at `idx` of one CSV row as finite numbers, in the order of `columns`.

    Raises:
        InputError: naming file `name` and `line`: a truncated row, a cell that is empty,
            not a number or not finite (naming its column).
    """
    if len(cells) <= max(idx):
        raise InputError(name, line, f"a truncated row ({len(cells)} cells, "
                                     f"{max(idx) + 1} needed)")
    out = []
    for col, i in zip(columns, idx, strict=True):
        cell = cells[i].strip()
        if not cell:
            raise InputError(name, line, f"{col} is empty")
        try:
            v = parse_number(cell)
        except ValueError:
            what = ("holds U+FFFD, the mark of bytes that are not UTF-8 text" if "\ufffd" in
                    cell else "is not a number")
            raise InputError(name, line, f"{col} {what} ({shown(cell)})") from None
        if not math.isfinite(v):
            raise InputError(name, line, f"{col} is not finite ({shown(cell)})")
        out.append(v)
    return out


def is_dir(path: Path) -> bool:
    """Whether `path` is a folder; False also for a name the system refuses (see `is_file`)."""
    try:
        return path.is_dir()
    except (OSError, ValueError):
        return False


def is_file(path: Path) -> bool:
    """Whether `path` is a file; False also for a name the system refuses (too long, a NUL
    byte), where `Path.is_file` raises."""
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False
