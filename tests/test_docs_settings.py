"""The README's settings table is generated from the code and must match it."""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path

from hde_link.core import Settings
from hde_link.docs_settings import main, settings_table, unit_of

README = Path(__file__).resolve().parents[1] / "README.md"


def test_every_setting_has_a_row_with_its_doc() -> None:
    table = settings_table()
    for f in fields(Settings):
        row = next(r for r in table.splitlines() if r.startswith(f"| `{f.name}` |"))
        assert "(no docstring)" not in row, f.name


def test_units_come_from_the_doc_or_the_name() -> None:
    assert unit_of("window_m", "Travel judged, m.") == "m"
    assert unit_of("x_deg", "A turn, deg (widened by drift).") == "deg"
    assert unit_of("walk", "Random walk, deg/sqrt(u).") == "deg/sqrt(u)"
    assert unit_of("offset_deg", "Direction, deg; NaN = find it.") == "deg"
    assert unit_of("method", "Correction method, one of these.") == "-"


def test_the_method_row_has_no_unit() -> None:
    row = next(r for r in settings_table().splitlines() if r.startswith("| `method` |"))
    assert row.startswith("| `method` | - |"), row  # it read "pf", the last method


def test_readme_table_is_current() -> None:
    assert main(["--check", str(README)]) == 0, (
        "README settings table is stale: python -m hde_link.docs_settings --write README.md")
