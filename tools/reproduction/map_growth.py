#!/usr/bin/env python3
"""Builds maps of the paper's sizes for Part A of REPRODUCTION.md, each to a number of offspring
batches after its random phase (0: through the random phase only, a few minutes a map).

    python3 tools/reproduction/map_growth.py run --preset paper-20k --seeds 1 2 3 --batches 10 --out runs/growth
    python3 tools/reproduction/paper_maps.py collect runs/growth/paper-20k-seed* --commit C

`run` builds each map with `gaitmap-master run` until the given number of offspring batches
after the random phase are in its log.dat, then stops it with SIGTERM (it writes the map so far
and a checkpoint, and exits); run again with more batches, it resumes. Each session's wall time
is appended to the run directory's sessions.tsv (what paper_maps.py prices offspring from).
"""

import argparse
import os
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
NICHES = {"paper-20k": 20000, "paper-40k": 40000}


def built_to(rows, niches, batches):
    """Whether a log's (n_evals, archive_size) rows reach `batches` offspring batches after the
    random phase (the first row with more than 1 % of the niches filled)."""
    end = next((i for i, (_, size) in enumerate(rows) if size > 0.01 * niches), None)
    return end is not None and end + batches < len(rows)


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
            if os.path.exists(log) and built_to(run_log(out), niches, args.batches):
                print(f"{out}: done already", flush=True)
                continue
            command = [master, "resume", out]
        started = time.time()
        before = last_evaluations(out)
        process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        while process.poll() is None:
            time.sleep(2)
            if os.path.exists(log) and built_to(run_log(out), niches, args.batches):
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
    args = ap.parse_args()
    run(args)


if __name__ == "__main__":
    sys.exit(main())
