"""Grid search of the paper method's gain i_c and time constant tau on the Table-3 walks.

`python -m hde_link.sitl.search_paper` prints average heading error and return error for
each pair; docs/methods.md quotes the result. The structure of the method is not changed.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np
from hde_link.sitl.evaluate import score, table3_scenarios, walk_intervals
from hde_link.sitl.scenario import scenario_from_dict
from hde_link.sitl.simulation import simulate

from hde_link.core import run, settings_for

GAINS_DEG_S = (0.0002, 0.0003, 0.0005, 0.0007, 0.001, 0.002, 0.005)
TAUS_S = (2.0, 5.0, 10.0, 20.0, 40.0)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hde_link.sitl.search_paper")
    ap.add_argument("--seed", type=int, default=100, help="seed of the first walk")
    args = ap.parse_args(argv)
    recs = [simulate(scenario_from_dict(d, d["name"])) for d in table3_scenarios(seed0=args.seed)]
    walks = []
    for rec in recs:
        assert rec.virtual is not None
        walks.append((rec, rec.virtual.psi0_rad, walk_intervals(rec)))
    distance_m = np.mean([rec.distance_m for rec, _, _ in walks])
    print(f"{'i_c deg/s':>10} {'tau s':>6} {'heading deg':>12} {'return m':>9} {'return %':>9}")
    for gain in GAINS_DEG_S:
        for tau in TAUS_S:
            s = replace(settings_for("foot", "paper"), ic_deg_per_u=gain, tau_u=tau)
            res = [score(rec, np.array([c.heading_rad for c in run(s, ivs, psi0)]))
                   for rec, psi0, ivs in walks]
            head = np.mean([r["heading_err_deg"] for r in res])
            rpe = np.mean([r["rpe_m"] for r in res])
            print(f"{gain:10.4f} {tau:6.0f} {head:12.2f} {rpe:9.1f} {100 * rpe / distance_m:9.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
