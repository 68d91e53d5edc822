"""The simulated safe speed per body region against ISO/TS 15066's power-and-force-limiting formula, like
with like: a transient (free) body part against the formula's transient speed, a clamped one against its
quasi-static speed.

For each robot's collision preset (the UR3: paper-B), each region and mount, and each case (A, B,
B-physical), the motion's duration T_f is bisected for the approach speed at which the simulated peak
force equals the region's limit (transient: 2x the quasi-static force; clamped: the quasi-static force).
The tissue is undamped (wall.damping = 0), as the formula's spring is. The approach speed scales as
1 / T_f (the body part stays where the preset puts it, so the arm meets it at the same point of its
motion); the speed reported is the one measured at first contact.

Beside it: the formula's speed v = F / sqrt(k mu) with the standard's m_R = M/2 (M: the arm's moving
mass, payload 0), and the same formula with m_R from the configuration at the contact (the arm's
effective mass along the normal, as the simulation has it; for a clamped part mu = m_R: it cannot
recoil, m_H drops out, while the standard's quasi-static formula keeps its transient mu). The
difference between the two formula columns is the standard's mass model; between the
configuration's formula and the simulation, the controller, the freeze and (B) the virtual joint.

    python scripts/pfl_comparison.py                 # every built-in robot (about 3 minutes on 2 cores)
    python scripts/pfl_comparison.py --robot ur3     # one robot

Prints one Markdown table per robot (docs/paper-notes.md, "The PFL formula, like with like", holds them).
"""

from __future__ import annotations

import argparse
import math
from concurrent.futures import ProcessPoolExecutor

import vphri_mj
from vphri_mj import iso
from vphri_mj.robots import robot
from vphri_mj.scenario_io import load_scenario

PRESETS = {"ur3": "paper-B", "ur3e": "ur3e-B", "ur5e": "ur5e-B", "ur10e": "ur10e-B", "panda": "panda-B"}
REGIONS = ("hand", "lower_arm", "upper_arm", "chest", "thigh")
MOUNTS = ("transient", "clamped")
CASES = ("A", "B", "B-physical")
#: Bisection on log T_f between these [s]; 10 halvings pin T_f (and so the safe speed) to 0.4 %.
T_LOW, T_HIGH, HALVINGS = 0.25, 20.0, 10
#: Each run lasts T_f plus this [s]: a link that lags its motor (case B) still arrives.
SETTLE = 1.0


def peak(base: str, case: str, region: str, mount: str, t_final: float) -> tuple[float, dict]:
    """The simulated peak force [N] and the part's record at duration T_f."""
    cfg = load_scenario(base, {"case": case, "wall.body_region": region, "wall.mount": mount, "wall.damping": 0.0,
                               "trajectory.t_final": t_final, "duration": t_final + SETTLE})
    s = vphri_mj.simulate(cfg).summary()
    return s["peak_contact_force_N"], s["body_parts"][0]


def safe_speed(item: tuple[str, str, str, str]) -> dict:
    """Bisect T_f for peak = limit; the approach speed there [m/s] and the contact's masses."""
    base, case, region, mount = item
    r = iso.region(region)
    limit = r.transient_N if mount == "transient" else r.quasi_static_N
    lo, hi = math.log(T_LOW), math.log(T_HIGH)  # short T_f: fast, over the limit; long: slow, within
    f_fast, fast = peak(base, case, region, mount, T_LOW)
    f_slow, part = peak(base, case, region, mount, T_HIGH)
    if f_slow > limit or part["first_contact_time_s"] is None:
        return {"item": item, "speed": None, "limit": limit, "part": part}
    if f_fast <= limit:  # within the limit at the fastest motion tried: the fastest approach it reached
        return {"item": item, "speed": math.inf, "reached": fast["approach_speed_m_s"], "limit": limit, "part": part}
    for _ in range(HALVINGS):
        mid = 0.5 * (lo + hi)
        f, p = peak(base, case, region, mount, math.exp(mid))
        if f > limit:
            lo = mid
        else:
            hi, part = mid, p
    return {"item": item, "speed": part["approach_speed_m_s"], "limit": limit, "part": part}


def table(name: str, results: dict) -> str:
    arm = robot(name)
    lines = [f"{name} ({PRESETS[name]}; moving mass M = {arm.moving_mass_kg:.2f} kg, standard's m_R = M/2 = "
             f"{arm.moving_mass_kg / 2:.2f} kg). Safe approach speeds [m/s]:", "",
             "| region | mount | limit [N] | formula, m_R = M/2 | m_R at contact [kg] | formula, that m_R | sim A | "
             "sim B | sim B-physical |", "|---|---|---|---|---|---|---|---|---|"]
    for region in REGIONS:
        r = iso.region(region)
        for mount in MOUNTS:
            transient = mount == "transient"
            standard = iso.pfl_speed(region, arm.moving_mass_kg, 0.0, transient=transient)
            a = results[(PRESETS[name], "A", region, mount)]
            m_r = a["part"]["robot_effective_mass_kg"]
            mu = m_r if not transient else 1.0 / (1.0 / m_r + 1.0 / r.mass_kg)
            config = a["limit"] / math.sqrt(r.stiffness_N_per_m * mu)
            sims = []
            for case in CASES:
                v = results[(PRESETS[name], case, region, mount)]["speed"]
                res = results[(PRESETS[name], case, region, mount)]
                if v is None:
                    sims.append("no contact" if res["part"]["first_contact_time_s"] is None else "none")
                elif math.isinf(v):
                    sims.append(f"> {res['reached']:.3f} (fastest reached)" if res["reached"] is not None
                                else "no contact at the fastest")
                else:
                    sims.append(f"{v:.3f}")
            lines.append(f"| {region} | {mount} | {a['limit']:.0f} | {standard:.3f} | {m_r:.2f} | {config:.3f} | "
                         + " | ".join(sims) + " |")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robot", choices=sorted(PRESETS), action="append", help="robot(s); default: all")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    names = args.robot or list(PRESETS)
    items = [(PRESETS[n], case, region, mount) for n in names for region in REGIONS for mount in MOUNTS
             for case in CASES]
    with ProcessPoolExecutor(args.workers) as pool:
        results = {r["item"]: r for r in pool.map(safe_speed, items)}
    for n in names:
        print(table(n, results))
        print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
