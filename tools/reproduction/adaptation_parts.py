#!/usr/bin/env python3
"""Parts B and C of REPRODUCTION.md: maps of two sizes adapted under the 21 damage combinations,
Part B at a scale that decides the adaptation claims, Part C in the paper's regime (its
evaluations a niche). Their maps take longer than a session, so every finished map and every
adaptation record is committed as it comes, and any later session (or reader) rebuilds the
experiment directory from them.

    python3 tools/reproduction/adaptation_parts.py collect PART EXP --commit C [--into DIR]
    python3 tools/reproduction/adaptation_parts.py restore PART EXP [--from DIR] [--bin DIR]
    python3 tools/reproduction/adaptation_parts.py report PART [EXP] [--from DIR] [--bin DIR]
        [--figures OUT] [--into REPRODUCTION.md]
    python3 tools/reproduction/adaptation_parts.py check PART REPRODUCTION.md [EXP] [--from DIR]
        [--bin DIR]

PART is B or C. `collect` copies from the experiment directory EXP (what `gaitmap-experiments
maps` and `adapt` leave) every finished map (one with summary.json): config.toml, summary.json,
and gzipped its log.dat, its final archive and its progress.jsonl (what each generation cost),
with map.json (the commit whose binaries built it); and the adaptation records of each M-BOA
preset.
Checkpoints and centroids are not copied: the config regenerates the centroids. `restore` writes
that data back as an experiment directory (the archives unzipped, the centroids recomputed with
`gaitmap-master cvt`), so `gaitmap-experiments adapt`, `stats` and `figures` and `report.py` run
on it as on the original. Default DIR: the part's folder in reproduction-data/ (adaptation/ for
Part B, part-c/ for Part C). `report` restores into EXP (default target/part-b or
target/part-c; maps already there are kept), runs `gaitmap-experiments quality` and `stats` on
it and prints the part's tables (report.py's, with the cost from the committed sessions), and
with --figures copies the PNGs of `gaitmap-experiments figures` to OUT, and with --into writes
the tables into that file between the part's two marker lines instead of printing them (Part C's
add where its maps still building stand, and every map's first 10,000 evaluations from the logs
of its finished maps and of those in reproduction-data/in-progress/); `check`
fails unless the block between those markers in the given file is exactly that report.
Standard library only.
"""

import argparse
import gzip
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import paper_maps
import progress
import report as tables
from markers import check_between, write_between

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))


class Part:
    """Where a part's data, experiment directory and tables live, what its cost table says of
    the builds it prices, and the command that builds more of its maps on a cluster."""

    def __init__(self, name, data, exp, sizes, cost_note, cluster, in_progress=False,
                 starts_at=None):
        self.name = name
        # The evaluations at which its maps' starts are compared (None: they are not), finished
        # or still building.
        self.starts_at = starts_at
        # Its two map sizes, smaller first (a size may have no finished map yet).
        self.sizes = sizes
        # Whether its unfinished maps are carried in reproduction-data/in-progress/.
        self.in_progress = in_progress
        self.data = os.path.join(ROOT, "reproduction-data", data)
        self.exp = os.path.join(ROOT, "target", exp)
        self.cost_note = cost_note
        # A format string of sizes, maps and budget (None: the part's own text says it).
        self.cluster = cluster
        command = f"python3 tools/reproduction/adaptation_parts.py report {name} --into REPRODUCTION.md"
        self.begin = f"<!-- Part {name}'s tables: {command} -->"
        self.end = f"<!-- end of Part {name}'s tables -->"


TODAY = ("what a map costs with today's build, the paper's 40 among them, is "
         "[the cost table](docs/performance.md#what-a-map-costs).")
PARTS = {
    "B": Part("B", "adaptation", "part-b", (500, 1000),
              "These are the wall times of builds before the same-bits rapier patch, on cores "
              f"shared with other work; {TODAY}", None),
    "C": Part("C", "part-c", "part-c", (100, 200),
              "These are the CPU times of the builds named: the master with its in-process "
              "workers, between the records of each map's progress.jsonl, over the offspring "
              f"(the seconds column: that CPU time over the cores its map.json names); {TODAY}",
              "gaitmap-experiments maps runs/part-c --sizes {sizes} --repeats {maps} --launcher slurm "
              "--job-flag=--ntasks=N -- --budget {budget} --batch-size 12 --scheduling pipelined "
              "--dump-period 20000 --no-http", in_progress=True, starts_at=10_000),
}
IN_PROGRESS = os.path.join(ROOT, "reproduction-data", "in-progress")
MAP_FILES = ["config.toml", "summary.json"]
# Kept gzipped (NAME.gz) in the part's folder; progress.jsonl only for maps built since it
# existed.
LOG, PROGRESS = "log.dat", "progress.jsonl"
RECORDS = ["adaptation/records.jsonl", "adaptation-cully2015/records.jsonl"]


