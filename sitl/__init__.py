"""Software-in-the-loop simulator: buildings, movers, sensor errors, ground truth.

Entry points: `run_scenario(path_or_name, out_dir)`, `stream(scenario)`, `simulate(scenario)`;
for the CLI: `hde_link.sitl.run.main_run(argv)` and `hde_link.sitl.evaluate.main_eval(argv)`.
"""

from __future__ import annotations

from typing import Any


def __getattr__(name: str) -> Any:  # lazy: importing the package stays cheap
    if name == "run_scenario":
        from hde_link.sitl.run import run_scenario
        return run_scenario
    if name == "stream":
        from hde_link.sitl.streaming import stream
        return stream
    if name == "simulate":
        from hde_link.sitl.simulation import simulate
        return simulate
    if name in ("load_building", "building_names"):
        from hde_link.sitl import building_load
        return getattr(building_load, name)
    raise AttributeError(f"module 'hde_link.sitl' has no attribute {name!r}")


__all__ = ["building_names", "load_building", "run_scenario", "simulate", "stream"]
