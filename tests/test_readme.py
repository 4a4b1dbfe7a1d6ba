"""The README's Python example runs and says what the README says it prints."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def _examples() -> list[tuple[list[float], list[float]]]:
    """(numbers printed, numbers the README says it prints) of each Python example of its
    From Python section."""
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## From Python"):text.index("## Layout")]
    found = []
    for code in re.finditer(r"```python\n(.*?)```", section, re.S):
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile(code.group(1), "README.md", "exec"), {})
        said = re.search(r"prints `(.*?)`", section[code.end():], re.S)
        assert said is not None
        found.append(([float(v) for v in re.findall(r"\d+\.?\d*", out.getvalue())],
                      [float(v) for v in re.findall(r"\d+\.?\d*", said.group(1))]))
    return found


def test_the_python_examples_correct_the_drift_as_the_readme_says() -> None:
    (numbers, expected), (foot, foot_expected) = _examples()
    # within a tenth of a degree and a few intervals of the README's (another CPU may
    # round the filter's sums otherwise); the drift is corrected either way
    assert len(numbers) == len(expected) == 5
    assert all(abs(a - b) <= tol for a, b, tol in zip(numbers, expected, (0.15, 0.15, 0, 0, 3),
                                                      strict=True))
    raw, corrected = numbers[:2]
    assert abs(raw - 1080) > 20 and abs(corrected - 1080) < 5
    # the foot: footfalls, then the return error raw and corrected, m
    assert len(foot) == len(foot_expected) == 3
    assert all(abs(a - b) <= tol for a, b, tol in zip(foot, foot_expected, (2, 0.05, 0.05),
                                                      strict=True))
    # 1.21 against 3.96 m (0.77 before another building's turn was a state of the filter,
    # 0.90 with the 2 % scale prior before 2026-12-22, 1.45 with the
    # foot settings before the twenty-seventh session)
    assert foot[2] < foot[1] / 2


def test_the_readme_lists_every_shipped_scenario_and_no_other() -> None:
    from hde_link.sitl.scenario import scenario_names

    text = README.read_text(encoding="utf-8")
    listed = re.search(r"Scenarios \(`hde-link sitl run --list`.*?\)(.*?)S may also", text, re.S)
    assert listed is not None
    assert sorted(re.findall(r"`([a-z0-9_]+)`", listed.group(1))) == scenario_names()