def config_values(path):
    """The `key = value` lines of a config.toml (sections flattened; values as text)."""
    with open(path) as f:
        return dict(line.strip().split(" = ", 1) for line in f if " = " in line)


def gzip_file(src, dst):
    """Gzips without a timestamp, so collecting a map again leaves its committed file alone."""
    with open(src, "rb") as i, open(dst, "wb") as raw, \
            gzip.GzipFile(filename="", fileobj=raw, mode="wb", mtime=0) as o:
        shutil.copyfileobj(i, o)


def gunzip_file(src, dst):
    with gzip.open(src, "rb") as i, open(dst, "wb") as o:
        shutil.copyfileobj(i, o)


def copy_records(src_root, dst_root):
    """Copies each M-BOA preset's adaptation records that `src_root` holds to `dst_root`."""
    for records in RECORDS:
        src = os.path.join(src_root, records)
        if os.path.exists(src):
            dst = os.path.join(dst_root, records)
            os.makedirs(os.path.dirname(dst), exist_ok=True)
            shutil.copyfile(src, dst)
            with open(src) as f:
                print(f"{records}: {sum(1 for _ in f)} cases", file=sys.stderr)


def collect(args):
    maps = os.path.join(args.exp, "maps")
    collected = 0
    for name in sorted(os.listdir(maps)):
        run = os.path.join(maps, name)
        summary_path = os.path.join(run, "summary.json")
        if not os.path.exists(summary_path):
            print(f"{name}: not finished, left out")
            continue
        out = os.path.join(args.into, "maps", name)
        os.makedirs(out, exist_ok=True)
        for file in MAP_FILES:
            shutil.copyfile(os.path.join(run, file), os.path.join(out, file))
        gzip_file(os.path.join(run, LOG), os.path.join(out, LOG + ".gz"))
        with open(summary_path) as f:
            summary = json.load(f)
        archive = summary["final_archive"]
        for old in os.listdir(out):
            if old.startswith("archive_") and old != archive + ".gz":
                os.remove(os.path.join(out, old))
        gzip_file(os.path.join(run, archive), os.path.join(out, archive + ".gz"))
        meta_path = os.path.join(out, "map.json")
        # A map collected before keeps the commit that built it.
        commit = args.commit
        if os.path.exists(meta_path):
            with open(meta_path) as f:
                commit = json.load(f)["commit"]
        meta = {"commit": commit, "archive": archive + ".gz", "cores": args.cores}
        if os.path.exists(os.path.join(run, PROGRESS)):
            gzip_file(os.path.join(run, PROGRESS), os.path.join(out, PROGRESS + ".gz"))
        elif os.path.exists(meta_path):
            # A map built before progress.jsonl existed keeps the sessions an earlier collect
            # recorded for it.
            with open(meta_path) as f:
                meta["sessions"] = json.load(f).get("sessions", [])
        with open(meta_path, "w") as f:
            json.dump(meta, f, indent=1)
            f.write("\n")
        collected += 1
        print(f"{name}: {archive}, {summary['elites']} elites, {summary['wall_seconds_this_session']:.0f} s")
    copy_records(args.exp, args.into)
    print(f"{collected} finished maps in {args.into}")


def require_binaries(bin):
    """Stops with one line naming the missing binary, before any restore has begun: a fresh
    checkout has no target/release yet."""
    for name in ("gaitmap-master", "gaitmap-experiments"):
        path = os.path.join(bin, name)
        if not os.access(path, os.X_OK):
            sys.exit(f"{path} not found: build it first (cargo build --release) "
                     f"or name its folder with --bin")


def restore_map(src, dst, bin):
    """Writes the collected map `src` back as the run directory `dst`: its files unzipped and
    its centroids recomputed by `bin`/gaitmap-master; returns the archive's and the centroids'
    paths."""
    os.makedirs(dst, exist_ok=True)
    for file in MAP_FILES:
        shutil.copyfile(os.path.join(src, file), os.path.join(dst, file))
    for file in (LOG, PROGRESS):
        if os.path.exists(os.path.join(src, file + ".gz")):
            gunzip_file(os.path.join(src, file + ".gz"), os.path.join(dst, file))
    with open(os.path.join(src, "map.json")) as f:
        packed = json.load(f)["archive"]
    archive = os.path.join(dst, packed[:-len(".gz")])
    gunzip_file(os.path.join(src, packed), archive)
    config = config_values(os.path.join(src, "config.toml"))
    niches, samples, seed = config["niches"], config["cvt_samples"], config["cvt_seed"]
    centroids = os.path.join(dst, f"centroids_{niches}_6.dat")
    subprocess.run([os.path.join(bin, "gaitmap-master"), "cvt", "--niches", niches,
                    "--samples", samples, "--seed", seed, "--out", centroids], check=True,
                   stdout=sys.stderr)
    return archive, centroids


