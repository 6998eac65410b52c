#!/usr/bin/env python3
"""gaitmap beside the paper's own simulator: the 6,086 genomes of
reproduction-data/paper-simulator/outcomes.tsv.gz (how the paper's `hexapod-sim` ended each, see
the README there) walked again by `gaitmap-adapt batch`, outcome by outcome.

    python3 tools/reproduction/paper_simulator.py report [--bin target/release] [--into]
    python3 tools/reproduction/paper_simulator.py check [--bin target/release]
    python3 tools/reproduction/paper_simulator.py sample --out common/tests/data/paper_simulator_sample.tsv

`report` prints the comparison (a confusion table of outcomes per set, the step of the
collisions both simulators see, the speeds and duty factors of the walks both complete, and
every genome whose outcome differs); with --into it writes it into docs/simulation.md and its
summary line into REPRODUCTION.md, each between its marker lines. `check` exits 1 unless both
files hold what a run of today's binary gives (CI). `sample` writes the few hundred genomes
that the test in `sim::outcome_fidelity` walks. Standard library only.
"""

import argparse
import gzip
import json
import os
import statistics
import subprocess
import sys
import tempfile

from markers import check_between, write_between

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
OUTCOMES = os.path.join(ROOT, "reproduction-data", "paper-simulator", "outcomes.tsv.gz")
SIMULATION_PAGE = os.path.join(ROOT, "docs", "simulation.md")
REPORT = os.path.join(ROOT, "REPRODUCTION.md")
BEGIN = "<!-- the paper's simulator beside gaitmap: python3 tools/reproduction/paper_simulator.py report --into -->"
END = "<!-- end of the paper's simulator beside gaitmap -->"
CLASSES = ["infeasible", "collided", "completed"]
SPEED_WITHIN = 0.01
DUTY_WITHIN = 0.05


def read_outcomes(path=OUTCOMES):
    """Each genome with how the paper's simulator ended it: dicts of set, id, outcome, step
    (collided), speed and duty factors (completed), genome."""
    rows = []
    with gzip.open(path, "rt") as f:
        header = None
        for line in f:
            if line.startswith("#"):
                continue
            fields = line.rstrip("\n").split("\t")
            if header is None:
                header = fields
                continue
            row = dict(zip(header, fields))
            rows.append({
                "set": row["set"], "id": int(row["id"]), "outcome": row["outcome"],
                "step": int(row["step"]) if row["step"] else None,
                "speed": float(row["speed_m_per_s"]) if row["speed_m_per_s"] else None,
                "duty": [float(row[f"d{i}"]) for i in range(1, 7)] if row["d1"] else None,
                "genome": [row[f"g{i}"] for i in range(1, 33)],
            })
    return rows


def walk_here(rows, binary):
    """gaitmap's JSON line for each genome, in order (all cores; the results do not depend on it)."""
    with tempfile.TemporaryDirectory() as scratch:
        genomes = os.path.join(scratch, "genomes.csv")
        with open(genomes, "w") as f:
            f.writelines(",".join(r["genome"]) + "\n" for r in rows)
        out = os.path.join(scratch, "outcomes.jsonl")
        subprocess.run([binary, "batch", genomes, "--out", out], check=True)
        with open(out) as f:
            return [json.loads(line) for line in f if line.strip()]


def steps_apart(paper, here):
    """Physics steps between the two simulators' collisions: the paper counts the calls of
    `Simulator.step` completed before the one that raised, gaitmap the step whose contacts ended
    the walk, so the same contact reads one higher there."""
    return abs(paper["step"] - (here["step"] + 1))


