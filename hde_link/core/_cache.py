"""Where numba keeps the compiled core: one folder per version of the core's source.

numba checks a cached function against its own file only, and the kernels read constants
(the layout of the state vectors) from other files of the core: after a `git pull` that
changed `layout.py` alone, a kernel cached before would read its vectors with the old layout
(a wrong answer or a crash). So the core compiles into a folder named by a hash of all its
source files; a `NUMBA_CACHE_DIR` of the user's own is left as it is (and then so is this
hazard).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numba

_CONFIG: Any = numba.config  # its settings are made at run time: no types for them


@contextlib.contextmanager
def compiled_cache() -> Iterator[None]:
    """Kernels decorated inside this block cache under `~/.cache/hde-link/core-HASH` (or
    `$XDG_CACHE_HOME`); numba's setting is put back after it, for other numba code."""
    before = _CONFIG.CACHE_DIR
    if before or os.environ.get("NUMBA_CACHE_DIR"):
        yield
        return
    try:
        folder = cache_folder()
    except (OSError, RuntimeError):  # no home, sources unreadable: numba's own places
        yield
        return
    _CONFIG.CACHE_DIR = str(folder)
    try:
        yield
    finally:
        _CONFIG.CACHE_DIR = before


def cache_folder() -> Path:
    """`~/.cache/hde-link/core-HASH`: HASH of the bytes of every source file of the core."""
    core = Path(__file__).resolve().parent
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sorted(core.glob("*.py"))))
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "hde-link" / f"core-{digest.hexdigest()[:16]}"
