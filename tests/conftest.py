"""Shared test helpers: where the recorded data lives; what a plot was drawn with."""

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


@pytest.fixture
def plotted(monkeypatch: pytest.MonkeyPatch) -> dict[str, object]:
    """PNG file name -> the reference (`hde_link.plot.Reference` or None) each plot written
    while the test runs was drawn with (the plots are still written)."""
    import hde_link.plot

    drawn: dict[str, object] = {}
    real = hde_link.plot.plot_track

    def spy(track: object, out_png: Path, title: str, reference: object = None) -> Path:
        drawn[Path(out_png).name] = reference
        return real(track, out_png, title, reference)  # type: ignore[arg-type]

    monkeypatch.setattr(hde_link.plot, "plot_track", spy)
    return drawn
