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
import os
import statistics
import sys

import paper_maps
import progress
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
# The paper presets' niches and evaluations (RunConfig::preset; docs/building-maps.md's table,
# which a test checks against the code).
PRESETS = [("quick", 200, 10_000), ("paper-20k", 20_000, 40_001_430), ("paper-40k", 40_000, 40_001_430)]


def quiet(record):
    load = record.get("load_average")
    return load is not None and load <= record["local_workers"] + 0.5


# Whose offspring set the price: a map whose elites walk, as a 40 M-evaluation map's do for most
# of its budget (a young map's offspring are cheaper: more of them end early).
OFFSPRING_FROM = "100-seed1.progress.jsonl"
# Whose random genomes set their price: the first 100 batches of a paper map.
RANDOM_FROM = "paper-20k-random.progress.jsonl"
# The quick preset, timed whole.
QUICK_FROM = "quick-seed1.progress.jsonl"


def price(recs, offspring):
    """Core-seconds per evaluation over the record pairs of `recs` in the phase asked for (for
    offspring, on a quiet machine), and the evaluations it covers."""
    keep = (lambda a, b: quiet(a) and quiet(b)) if offspring else (lambda a, b: True)
    cpu, evaluations = progress.core_seconds(recs, offspring, keep)
    if evaluations == 0:
        kind = "offspring on a quiet machine" if offspring else "random genomes"
        sys.exit(f"the measurements in {COSTS} hold no stretch of {kind}")
    return cpu / evaluations, int(evaluations)


def whole_run(recs):
    """A run timed whole: its core-seconds, scaled from the span its records cover (the first
    generation's is before the first record) to all its evaluations."""
    first, last = recs[0], recs[-1]
    if first["session_started"] != last["session_started"]:
        sys.exit("the quick preset's run must be one session")
    span = last["evaluations"] - first["evaluations"]
    return (last["process_cpu_seconds"] - first["process_cpu_seconds"]) * last["evaluations"] / span


def paper_random_phase(name, niches):
    """Where the random phase of a paper preset ends: the median of the committed Part A maps."""
    found = []
    for d in sorted(os.listdir(PAPER_MAPS)):
        log = os.path.join(PAPER_MAPS, d, "log.dat")
        if d.startswith(name + "-seed") and os.path.exists(log):
            rows = paper_maps.read_log(log)
            end = paper_maps.random_phase_end(rows, niches)
            if end is not None:
                found.append(rows[end][0])
    if not found:
        sys.exit(f"no committed map in {PAPER_MAPS} says where the random phase of {name} ends")
    return int(statistics.median(found)), len(found)


def hours(seconds):
    if seconds < 3600:
        return f"{seconds / 60:,.0f} min" if seconds >= 60 else f"{seconds:,.0f} s"
    if seconds < 3 * 86400:
        return f"{seconds / 3600:,.1f} h"
    return f"{seconds / 86400:,.0f} days"


def load(name):
    path = os.path.join(COSTS, name)
    if not os.path.exists(path):
        sys.exit(f"{path} is missing: the cost table is computed from it")
    return progress.read_jsonl(path)


def offspring_price():
    """The core-seconds an offspring costs: the figure every page that prices a map quotes."""
    return price(load(OFFSPRING_FROM), offspring=True)[0]


def table():
    offspring, n_offspring = price(load(OFFSPRING_FROM), offspring=True)
    random, n_random = price(load(RANDOM_FROM), offspring=False)
    quick = load(QUICK_FROM)
    quick_random = next(r["evaluations"] for r in quick if not r["random_phase"])
    rows = [
        "| preset | evaluations | of them random | core-hours | on 2 cores | on 24 cores | on 240 workers |",
        "|---|---|---|---|---|---|---|",
    ]
    core_seconds = whole_run(quick)
    rows.append(f"| `quick` | {quick[-1]['evaluations']:,} | {quick_random:,} | "
                f"{core_seconds / 3600:,.2f} (timed whole) | {hours(core_seconds / 2)} | - | - |")
    paper = 0.0
    for name, niches, total in PRESETS[1:]:
        end, maps = paper_random_phase(name, niches)
        core_seconds = end * random + (total - end) * offspring
        paper += 20 * core_seconds
        rows.append(
            f"| `{name}` | {total:,} | {end:,} (median of {maps} maps) | {core_seconds / 3600:,.0f} | "
            f"{hours(core_seconds / 2)} | {hours(core_seconds / 24)} | "
            f"{hours(core_seconds / (240 * BUSY_AT_240))} |")
    rows.append(f"| the paper's 40 maps (20 a size) | {40 * 40_001_430:,} | | {paper / 3600:,.0f} | "
                f"{hours(paper / 2)} | {hours(paper / 24)} | {hours(paper / (240 * BUSY_AT_240))} |")
    return "\n".join(rows + [
        "",
        f"Prices in core-seconds per evaluation, the CPU time of the master and its in-process "
        f"workers between their progress records: **offspring {offspring:.3f}** (`{OFFSPRING_FROM}`, "
        f"{n_offspring:,} evaluations with the machine otherwise idle), random genomes "
        f"{random:.5f} (`{RANDOM_FROM}`, {n_random:,} evaluations), in `reproduction-data/costs/`. "
        f"240 workers are {BUSY_AT_240:.1%} busy at the paper's batch, pipelined (the utilisation "
        f"benchmark); the wall times assume this machine's cores.",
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
