#!/usr/bin/env python3
"""Map growth against the paper's published logs: where the random phase ends, and how many
niches each of the first offspring batches adds, for gaitmap runs beside the paper's maps.

    python3 tools/reference/map_growth.py run --preset paper-20k --seeds 1 2 3 --out runs/growth
    python3 tools/reference/map_growth.py report runs/growth/paper-20k-seed*

`run` builds each map with `gaitmap-master run` until the given number of offspring batches
after the random phase are in its log.dat, then stops it with SIGTERM (it writes the map so far
and a checkpoint, and exits); run again with more batches, it resumes. Each session's wall time
is appended to the run directory's sessions.tsv. `report` reads run directories' log.dat and prints each figure beside the range and
median of the paper's logs of the same size (../shared/paper/map_logs.tsv), with a verdict.
"""

import argparse
import os
import signal
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
PAPER_LOGS = os.path.normpath(os.path.join(ROOT, "..", "shared", "paper", "map_logs.tsv"))
NICHES = {"paper-20k": 20000, "paper-40k": 40000}


def growth(rows, niches, batches):
    """(evaluations at the random phase's end, niches added by each of the next `batches`
    offspring batches) of one log's (n_evals, archive_size) rows, or None if it is too short."""
    limit = 0.01 * niches
    for i, (evals, size) in enumerate(rows):
        if size > limit:
            after = rows[i:i + batches + 1]
            if len(after) < batches + 1:
                return None
            return evals, [b[1] - a[1] for a, b in zip(after, after[1:])]
    return None


def paper_growth(path, niches, batches):
    logs = {}
    with open(path) as f:
        for line in f:
            if line.startswith("#") or line.startswith("size"):
                continue
            size, log, evals, filled = line.split("\t")[:4]
            if int(size) == niches:
                logs.setdefault(log, []).append((int(evals), int(filled)))
    return {log: growth(sorted(rows), niches, batches) for log, rows in logs.items()}


def run_log(directory):
    rows = []
    with open(os.path.join(directory, "log.dat")) as f:
        for line in f:
            fields = line.split()
            if fields:
                rows.append((int(fields[0]), int(fields[1])))
    return rows


def last_evaluations(directory):
    """Evaluations in a run directory's last log line (0 before its first)."""
    if not os.path.exists(os.path.join(directory, "log.dat")):
        return 0
    rows = run_log(directory)
    return rows[-1][0] if rows else 0


def run(args):
    master = args.master
    niches = NICHES[args.preset]
    for seed in args.seeds:
        out = os.path.join(args.out, f"{args.preset}-seed{seed}")
        log = os.path.join(out, "log.dat")
        command = [master, "run", "--preset", args.preset, "--seed", str(seed), "--out", out]
        if os.path.exists(os.path.join(out, "config.toml")):
            if os.path.exists(log) and growth(run_log(out), niches, args.batches):
                print(f"{out}: done already", flush=True)
                continue
            command = [master, "resume", out]
        started = time.time()
        before = last_evaluations(out)
        process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        while process.poll() is None:
            time.sleep(2)
            if os.path.exists(log) and growth(run_log(out), niches, args.batches):
                process.send_signal(signal.SIGTERM)
                process.wait()
        seconds = time.time() - started
        record_session(out, started, seconds, before, last_evaluations(out), command)
        print(f"{out}: {seconds:.0f} s", flush=True)


def record_session(out, started, seconds, before, after, command):
    """Appends one session of a map's building to its sessions.tsv (what it cost, for the
    reproduction's cost table)."""
    path = os.path.join(out, "sessions.tsv")
    new = not os.path.exists(path)
    with open(path, "a") as f:
        if new:
            f.write("# started (UTC)\twall seconds\tevaluations before\tafter\tcommand\n")
        when = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(started))
        f.write(f"{when}\t{seconds:.0f}\t{before}\t{after}\t{' '.join(command)}\n")


def verdict(value, values):
    low, high = min(values), max(values)
    if low <= value <= high:
        return "inside"
    off = value - high if value > high else value - low
    return f"outside by {off:+,}"


def report(args):
    by_size = {}
    for directory in args.runs:
        with open(os.path.join(directory, "config.toml")) as f:
            niches = next(int(line.split("=")[1]) for line in f if line.startswith("niches"))
        by_size.setdefault(niches, []).append(directory)
    for niches, runs in sorted(by_size.items()):
        paper = [g for g in paper_growth(args.paper_logs, niches, args.batches).values() if g]
        print(f"\n{niches} niches: {len(paper)} of the paper's logs, {len(runs)} gaitmap runs")
        measures = [("random phase ends (evaluations)", lambda g: g[0])]
        measures += [(f"niches added by offspring batch {b + 1}", lambda g, b=b: g[1][b])
                     for b in range(args.batches)]
        header = f"| measure | paper median [range] | " + " | ".join(
            os.path.basename(r.rstrip("/")) for r in runs) + " |"
        print(header)
        print("|" + "---|" * (2 + len(runs)))
        inside = [0] * len(runs)
        for name, pick in measures:
            values = [pick(g) for g in paper]
            cells = []
            for i, directory in enumerate(runs):
                g = growth(run_log(directory), niches, args.batches)
                if g is None:
                    cells.append("too short")
                    continue
                v = verdict(pick(g), values)
                inside[i] += v == "inside"
                cells.append(f"{pick(g):,} ({v})")
            print(f"| {name} | {statistics.median(values):,.1f} "
                  f"[{min(values):,}-{max(values):,}] | " + " | ".join(cells) + " |")
        total = len(measures)
        print("runs with every measure inside the paper's range: "
              f"{sum(i == total for i in inside)} of {len(runs)} "
              f"(measures inside, per run: {', '.join(f'{i}/{total}' for i in inside)})")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="build maps until the offspring batches are logged")
    r.add_argument("--preset", choices=sorted(NICHES), required=True)
    r.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    r.add_argument("--batches", type=int, default=5)
    r.add_argument("--out", default=os.path.join(ROOT, "runs", "growth"))
    r.add_argument("--master", default=os.path.join(ROOT, "target", "release", "gaitmap-master"),
                   help="the gaitmap-master binary")
    p = sub.add_parser("report", help="the table of run directories against the paper's logs")
    p.add_argument("runs", nargs="+")
    p.add_argument("--batches", type=int, default=5)
    p.add_argument("--paper-logs", default=PAPER_LOGS)
    args = ap.parse_args()
    run(args) if args.command == "run" else report(args)


if __name__ == "__main__":
    sys.exit(main())