def compare(rows, results):
    """The report's Markdown: per set, the confusion table and the agreement figures, then every
    genome whose outcome differs."""
    lines = ["| set | genomes | the paper's outcome | gaitmap: infeasible | collided | completed |",
             "|---|---|---|---|---|---|"]
    agreement = ["| set | same outcome | both collided: same step / within 5 steps | both completed: speed "
                 f"within {SPEED_WITHIN} m/s (median, largest difference) | duty factors all within {DUTY_WITHIN} |",
                 "|---|---|---|---|---|"]
    differ = []
    summary = {}
    for name in ["random", "offspring"]:
        pairs = [(r, h) for r, h in zip(rows, results) if r["set"] == name]
        for paper_class in CLASSES:
            counts = [sum(r["outcome"] == paper_class and h["outcome"] == ours for r, h in pairs)
                      for ours in CLASSES]
            if sum(counts):
                lines.append(f"| {name} | {len(pairs):,} | {paper_class} | "
                             + " | ".join(f"{c:,}" for c in counts) + " |")
        same = sum(r["outcome"] == h["outcome"] for r, h in pairs)
        collided = [steps_apart(r, h) for r, h in pairs if r["outcome"] == h["outcome"] == "collided"]
        walked = [(r, h) for r, h in pairs if r["outcome"] == h["outcome"] == "completed"]
        speeds = [abs(r["speed"] - h["speed_m_per_s"]) for r, h in walked]
        duty = [max(abs(a - b) for a, b in zip(r["duty"], h["descriptor"])) for r, h in walked]
        agreement.append(
            f"| {name} | {same:,} of {len(pairs):,} | {sum(d == 0 for d in collided):,} / "
            f"{sum(d <= 5 for d in collided):,} of {len(collided):,} | "
            f"{sum(s <= SPEED_WITHIN for s in speeds)} of {len(speeds)} ({statistics.median(speeds):.4f}, "
            f"{max(speeds):.4f}) | {sum(d <= DUTY_WITHIN for d in duty)} of {len(duty)} |")
        summary[name] = (same, len(pairs), sum(r["outcome"] == "completed" for r, _ in pairs),
                         sum(h["outcome"] == "completed" for _, h in pairs))
        for r, h in pairs:
            if r["outcome"] != h["outcome"]:
                there = r["outcome"] + (f" after {r['step']} step{'' if r['step'] == 1 else 's'}"
                                        if r["step"] is not None else "")
                here = h["outcome"] + (f" at step {h['step']} ({' and '.join(h['parts'])})"
                                       if h["outcome"] == "collided" else "")
                differ.append(f"* {name} {r['id']}: the paper's simulator: {there}; gaitmap: {here}")
    text = "\n".join(lines) + "\n\n" + "\n".join(agreement) + "\n\nThe genomes whose outcome differs:\n\n" \
        + ("\n".join(differ) if differ else "none")
    random, offspring = summary["random"], summary["offspring"]
    line = (f"The paper's own simulator on the same genomes ([the comparison](docs/simulation.md#"
            f"the-papers-own-simulator-beside-gaitmap)): {random[0]:,} of {random[1]:,} feasible uniform random "
            f"genomes and {offspring[0]:,} of {offspring[1]:,} bred offspring end the same way; of the random "
            f"ones, {random[2]} walk the full 5 s there and {random[3]} here.")
    return text, line


def report_texts(args):
    rows = read_outcomes()
    return compare(rows, walk_here(rows, os.path.join(args.bin, "gaitmap-adapt")))


def report(args):
    text, line = report_texts(args)
    if args.into:
        write_between(SIMULATION_PAGE, BEGIN, END, text)
        write_between(REPORT, BEGIN, END, line)
        print(f"{SIMULATION_PAGE}, {REPORT}: rewritten", file=sys.stderr)
    else:
        print(text + "\n\n" + line)


def check(args):
    text, line = report_texts(args)
    stale = [path for path, block in [(SIMULATION_PAGE, text), (REPORT, line)]
             if not check_between(path, BEGIN, END, block)]
    if stale:
        sys.exit(f"{', '.join(stale)}: the comparison with the paper's simulator is not what today's "
                 "binary gives; run tools/reproduction/paper_simulator.py report --into")


def sample(args):
    """All random genomes that walk in the paper's simulator, as many that collide, and the
    first offspring, in the format of common/tests/data/offspring_reference.tsv."""
    rows = read_outcomes()
    walkers = [r for r in rows if r["set"] == "random" and r["outcome"] == "completed"]
    colliders = [r for r in rows if r["set"] == "random" and r["outcome"] == "collided"][:len(walkers)]
    offspring = [r for r in rows if r["set"] == "offspring"][:args.offspring]
    tmp = args.out + ".tmp"
    with open(tmp, "w") as f:
        f.write("# Outcomes of the paper's own simulator (chrismailer/hexapod-sim at a9f4afa with the paper's\n"
                "# generate_map.evaluate_gait) on genomes of reproduction-data/paper-simulator/outcomes.tsv.gz,\n"
                f"# for the test sim::outcome_fidelity: its {len(walkers)} random walkers, the first "
                f"{len(colliders)} random\n# genomes that collide and the first {len(offspring)} offspring, written by\n"
                "# `python3 tools/reproduction/paper_simulator.py sample`. Columns: outcome, step (collided: the\n"
                "# paper's count minus one, gaitmap's count of the same contact), speed m/s, duty factors, genome.\n")
        for r in walkers + colliders + offspring:
            duty = ",".join(f"{d}" for d in r["duty"]) if r["duty"] else ""
            speed = f"{r['speed']}" if r["speed"] is not None else "0"
            step = "" if r["step"] is None else str(r["step"] - 1)
            f.write(f"{r['outcome']}\t{step}\t{speed}\t{duty}\t{','.join(r['genome'])}\n")
    os.replace(tmp, args.out)
    print(f"{args.out}: {len(walkers) + len(colliders) + len(offspring)} genomes")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("report", help="the comparison, printed or written into the two pages")
    r.add_argument("--bin", default=os.path.join(ROOT, "target", "release"))
    r.add_argument("--into", action="store_true", help="write it into docs/simulation.md and REPRODUCTION.md")
    k = sub.add_parser("check", help="fail unless the pages hold what today's binary gives")
    k.add_argument("--bin", default=os.path.join(ROOT, "target", "release"))
    s = sub.add_parser("sample", help="write the test's genomes")
    s.add_argument("--out", default=os.path.join(ROOT, "common", "tests", "data", "paper_simulator_sample.tsv"))
    s.add_argument("--offspring", type=int, default=150)
    args = ap.parse_args()
    {"report": report, "check": check, "sample": sample}[args.command](args)


if __name__ == "__main__":
    main()
