"""The README's Python example runs and says what the README says it prints."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_the_python_example_corrects_the_drift_as_the_readme_says() -> None:
    text = README.read_text(encoding="utf-8")
    code = re.search(r"## From Python.*?```python\n(.*?)```", text, re.S)
    assert code is not None
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code.group(1), "README.md", "exec"), {})
    printed = out.getvalue().strip()
    said = re.search(r"prints `(.*?)`", text[code.end():], re.S)
    assert said is not None
    numbers = [float(v) for v in re.findall(r"\d+\.?\d*", printed)]
    expected = [float(v) for v in re.findall(r"\d+\.?\d*", said.group(1))]
    # within a tenth of a degree and a few intervals of the README's (another CPU may
    # round the filter's sums otherwise); the drift is corrected either way
    assert len(numbers) == len(expected) == 5
    assert all(abs(a - b) <= tol for a, b, tol in zip(numbers, expected, (0.15, 0.15, 0, 0, 3),
                                                      strict=True))
    raw, corrected = numbers[:2]
    assert abs(raw - 1080) > 20 and abs(corrected - 1080) < 5


def test_the_readme_lists_every_shipped_scenario_and_no_other() -> None:
    from hde_link.sitl.scenario import scenario_names

    text = README.read_text(encoding="utf-8")
    listed = re.search(r"Scenarios \(`hde-link sitl run --list`.*?\)(.*?)S may also", text, re.S)
    assert listed is not None
    assert sorted(re.findall(r"`([a-z0-9_]+)`", listed.group(1))) == scenario_names()