def restore(args):
    maps = os.path.join(args.source, "maps")
    if not os.path.isdir(maps):
        sys.exit(f"{args.source} holds no collected maps")
    for name in sorted(os.listdir(maps)):
        src, dst = os.path.join(maps, name), os.path.join(args.exp, "maps", name)
        if os.path.exists(os.path.join(dst, "summary.json")):
            print(f"{name}: already in {args.exp}", file=sys.stderr)
            continue
        restore_map(src, dst, args.bin)
        print(f"{name}: restored", file=sys.stderr)
    copy_records(args.source, args.exp)


def map_cost(directory):
    """(sessions, evaluations timed, seconds, core-seconds) of one collected map: from its
    progress.jsonl (the offspring in sessions with in-process workers), or for a map built before
    that file existed, from the sessions its map.json records."""
    with open(os.path.join(directory, "map.json")) as f:
        meta = json.load(f)
    path = os.path.join(directory, PROGRESS + ".gz")
    if os.path.exists(path):
        records = progress.read_jsonl(path)
        cpu, timed = progress.core_seconds(records, offspring=True)
        started = {r["session_started"] for r in records}
        return meta["commit"], len(started), timed, cpu / meta["cores"], cpu
    timed = sum(s["evaluations"][1] - s["evaluations"][0] for s in meta["sessions"])
    seconds = sum(s["seconds"] for s in meta["sessions"])
    return meta["commit"], len(meta["sessions"]), timed, seconds, seconds * meta["cores"]


def cost_table(part, source):
    """Per map: the commit that built it, its sessions, and the core-seconds per evaluation
    they cost; then where today's price is."""
    out = ["| map | built by | sessions | evaluations timed | seconds | core-s per evaluation |",
           "|---|---|---|---|---|---|"]
    core_seconds = evaluations = 0.0
    maps = os.path.join(source, "maps")
    for name in sorted(os.listdir(maps), key=lambda n: (int(n.split("-")[0]), n)):
        commit, sessions, timed, seconds, cpu = map_cost(os.path.join(maps, name))
        if not timed:
            continue
        core_seconds += cpu
        evaluations += timed
        out.append(f"| {name} | {commit} | {sessions} | {timed:,.0f} | "
                   f"{seconds:,.0f} | {cpu / timed:.3f} |")
    per = core_seconds / evaluations
    out.append(f"| all | | | {evaluations:,.0f} | | {per:.3f} |")
    out += ["", part.cost_note, ""]
    return out


def saved_evaluations(store, name):
    """The evaluations a map carried in `store` (reproduction-data/in-progress/) has, from its
    saved log, or 0 if it is not there."""
    log = os.path.join(store, name, "log.dat.gz")
    return paper_maps.read_log(log)[-1][0] if os.path.exists(log) else 0


