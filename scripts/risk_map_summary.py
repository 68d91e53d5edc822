"""What a risk map says, in numbers: per base and body region (and mount), how many positions each case
leaves safe at some speed scaling, at the base's own speed, and where the virtual joint (B) allows a higher or a
lower highest safe speed scaling than rigid control (A), and B-physical against A; invalid runs counted apart, with
their reasons (studies.sweep.tables: an invalid run is neither safe nor unsafe, and it caps the highest safe speed
below it). The tallies of docs/standard-notes.md ("Beyond the paper: the risk map").

    python scripts/risk_map_summary.py vphri-out/sweeps/risk-map
"""

from __future__ import annotations

import argparse
import csv
from collections import Counter, defaultdict
from pathlib import Path


def _value(entry: dict) -> float:
    """The highest safe speed scaling of an entry, 0 for "nothing tried is safe"."""
    return float(entry["highest_safe_speed_scale"]) if entry["highest_safe_speed_scale"] else 0.0


def _within(entry: dict) -> bool:
    """The verdict of the run at the base's own speed: within the limits in every contact episode (the verdict's
    words, result.verdict: "within the limits; closest: ..." or "OVER the limits..."). Not the peak against the
    transient limit and the final force against the quasi-static one: an episode longer than 0.5 s is judged
    quasi-static, so a peak within 280 N can be OVER 140 N (studies.sweep.tables.within_limits)."""
    return entry["verdict"].startswith("within the limits")


def _reasons(entries: list[dict]) -> Counter:
    """Invalid runs by rule, from the entries' invalid_reasons ("joint speed 3, diverged 1")."""
    out: Counter = Counter()
    for e in entries:
        for item in filter(None, (e.get("invalid_reasons") or "").split(", ")):
            rule, _, n = item.rpartition(" ")
            out[rule] += int(n)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("directory", help="a risk map's sweep directory (holding risk_map.csv)")
    args = ap.parse_args()
    with open(Path(args.directory) / "risk_map.csv", newline="") as f:
        entries = list(csv.DictReader(f))
    if entries and "valid_runs" not in entries[0]:
        raise SystemExit("risk_map.csv has no valid_runs column: it was written before runs were checked for "
                         "validity; rerun the sweep's report")
    by = defaultdict(dict)  # (base, region (mount)) -> {position: {case: entry}}
    for e in entries:
        pos = (e["along_fraction"], e["across_m"], e["up_m"])
        region = e["body_region"] + (f" ({e['mount']})" if e.get("mount") else "")
        by[(e["base"], region)].setdefault(pos, {})[e["case"]] = e
    print("| base | region | positions (failed in some case) | case | runs | invalid runs | safe at some speed | "
          "safe at own speed | no verdict at own speed | nothing safe (the slowest unsafe) | "
          "capped by an invalid run | "
          "non-monotone | "
          "median highest safe |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for (base, region), positions in sorted(by.items()):
        ran = {p: c for p, c in positions.items() if all(e["status"] == "ok" for e in c.values())}
        for case in ("A", "B", "B-physical"):
            es = [c[case] for c in ran.values() if case in c]
            if not es:
                continue
            runs = sum(int(e["runs"]) for e in es)
            invalid = sum(int(e["invalid_runs"]) for e in es)
            safe = [e for e in es if e["highest_safe_speed_scale"]]
            own = [e for e in es if e["valid"] == "True" and _within(e)]
            no_verdict = sum(e["valid"] != "True" for e in es)
            capped = sum(e["capped_by"].startswith("invalid") for e in es)
            unsafe = sum(not e["highest_safe_speed_scale"] and not e["capped_by"].startswith("invalid") for e in es)
            values = sorted(_value(e) for e in es)
            print(f"| {base} | {region} | {len(positions)} ({len(positions) - len(ran)}) | {case} | {runs} | "
                  f"{invalid} | {len(safe)} | {len(own)} | {no_verdict} | {unsafe} | {capped} | "
                  f"{sum(e['non_monotone'] == 'True' for e in es)} | {values[len(values) // 2]:g} |")
    print()
    reasons = _reasons(entries)
    total = sum(int(e["runs"]) for e in entries)
    print(f"Invalid runs: {sum(int(e['invalid_runs']) for e in entries)} of {total}"
          + (" (" + ", ".join(f"{rule}: {n}" for rule, n in reasons.most_common()) + ")" if reasons else ""))
    print()
    print("| base | region | compared | higher than A | equal | lower than A |")
    print("|---|---|---|---|---|---|")
    for (base, region), positions in sorted(by.items()):
        for case in ("B", "B-physical"):
            pairs = [(_value(c["A"]), _value(c[case])) for c in positions.values()
                     if "A" in c and case in c and c["A"]["status"] == c[case]["status"] == "ok"]
            if pairs:
                print(f"| {base} | {region}: {case} | {len(pairs)} | {sum(b > a for a, b in pairs)} | "
                      f"{sum(b == a for a, b in pairs)} | {sum(b < a for a, b in pairs)} |")


if __name__ == "__main__":
    main()
