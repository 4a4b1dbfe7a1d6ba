"""Shared test helpers: where the recorded data lives."""

from __future__ import annotations

from pathlib import Path

import pytest

from hde_link.io.paths import recorded_data_dir

DATA = recorded_data_dir()


@pytest.fixture
def data_dir() -> Path:
    if not DATA.is_dir():
        pytest.skip(f"recorded data not found at {DATA} (HDE_LINK_DATA may name its folder)")
    return DATA
