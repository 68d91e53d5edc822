"""The simulated impact peak against ISO/TS 15066's two-body closed form F = v_rel sqrt(k mu), per region,
mount and case, at two timesteps: the table of docs/standard-notes.md ("Beyond the paper: body parts").

The paper scenario (paper-A / paper-B) with a hand-sized box (18 x 9 x 4 cm) where the paper's wall
face was, undamped tissue (wall.damping = 0), each region's spring constant and effective mass. For a
transient part also the holding spring's and damper's force at the impact peak (WallConfig.hold_gains),
and the ratio once more with the hold undamped (wall.hold_damping_ratio = 0): what the damper adds.

    python scripts/closed_form_table.py
"""

from __future__ import annotations

import math

import numpy as np

import vphri_mj
from vphri_mj.scenario.toml import load_scenario

#: The paper scenario's first contact on the wall's face, and the outward normal there (paper-B).
POINT = np.array([0.15676, -0.27440, 0.33661])
NORMAL = np.array([-0.86852, -0.49566, 0.0])
HAND = {"wall.size": [0.09, 0.02, 0.045], "wall.euler": [0.0, 0.0, -1.0522],
        "wall.pos": (POINT - 0.02 * NORMAL).round(4).tolist(), "wall.damping": 0.0}
ROWS = [("hand", "transient"), ("lower_arm", "transient"), ("upper_arm", "transient"), ("chest", "transient"),
        ("hand", "clamped"), ("chest", "clamped")]


def hold_at_peak(cfg, r) -> tuple[float, float]:
    """The holding spring's and damper's force [N] on a transient part at its first impact peak, from
    the record: k_h |x - x0| and c_h |x'| (central difference of the part's recorded centre)."""
    k_h, c_h = cfg.wall.hold_gains
    x, f = r["wall_position"], r["wall_force_norm"]
    first = int(np.flatnonzero(f > 0)[0])
    end = first + int(np.flatnonzero(f[first:] <= 0)[0])
    k = first + int(np.argmax(f[first:end]))
    v = (x[k + 1] - x[k - 1]) / (2 * cfg.timestep)
    return k_h * float(np.linalg.norm(x[k] - np.asarray(cfg.wall.pos))), c_h * float(np.linalg.norm(v))


def main() -> int:
    print("| region (mount) | case | sim peak [N] | v_rel sqrt(k mu) [N] | sim / closed form, dt 1 ms | at dt 0.25 ms "
          "| half period pi sqrt(mu/k) [ms] | hold at the peak: spring, damper [N] | sim / closed form without the "
          "hold's damper, dt 1 ms |")
    print("|---|---|---|---|---|---|---|---|---|")
    for region, mount in ROWS:
        for case in ("A", "B"):
            out = []
            for dt, more in ((0.001, {}), (0.00025, {}), (0.001, {"wall.hold_damping_ratio": 0.0})):
                cfg = load_scenario(f"paper-{case}", {**HAND, "wall.body_region": region, "wall.mount": mount,
                                                      "timestep": dt, "duration": 1.4, **more})
                r = vphri_mj.simulate(cfg)
                out.append((cfg, r, r.summary()["body_parts"][0]))
            cfg, r, p = out[0]
            half = 1000 * math.pi * math.sqrt(p["reduced_mass_kg"] / p["stiffness_N_per_m"])
            hold = "{:.2g}, {:.2f}".format(*hold_at_peak(cfg, r)) if mount == "transient" else "-"
            undamped = f"{out[2][2]['impact_peak_force_N'] / out[2][2]['closed_form_peak_N']:.3f}" \
                if mount == "transient" else "-"
            print(f"| {region} ({mount}) | {case} | {p['impact_peak_force_N']:.1f} | {p['closed_form_peak_N']:.1f} | "
                  f"{p['impact_peak_force_N'] / p['closed_form_peak_N']:.3f} | "
                  f"{out[1][2]['impact_peak_force_N'] / out[1][2]['closed_form_peak_N']:.3f} | {half:.1f} | {hold} | "
                  f"{undamped} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
