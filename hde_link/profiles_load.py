"""Profiles: one TOML file per kind of vehicle or tracker, loaded by name or path.

A profile has top-level `description` and `base` ("robot" or "foot": the core defaults it
starts from, `hde_link.core.settings_for`), and the sections `[core]` (fields of
`hde_link.core.Settings`), `[intervals]` (`IntervalSettings`, wheel odometry) and `[pdr]`
(`hde_link.adapters.foot_pdr.PdrSettings`). Every key is optional: one left out keeps its
dataclass default. Shipped profiles live in `profiles/` (package `hde_link.profiles`).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from hde_link.adapters.foot_pdr import PdrSettings
from hde_link.adapters.wheel_odometry import TravelIntervals
from hde_link.core import Settings, settings_for
from hde_link.core.types import real_number, shown
from hde_link.io.text import read_text
from hde_link.profiles import profile_names, shipped_profile

BASES = ("robot", "foot")
_TOP = {"description": str, "base": str}
_SECTIONS = ("core", "intervals", "pdr")


@dataclass(frozen=True)
class IntervalSettings:
    """How wheel-odometry records are grouped into the core's intervals."""

    interval_m: float = 0.3
    """Travel that closes an interval, m (0 .. 1000; 0 = every record is an interval)."""
    interval_deg: float = 15.0
    """Turn that closes an interval, deg (more than 0, at most 3600: ten turns)."""


@dataclass(frozen=True)
class Profile:
    """A loaded profile: every setting resolved (defaults filled in)."""

    name: str
    source: str
    description: str = ""
    base: str = "robot"
    core: Settings = field(default_factory=lambda: settings_for("robot"))
    intervals: IntervalSettings = field(default_factory=IntervalSettings)
    pdr: PdrSettings = field(default_factory=PdrSettings)

    def with_method(self, method: str | None) -> Profile:
        """The same profile with another core method (None: unchanged).

        Raises:
            ValueError: unknown method.
        """
        return self if method is None else replace(self, core=replace(self.core, method=method))


def load_profile(name_or_path: str | Path) -> Profile:
    """A shipped profile by name (`robot`, `foot`, ...) or a TOML file by path.

    Raises:
        ValueError: unknown name, missing file, invalid TOML, unknown key or a value of the
            wrong type or range; the message names the file and the key.
    """
    text, source, name = _locate(str(name_or_path))
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{source}: not valid TOML ({exc})") from None
    return profile_from_dict(data, source, name)


def _locate(arg: str) -> tuple[str, str, str]:
    path = Path(arg)
    try:
        if path.is_file():
            return read_text(path), str(path), path.name.removesuffix(".toml")
        if arg in profile_names():  # a folder named robot (data/robot) hides nothing
            shipped = shipped_profile(arg)
            return shipped.read_text(encoding="utf-8"), f"profile {arg} ({shipped})", arg
        if path.exists():
            raise ValueError(f"profile file {arg} is not a regular file")
    except OSError as exc:  # a name too long, a file that cannot be read
        raise ValueError(f"profile file {arg}: {exc.strerror or exc}") from None
    if path.suffix == ".toml" or "/" in arg:
        raise ValueError(f"profile file {arg} does not exist")
    raise ValueError(f"unknown profile {arg!r} (shipped: {', '.join(profile_names())}; "
                     "or give the path of a .toml file)")


def profile_from_dict(data: dict[str, Any], source: str = "<dict>",
                      name: str = "") -> Profile:
    """Check and resolve a profile given as a dict (as TOML parses it).

    Raises:
        ValueError: unknown key or section, wrong type or range (naming source and key).
    """
    for key, value in data.items():
        if key in _SECTIONS:
            if not isinstance(value, dict):
                raise ValueError(f"{source}: [{key}] must be a table, got {value!r}")
        elif key in _TOP:
            if not isinstance(value, _TOP[key]):
                raise ValueError(f"{source}: {key} must be a string, got {value!r}")
        else:
            known = ", ".join(sorted([*_TOP, *(f"[{s}]" for s in _SECTIONS)]))
            raise ValueError(f"{source}: unknown key {key!r} (allowed: {known})")
    base = data.get("base", "robot")
    if base not in BASES:
        raise ValueError(f"{source}: base: {base!r} is not one of {', '.join(BASES)}")
    core = _apply(source, "core", settings_for(base), data.get("core", {}))
    intervals = _apply(source, "intervals", IntervalSettings(), data.get("intervals", {}))
    try:  # the grouping's own range checks
        TravelIntervals(intervals.interval_m, intervals.interval_deg)
    except ValueError as exc:
        raise ValueError(f"{source}: [intervals] {exc}") from None
    pdr = _apply(source, "pdr", PdrSettings(), data.get("pdr", {}))
    return Profile(name or Path(source).stem, source, data.get("description", ""), base, core,
                   intervals, pdr)


def _apply(source: str, section: str, obj: Any, values: dict[str, Any]) -> Any:
    """A copy of dataclass `obj` with `values`, every key and type checked."""
    known = {f.name for f in fields(obj)}
    out: dict[str, Any] = {}
    for key, value in values.items():
        where = f"{source}: [{section}] {key}"
        if key not in known:
            raise ValueError(f"{where}: unknown key (allowed: {', '.join(sorted(known))})")
        out[key] = _checked(where, getattr(obj, key), value)
        if section != "core" and out[key] < 0:
            raise ValueError(f"{where}: must be >= 0, got {value!r}")
    try:
        return replace(obj, **out)
    except ValueError as exc:  # the dataclass's own range checks name the field
        raise ValueError(f"{source}: [{section}] {exc}") from None


def _checked(where: str, default: Any, value: Any) -> Any:
    """`value` if it has the type of `default` (an int is accepted for a float)."""
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ValueError(f"{where}: must be a string, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{where}: must be a number, got {value!r}")
    if isinstance(default, int) and not isinstance(default, bool):
        if not isinstance(value, int):
            raise ValueError(f"{where}: must be a whole number, got {value!r}")
        return value
    try:
        number = real_number(where, value)  # an int too large for a float is none
    except ValueError:
        number = math.inf
    if math.isinf(number) or (math.isnan(number) and not math.isnan(default)):
        raise ValueError(f"{where}: must be a finite number, got {shown(value)}")
    return number
