"""Vehicle and tracker profiles (TOML), shipped as package data."""

from __future__ import annotations

from importlib import resources
from importlib.resources.abc import Traversable


def profile_names() -> list[str]:
    """Names of the shipped profiles (without importing the core: `--help` lists them)."""
    return sorted(p.name.removesuffix(".toml") for p in resources.files(__name__).iterdir()
                  if p.name.endswith(".toml"))


def shipped_profile(name: str) -> Traversable:
    """The file of the shipped profile `name` (one of `profile_names()`)."""
    return resources.files(__name__) / f"{name}.toml"
