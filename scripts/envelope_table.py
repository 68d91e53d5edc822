"""The safe-speed envelope of a sweep as the Markdown table of docs/standard-notes.md ("Beyond the paper: ISO/TS
15066 and the safe-speed envelope", "Other robots: the robot as a sweep axis"): per robot (lightest moving mass
first), body region and mount, the highest safe TCP speed at contact [mm/s] of case A, B and B-physical (from
valid runs only, as envelope.csv gives it: ">= v" where every speed tried was valid and safe, "none" where the
slowest is already invalid or over, the invalid runs counted) beside ISO/TS 15066's PFL speed for the robot and the
mount (envelope.csv's iso_pfl_speed_mm_s: the quasi-static formula with mu = m_R for a clamped part).

    vphri sweep speed-envelope --workers 2 --out DIR && python scripts/envelope_table.py DIR
    vphri sweep robots-envelope --workers 2 --out DIR && python scripts/envelope_table.py DIR
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

CASES = ("A", "B", "B-physical")


def cell(row: dict) -> str:
    """One case's bound in words: the speed, and why it ends where an invalid run caps it."""
    runs, invalid = int(row["runs"]), int(row["invalid_runs"])
    counted = f"{invalid}/{runs} invalid" if invalid else ""
    if not row["safe_tcp_speed_mm_s"]:
        return f"none ({counted})" if counted else "none"
    speed = f"{float(row['safe_tcp_speed_mm_s']):.0f}"
    if row["bound"] == "at least":
        speed = f">= {speed}"
    notes = (["capped by an invalid run"] if row["capped_by"].startswith("invalid") else []) + (
        [counted] if counted else [])
    return f"{speed} ({'; '.join(notes)})" if notes else speed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("directory", help="a sweep directory holding envelope.csv")
    args = ap.parse_args()
    with open(Path(args.directory) / "envelope.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    regions: list[str] = []  # the sweep's own order of its body regions (its axis), as results.csv has the runs
    results = Path(args.directory) / "results.csv"
    if results.exists():
        with open(results, newline="") as f:
            for r in csv.DictReader(f):
                if r.get("wall.body_region") and r["wall.body_region"] not in regions:
                    regions.append(r["wall.body_region"])
    by: dict[tuple, dict] = {}
    order: list[tuple] = []
    for r in rows:
        key = (float(r["robot_moving_mass_kg"]), r["robot"], r["body_region"], r["mount"])
        if key not in by:
            by[key] = {}
            order.append(key)
        by[key][r["case"]] = r
    print("| robot (M) | region (mount) | A [mm/s] | B [mm/s] | B-physical [mm/s] | ISO/TS 15066 PFL [mm/s] |")
    print("|---|---|---|---|---|---|")
    def rank(k: tuple) -> tuple:
        return (k[0], regions.index(k[2]) if k[2] in regions else len(regions), order.index(k))

    for key in sorted(order, key=rank):
        mass, robot, region, mount = key
        cases = by[key]
        any_row = next(iter(cases.values()))
        pfl = f"{float(any_row['iso_pfl_speed_mm_s']):.0f} ({any_row['iso_pfl_contact']})"
        print(f"| {robot} ({mass:.1f} kg) | {region} ({mount}) | "
              + " | ".join(cell(cases[c]) if c in cases else "-" for c in CASES) + f" | {pfl} |")


if __name__ == "__main__":
    main()
