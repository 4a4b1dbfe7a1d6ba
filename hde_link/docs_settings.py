"""The README's table of core settings, generated from `hde_link.core.Settings` itself.

`python -m hde_link.docs_settings` prints the table; `--write README.md` replaces the block
between the `<!-- settings:begin -->` and `<!-- settings:end -->` lines; `--check README.md`
exits 1 when that block is not what the code says (the test suite runs the check).
Meaning and unit come from each field's docstring (the string under the field), defaults
from `DEFAULTS` (robot, wheel odometry) and `FOOT_DEFAULTS` (foot IMU).
"""

from __future__ import annotations

import argparse
import ast
import inspect
import math
import re
import sys
from dataclasses import fields
from pathlib import Path

BEGIN, END = "<!-- settings:begin -->", "<!-- settings:end -->"
#: field name endings -> unit, when the docstring does not end with ", UNIT."
SUFFIX_UNITS = (("_deg_per_u", "deg/u"), ("_deg", "deg"), ("_m", "m"), ("_u", "u"),
                ("_s", "s"))


def field_docs(cls: type) -> dict[str, str]:
    """{field: its docstring (whitespace joined)} read from the class source."""
    body = ast.parse(inspect.getsource(cls)).body[0]
    assert isinstance(body, ast.ClassDef)
    docs: dict[str, str] = {}
    for node, nxt in zip(body.body, body.body[1:], strict=False):
        if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)
                and isinstance(nxt.value.value, str)):
            docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs


def unit_of(name: str, doc: str) -> str:
    """The unit a docstring ends with (`..., deg.` or `..., deg (note).`), else the name's."""
    text = re.sub(r"\s+\([^()]*\)$", "", doc.rstrip("."))
    m = re.search(r",\s*([^\s,;()]+(?:\([^()]*\))?)$", text)
    if m:
        return m.group(1)
    return next((unit for end, unit in SUFFIX_UNITS if name.endswith(end)), "-")


def _value(v: object) -> str:
    if isinstance(v, float) and math.isnan(v):
        return "NaN"
    return f'"{v}"' if isinstance(v, str) else f"{v:g}" if isinstance(v, float) else str(v)


def settings_table() -> str:
    """The Markdown table: setting, unit, robot default, foot default, meaning."""
    from hde_link.core import DEFAULTS, FOOT_DEFAULTS, METHODS, Settings

    docs = field_docs(Settings)
    lines = ["| setting | unit | robot default | foot default | meaning |",
             "|---|---|---|---|---|"]
    for f in fields(Settings):
        raw = docs.get(f.name, "(no docstring)")
        unit = unit_of(f.name, raw)  # before METHODS is spelt out: its last one is no unit
        doc = raw.replace("METHODS", ", ".join(METHODS))
        robot, foot = getattr(DEFAULTS, f.name), getattr(FOOT_DEFAULTS, f.name)
        lines.append(f"| `{f.name}` | {unit} | {_value(robot)} | "
                     f"{_value(foot)} | {doc.replace('|', '/')} |")
    return "\n".join(lines)


def replace_block(text: str, table: str) -> str:
    """`text` with the settings block replaced. Raises ValueError when the markers are missing."""
    start, end = text.find(BEGIN), text.find(END)
    if start < 0 or end < start:
        raise ValueError(f"no {BEGIN} ... {END} block")
    return text[: start + len(BEGIN)] + "\n" + table + "\n" + text[end:]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hde_link.docs_settings",
                                 description="Print, write or check the core settings table.")
    group = ap.add_mutually_exclusive_group()
    group.add_argument("--write", type=Path, metavar="README", help="update the block in place")
    group.add_argument("--check", type=Path, metavar="README", help="exit 1 when it is stale")
    args = ap.parse_args(argv)
    table = settings_table()
    path = args.write or args.check
    if path is None:
        print(table)
        return 0
    text = path.read_text(encoding="utf-8")
    new = replace_block(text, table)
    if args.write:
        path.write_text(new, encoding="utf-8")
        return 0
    if new != text:
        print(f"{path}: the settings table is stale; run python -m hde_link.docs_settings "
              f"--write {path}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
