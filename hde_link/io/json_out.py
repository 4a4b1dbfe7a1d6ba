"""Figures as JSON that any reader takes: plain values, NaN (no such figure) as null.

`json.dumps` writes a NaN as the bare word `NaN`, which is not JSON; the commands that write
figures (`eval robot|foot|sitl --json`, `eval sitl --scenario S`) all go through here.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from hde_link.io.paths import written


def plain(value: Any) -> Any:
    """Plain JSON values: numpy scalars as Python ones, NaN (no such figure) as null."""
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if hasattr(value, "item"):
        value = value.item()
    return None if isinstance(value, float) and math.isnan(value) else value


def dumps(data: Any) -> str:
    """`data` as indented, strict JSON text (NaN as null)."""
    return json.dumps(plain(data), indent=2, allow_nan=False)


def write_json(path: str | Path, data: Any) -> None:
    """Write `data` as strict JSON to `path`, making its folder."""
    text = dumps(data) + "\n"
    with written(Path(path), encoding="utf-8") as fh:
        fh.write(text)
