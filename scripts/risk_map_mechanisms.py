"""Which validity mechanism each valid run of a risk map needs: the table of docs/design-notes.md ("Per mechanism,
on the final map").

A run is counted for a mechanism when the rule that mechanism replaced would have refused the run as it ran:

- the recorded stop: the robot's safety system stopped the run and a joint passed its rated speed after the stop
  was issued (without the safety system the rated-speed rule judges the whole run: no verdict);
- a part held at its reach: a transient part was carried past its reach (the end stop held it; the old part-travel
  rule refused any part carried more than 0.25 m);
- OVER beyond the tissue model: the arm went deeper than 2 F_T / k (the old penetration rule refused the run);
- the contact normal: with --before DIR (the same sweep's directory from the code before Eq. 13's force followed
  the contact normal), the runs invalid there and valid here.

The sweep's results.csv keeps none of the summary keys this needs, so every run is simulated again through the
sweep's own code (studies.sweep.execute.work_group: each shared free motion once, its runs from their checkpoints),
on forked local processes, with each run's summary read as it finishes; each row's validity and verdict are checked
against the directory's results.csv. As long as the sweep itself (the built-in risk map: about 20 minutes on a
shared 2-core machine).

    vphri sweep risk-map --workers 2 --out DIR
    python scripts/risk_map_mechanisms.py DIR [--before OLD_DIR] [--workers 2] [--groups N]
"""

from __future__ import annotations

import argparse
import csv
import multiprocessing as mp
from collections import Counter
from pathlib import Path

import vphri_mj.studies.sweep.execute as execute
from vphri_mj.studies.sweep import shared
from vphri_mj.studies.sweep.expand import validate
from vphri_mj.studies.sweep.spec import load_sweep

CASES = ("A", "B", "B-physical")
#: The summary of the run a worker simulated last (a worker runs one run at a time).
LAST: dict = {}
SIMULATE, WORK = execute.simulate, execute.work


def _simulate(cfg, plan=None):
    result = SIMULATE(cfg, plan=plan)
    s = result.summary_record
    LAST["mechanisms"] = {
        "stopped": bool(s.get("safety_stops")),
        "over_rated": (s.get("peak_speed_over_rated") or 0.0) > 1.0,
        "held": any(p.get("held_at_reach_s") is not None for p in s.body_parts),
        "beyond": any(bool(p.get("beyond_tissue_model")) for p in s.body_parts)}
    return result


def _work(item, plan=None):
    LAST.clear()
    row = WORK(item, plan)
    row["mechanisms"] = LAST.get("mechanisms")
    return row


def _init() -> None:
    execute.simulate, execute.work = _simulate, _work  # work_group looks both up in its module


def _unit(items: list) -> list[dict]:
    return [{"run_id": r["run_id"], "case": item[2].case, "status": r["status"], "valid": bool(r["valid"]),
             "verdict": r.get("verdict") or "", "mechanisms": r.get("mechanisms")}
            for item, r in zip(items, execute.work_group(items), strict=True)]


def _table(path: Path) -> dict[str, dict]:
    with open(path, newline="") as f:
        return {r["run_id"]: r for r in csv.DictReader(f)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("directory", help="a risk map's sweep directory (sweep.toml, results.csv)")
    ap.add_argument("--before", help="the same sweep's directory from the code before the contact-normal fix")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--groups", type=int, help="only the first N groups of runs (a shared free motion each): a check")
    args = ap.parse_args()
    directory = Path(args.directory)
    units = shared.groups(validate(load_sweep(directory / "sweep.toml")))[:args.groups]
    with mp.get_context("fork").Pool(args.workers, initializer=_init) as pool:
        rows = [r for unit in pool.imap_unordered(_unit, units) for r in unit]
    table = _table(directory / "results.csv")
    differ = [r["run_id"] for r in rows
              if str(r["valid"]) != table[r["run_id"]]["valid"] or r["verdict"] != table[r["run_id"]]["verdict"]]
    before = _table(Path(args.before) / "results.csv") if args.before else {}
    counts = {c: Counter() for c in CASES}
    for r in rows:
        n = counts[r["case"]]
        if r["status"] != "ok":
            n["refused or failed"] += 1
            continue
        n["valid"] += r["valid"]
        if not r["valid"]:
            continue
        m = r["mechanisms"]
        stop = m["stopped"] and m["over_rated"]
        n["stop"] += stop
        n["held"] += m["held"]
        n["beyond"] += m["beyond"]
        n["none"] += not (stop or m["held"] or m["beyond"])
        n["normal"] += r["run_id"] in before and before[r["run_id"]]["valid"] != "True"
    print(f"{len(rows)} runs, {len(differ)} whose validity or verdict differs from results.csv"
          + (f": {', '.join(sorted(differ)[:10])}" if differ else ""))
    print("| case | valid | the recorded stop | a part held at its reach | OVER beyond the tissue model "
          "| none of these | the contact normal (invalid before) | refused or failed |")
    print("|---|---|---|---|---|---|---|---|")
    for c in CASES:
        n = counts[c]
        normal = n["normal"] if args.before else "-"
        print(f"| {c} | {n['valid']} | {n['stop']} | {n['held']} | {n['beyond']} | {n['none']} | {normal} | "
              f"{n['refused or failed']} |")


if __name__ == "__main__":
    main()