def deciding_cost(part, source, most, fewest, store=None):
    """What building maps up to `most` a size would cost at today's offspring price (the cost
    table's): the maps seeded 1 to `most` not yet finished, less what those begun and carried in
    `store` already have; the same for `fewest` (the count if the spread between maps is at the
    low end of its interval); and the cluster command that builds `most` where the part has one."""
    from map_cost import offspring_price
    per = offspring_price()
    maps = os.path.join(source, "maps")
    finished = set(os.listdir(maps))
    budgets = {config_values(os.path.join(maps, n, "config.toml"))["budget"] for n in finished}
    if len(budgets) != 1:
        sys.exit(f"error: the maps in {maps} have budgets {sorted(budgets)}: one was expected")
    budget = int(budgets.pop())

    def still_to_build(count):
        """The maps seeded 1 to `count` a size not finished, those of them begun, and the
        evaluations they lack."""
        wanted = [f"{size}-seed{seed}" for size in part.sizes for seed in range(1, count + 1)]
        more = [name for name in wanted if name not in finished]
        done = [saved_evaluations(store, name) if store else 0 for name in more]
        return len(more), sum(n > 0 for n in done), sum(budget - min(n, budget) for n in done)

    more, begun, left = still_to_build(most)
    hours = left * per / 3600
    carried = f", {begun} of them begun (carried in `reproduction-data/in-progress/`)" if begun else ""
    out = [f"Finding the paper's difference in every measure above needs {most:,} maps a size: "
           f"{more:,} more maps of {budget:,} evaluations{carried}, {left:,} evaluations "
           f"left, {hours:,.0f} core-hours at {per:.3f} core-seconds per evaluation, the cost "
           f"table's offspring price ({hours / 2 / 24:.1f} days on 2 cores)."]
    if fewest < most:
        low_more, _, low_left = still_to_build(fewest)
        low_hours = low_left * per / 3600
        out[0] += (f" If the spread between maps is at the low end of its 95 % interval, "
                   f"{fewest:,} maps a size: {low_more:,} more, {low_left:,} evaluations left, "
                   f"{low_hours:,.0f} core-hours.")
    out.append("")
    if part.cluster:
        command = part.cluster.format(sizes=",".join(map(str, part.sizes)), maps=most,
                                      budget=budget)
        resumed = (" and begun ones go on from their checkpoints once `python3 "
                   "tools/reproduction/in_progress.py restore-all runs/part-c/maps` has put them "
                   "back") if begun else ""
        out += [f"On a cluster (the maps seeded 1 to that count; finished ones are kept{resumed}):", "",
                "```sh", command, "```", ""]
    return out


def in_progress_lines(store, finished):
    """Where each map carried in `store` (reproduction-data/in-progress/) stands, unless it is
    among the `finished` ones: its evaluations of its budget, its filled niches and its best
    gait, from its saved log.dat."""
    names = sorted(os.listdir(store)) if os.path.isdir(store) else []
    out = []
    for name in names:
        if name in finished:
            continue
        saved = os.path.join(store, name)
        config = config_values(os.path.join(saved, "config.toml"))
        last = paper_maps.read_log(os.path.join(saved, "log.dat.gz"))[-1]
        evaluations, filled, best = last[0], last[1], last[2]
        out.append(f"| {name} | {evaluations:,} of {int(config['budget']):,} | "
                   f"{filled} of {int(config['niches']):,} | {best:.3f} |")
    if not out:
        return []
    return ["Maps still building (carried in `reproduction-data/in-progress/`):", "",
            "| map | evaluations | niches filled | best gait (m/s) |", "|---|---|---|---|",
            *out, ""]


def map_logs(folders):
    """{map name: its log rows} of every map in the given folders (collected or in progress),
    the first folder holding a map giving its log."""
    logs = {}
    for folder in folders:
        for name in sorted(os.listdir(folder)) if os.path.isdir(folder) else []:
            path = os.path.join(folder, name, "log.dat.gz")
            if name not in logs and os.path.exists(path):
                logs[name] = paper_maps.read_log(path)
    return logs


def starts_lines(logs, at):
    """Each map's first `at` evaluations, for the maps whose log reaches them: where its random
    phase ended, the elites it left (the founders every offspring descends from) and the best of
    them, and the niches filled and best gait at `at`; then the mean and spread a size."""
    out = ["| map | the random phase ends (evaluations) | founders | best founder (m/s) | "
           f"niches filled at {at:,} | best gait at {at:,} (m/s) |", "|---|---|---|---|---|---|"]
    filled = {}
    for name in sorted(logs, key=lambda n: (int(n.split("-")[0]), int(n.split("seed")[1]))):
        rows, niches = logs[name], int(name.split("-")[0])
        end = paper_maps.random_phase_end(rows, niches)
        if end is None or rows[-1][0] < at:
            continue
        then = [r for r in rows if r[0] <= at][-1]
        filled.setdefault(niches, []).append(then[1])
        out.append(f"| {name} | {rows[end][0]:,} | {rows[end][1]} | {rows[end][2]:.3f} | "
                   f"{then[1]} | {then[2]:.3f} |")
    if not filled:
        return []
    spreads = "; ".join(f"{niches} niches {tables.mean(v):.0f} (sd {tables.fmt(tables.sd(v), 0)}, "
                        f"{len(v)} map{'' if len(v) == 1 else 's'})" for niches, v in sorted(filled.items()))
    return out + ["", f"Niches filled at {at:,} evaluations, mean over the maps of a size: "
                  f"{spreads}.", ""]


