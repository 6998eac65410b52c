#!/usr/bin/env python3
"""What a map costs, from committed measurements, as one table in docs/performance.md.

The measurements (reproduction-data/costs/, each a run's progress.jsonl as the master wrote
it) give two prices in core-seconds per evaluation, from the CPU time the master process used
between two of its records: offspring (records after the random phase, in stretches where the
machine's load did not exceed the run's own threads) and random genomes (records in the
random phase). A preset's cost is its random-phase evaluations at the one price plus the rest
at the other; where the random phase of the paper's presets ends comes from the committed
Part A maps (reproduction-data/paper-maps/), the quick preset's from its committed run.

    python3 tools/reproduction/map_cost.py report     # rewrites the table in docs/performance.md
    python3 tools/reproduction/map_cost.py check      # exits 1 if the table is not what the data gives

Standard library only.
"""

import argparse
import json
import os
import statistics
import sys

from markers import check_between, write_between

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
COSTS = os.path.join(ROOT, "reproduction-data", "costs")
PAPER_MAPS = os.path.join(ROOT, "reproduction-data", "paper-maps")
PAGE = os.path.join(ROOT, "docs", "performance.md")
BEGIN = "<!-- map costs: python3 tools/reproduction/map_cost.py report -->"
END = "<!-- end of map costs -->"

# The share of 240 workers' time spent evaluating at the paper's batch of 2,390, pipelined:
# the cluster part of the utilisation benchmark (docs/performance.md#the-cluster-at-the-papers-scale).
BUSY_AT_240 = 0.932
# The presets' evaluations (RunConfig::preset; docs/building-maps.md's table, which a test checks).
PRESETS = [("quick", 200, 10_000), ("paper-20k", 20_000, 40_001_430), ("paper-40k", 40_000, 40_001_430)]


def records(path):
    """A progress.jsonl's records; a torn last line (a crash's) is left out, as the master does."""
    with open(path, encoding="utf-8") as f:
        text = f.read()
    whole = text[: text.rfind("\n") + 1]
    out = []
    for n, line in enumerate(whole.splitlines(), 1):
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError as e:
            sys.exit(f"line {n} of {path} is not a progress record: {e}")
    return out


def quiet(record):
    load = record.get("load_average")
    return load is not None and load <= record["local_workers"] + 0.5


def price(measurements, offspring):
    """Core-seconds per evaluation over consecutive record pairs of one session, both in the
    phase asked for, with in-process workers only and (for offspring) a quiet machine."""
    cpu = evaluations = 0.0
    for recs in measurements.values():
        for a, b in zip(recs, recs[1:]):
            if a["session_started"] != b["session_started"] or b["workers"] != b["local_workers"]:
                continue
            if (not a["random_phase"]) != offspring or (not b["random_phase"]) != offspring:
                continue
            if offspring and not (quiet(a) and quiet(b)):
                continue
            cpu += b["process_cpu_seconds"] - a["process_cpu_seconds"]
            evaluations += b["evaluations"] - a["evaluations"]
    if evaluations == 0:
        kind = "offspring on a quiet machine" if offspring else "random genomes"
        sys.exit(f"the measurements in {COSTS} hold no stretch of {kind}")
    return cpu / evaluations, int(evaluations)


def random_phase_end(niches, log_lines):
    """The evaluations of the first log line with more than 1 % of the niches filled."""
    for evaluations, filled in log_lines:
        if filled > 0.01 * niches:
            return evaluations
    return None


def random_phases():
    """Where the random phase of each preset ends: the median of the committed maps."""
    ends = {}
    for name, niches, _ in PRESETS:
        found = []
        for d in sorted(os.listdir(PAPER_MAPS)):
            log = os.path.join(PAPER_MAPS, d, "log.dat")
            if d.startswith(name + "-seed") and os.path.exists(log):
                with open(log) as f:
                    lines = [(int(l.split()[0]), int(l.split()[1])) for l in f if l.strip()]
                found.append(random_phase_end(niches, lines))
        quick = os.path.join(COSTS, f"{name}-seed1.progress.jsonl")
        if os.path.exists(quick):
            recs = records(quick)
            found.append(next((r["evaluations"] for r in recs if not r["random_phase"]), None))
        found = [e for e in found if e is not None]
        if not found:
            sys.exit(f"no committed map says where the random phase of {name} ends")
        ends[name] = (int(statistics.median(found)), len(found))
    return ends


def hours(seconds):
    if seconds < 3600:
        return f"{seconds / 60:,.0f} min" if seconds >= 60 else f"{seconds:,.0f} s"
    if seconds < 3 * 86400:
        return f"{seconds / 3600:,.1f} h"
    return f"{seconds / 86400:,.0f} days"


def table():
    files = sorted(f for f in os.listdir(COSTS) if f.endswith(".progress.jsonl"))
    measurements = {f: records(os.path.join(COSTS, f)) for f in files}
    offspring, n_offspring = price(measurements, offspring=True)
    random, n_random = price(measurements, offspring=False)
    ends = random_phases()
    rows = [
        "| preset | evaluations | of them random | core-hours | on 2 cores | on 24 cores | on 240 workers |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, _, total in PRESETS:
        end, maps = ends[name]
        core_seconds = end * random + (total - end) * offspring
        cluster = hours(core_seconds / (240 * BUSY_AT_240)) if total > 1_000_000 else "-"
        rows.append(
            f"| `{name}` | {total:,} | {end:,} (median of {maps} map{'s' if maps > 1 else ''}) | "
            f"{core_seconds / 3600:,.2f} | {hours(core_seconds / 2)} | {hours(core_seconds / 24)} | {cluster} |"
        )
    sources = ", ".join(f"`{f}`" for f in files)
    return "\n".join(rows + [
        "",
        f"Prices (core-seconds per evaluation, CPU time of the master and its in-process workers "
        f"over their progress records): **offspring {offspring:.3f}** ({n_offspring:,} "
        f"evaluations on a quiet machine), random genomes {random:.4f} ({n_random:,} "
        f"evaluations), from {sources} in `reproduction-data/costs/`. 240 workers are "
        f"{BUSY_AT_240:.1%} busy at the paper's batch, pipelined (the utilisation benchmark); "
        f"the wall times assume this machine's cores.",
    ])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("action", choices=["report", "check"])
    args = ap.parse_args()
    text = table()
    if args.action == "report":
        write_between(PAGE, BEGIN, END, text)
        print(text)
    elif not check_between(PAGE, BEGIN, END, text):
        sys.exit(f"{os.path.relpath(PAGE, ROOT)}: the map costs table is not what "
                 "reproduction-data/costs/ gives; run python3 tools/reproduction/map_cost.py report")


if __name__ == "__main__":
    main()
