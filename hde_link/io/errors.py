"""Input errors that name the record, and counted skips for lenient reading."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field


class InputError(ValueError):
    """A bad record in an input file: names the file and the 1-based line (0 = whole file)."""

    def __init__(self, path: str, lineno: int, reason: str) -> None:
        where = f"{path}:{lineno}" if lineno else path
        super().__init__(f"{where}: {reason}")
        self.path = path
        self.lineno = lineno
        self.reason = reason


@dataclass
class SkipCounter:
    """Records skipped in lenient mode: a count per reason and the first few lines."""

    by_reason: Counter[str] = field(default_factory=Counter)
    first_lines: list[int] = field(default_factory=list)

    def add(self, err: InputError) -> None:
        """Count `err` under its reason up to the first " (": what was measured goes after it."""
        self.by_reason[err.reason.split(" (")[0]] += 1
        if len(self.first_lines) < 10:
            self.first_lines.append(err.lineno)

    @property
    def total(self) -> int:
        return sum(self.by_reason.values())

    def report(self) -> str:
        """One line a person can read; empty when nothing was skipped."""
        if not self.total:
            return ""
        reasons = "; ".join(f"{n} x {r}" for r, n in self.by_reason.most_common())
        lines = ", ".join(map(str, self.first_lines))
        where = f"at line {lines}" if len(self.first_lines) == 1 else f"first at lines {lines}"
        return f"skipped {self.total} record(s): {reasons} ({where})"