def report_text(args):
    """A part's tables as the committed data regenerates them (restored into args.exp, with
    quality and statistics recomputed by the binaries in args.bin)."""
    collected = os.path.join(args.source, "maps")
    finished = set(os.listdir(collected)) if os.path.isdir(collected) else set()
    building = in_progress_lines(IN_PROGRESS, finished) if args.part.in_progress else []
    if args.part.starts_at:
        logs = map_logs([collected, IN_PROGRESS])
        starts = starts_lines(logs, args.part.starts_at)
        if starts:
            building += [f"### The first {args.part.starts_at:,} evaluations of every map\n", *starts]
    if not finished:
        return "\n".join([f"No map of Part {args.part.name} is finished yet.", ""] + building)
    restore(args)
    experiments = os.path.join(args.bin, "gaitmap-experiments")
    for step in ("quality", "stats"):
        subprocess.run([experiments, step, args.exp], check=True, stdout=subprocess.DEVNULL)
    if getattr(args, "figures", None):
        subprocess.run([experiments, "figures", args.exp], check=True, stdout=subprocess.DEVNULL)
        os.makedirs(args.figures, exist_ok=True)
        made = os.path.join(args.exp, "figures")
        for name in sorted(os.listdir(made)):
            if name.endswith(".png"):
                shutil.copyfile(os.path.join(made, name), os.path.join(args.figures, name))
                print(f"{args.figures}/{name}", file=sys.stderr)
    exp = Path(args.exp)
    small, large = tables.two_sizes(exp, args.part.sizes)
    lines, presets = tables.claim_tables(exp, small, large)
    lines.append("### The maps over their budget\n")
    lines += tables.progress_table(exp, small, large)
    lines.append("### Cost\n")
    lines += cost_table(args.part, args.source)
    lines.append("### The scale that would decide the comparisons between sizes\n")
    deciding, most, fewest = tables.deciding_table(exp, presets, small, large)
    lines += deciding
    if most:
        lines += deciding_cost(args.part, args.source, most, fewest,
                               IN_PROGRESS if args.part.in_progress else None)
    else:
        lines += ["No spread between maps is known yet (a size with one map has none), so the "
                  "maps that would decide are not estimated.", ""]
    lines += building
    return "\n".join(lines)


def report(args):
    text = report_text(args)
    if getattr(args, "into", None):
        write_between(args.into, args.part.begin, args.part.end, text)
        print(f"{args.into}: Part {args.part.name}'s tables rewritten", file=sys.stderr)
    else:
        print(text)


def check(args):
    """Exits 1 unless the block between the part's markers in `args.file` is exactly what the
    committed data regenerates (a stale, reordered or missing line fails CI)."""
    args.figures = None
    if not check_between(args.file, args.part.begin, args.part.end, report_text(args)):
        sys.exit(f"{args.file}: Part {args.part.name}'s tables are not what the committed data "
                 "regenerates; run tools/reproduction/regenerate.sh")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    release = os.path.join(ROOT, "target", "release")

    def part_parser(name, help):
        p = sub.add_parser(name, help=help)
        p.add_argument("part", choices=sorted(PARTS), type=str.upper, help="B or C")
        return p

    c = part_parser("collect", "copy finished maps and adaptation records into the data folder")
    c.add_argument("exp")
    c.add_argument("--commit", required=True, help="the commit whose binaries built the new maps")
    c.add_argument("--cores", type=int, default=os.cpu_count())
    c.add_argument("--into", help="the data folder (default: the part's)")
    r = part_parser("restore", "rebuild an experiment directory from the data folder")
    r.add_argument("exp")
    r.add_argument("--from", dest="source", help="the data folder (default: the part's)")
    r.add_argument("--bin", default=release)
    t = part_parser("report", "the part's tables from the data folder")
    t.add_argument("exp", nargs="?", help="the experiment directory (default: target/part-b or -c)")
    t.add_argument("--from", dest="source", help="the data folder (default: the part's)")
    t.add_argument("--bin", default=release)
    t.add_argument("--figures", help="copy the experiment's PNG figures here")
    t.add_argument("--into", help="write the tables into this file between its marker lines")
    k = part_parser("check", "fail unless FILE holds the part's report as the data regenerates it")
    k.add_argument("file")
    k.add_argument("exp", nargs="?", help="the experiment directory (default: target/part-b or -c)")
    k.add_argument("--from", dest="source", help="the data folder (default: the part's)")
    k.add_argument("--bin", default=release)
    args = ap.parse_args()
    args.part = PARTS[args.part]
    if args.command != "collect":
        require_binaries(args.bin)
    if args.command == "collect":
        args.into = args.into or args.part.data
    else:
        args.source = args.source or args.part.data
    if args.exp is None:
        args.exp = args.part.exp
    {"collect": collect, "restore": restore, "report": report, "check": check}[args.command](args)


if __name__ == "__main__":
    main()
