#!/usr/bin/env python3
"""Part A of REPRODUCTION.md: gaitmap's maps of the paper's own sizes (the paper-20k and
paper-40k presets, unchanged) beside the paper's published map-building logs.

    python3 tools/reproduction/paper_maps.py collect RUN_DIR... --commit C [--into DIR]
    python3 tools/reproduction/paper_maps.py report [DIR] [--figures DIR] [--into REPRODUCTION.md]
    python3 tools/reproduction/paper_maps.py check REPRODUCTION.md [DIR]

`collect` copies what a map leaves that the report needs into the committed data folder
(default reproduction-data/paper-maps): config.toml, log.dat, the newest archive (gzipped), the
sessions that built it (sessions.tsv, with their wall seconds), and map.json (the commit that
built it, its size and seed). It does not copy checkpoints or centroids (the preset regenerates
them). `report` prints the Markdown tables of Part A from that folder alone (the paper's logs
are copied into it as paper_logs.tsv) and writes one SVG figure per map size; with --into it
writes the tables into that file between its two marker lines instead of printing them.
Standard library only.
"""

import argparse
import contextlib
import gzip
import io
import json
import os
import shutil
import statistics
import sys

import stats
from markers import check_between, write_between

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
DATA = os.path.join(ROOT, "reproduction-data", "paper-maps")
PAPER_LOGS = os.path.normpath(os.path.join(ROOT, "..", "shared", "paper", "map_logs.tsv"))
BATCH = 2390
# Evaluation counts at which every map is compared (multiples of the batch), per size.
AT_EVALUATIONS = {20000: [119500, 239000, 358500, 478000], 40000: [239000, 478000, 717000, 956000]}
AFTER_BATCHES = [0, 1, 2, 5, 10]
SECONDS_PER_5S = 5.0


# The paper's map-building code scores a gait that is infeasible or collides with a fixed
# fitness and a descriptor of zeros, and its archive keeps that as an elite: the first batch
# puts one "failure elite" in the niche nearest the all-zero descriptor, and nothing better
# lands there in the logs' span. Its published logs count it among the filled niches and in
# the mean: fitness -1 m per 5 s in the 20,000-niche logs (an older evaluate_gait), 0 in the
# 40,000-niche logs 11-16 (the one the paper's repository has now). gaitmap keeps no elite for
# a walk that failed, so the report takes that elite out of the paper's figures (and keeps
# the paper's own switch to offspring, which counted it).
FAILURE_FITNESS = {20000: -1.0, 40000: 0.0}


def open_text(path):
    """A text file for reading, gunzipped on the fly when its name ends in .gz."""
    return (gzip.open if str(path).endswith(".gz") else open)(path, "rt", encoding="utf-8")


def read_log(path):
    """(evaluations, filled niches, max m/s, mean m/s, filled niches as the run counted them for
    its switch to offspring) per batch of a gaitmap log.dat (or log.dat.gz)."""
    rows = []
    with open_text(path) as f:
        for line in f:
            fields = line.split()
            if fields:
                rows.append((int(fields[0]), int(fields[1]),
                             float(fields[2]) / SECONDS_PER_5S, float(fields[3]) / SECONDS_PER_5S,
                             int(fields[1])))
    return rows


def without_failure_elite(filled, top, avg, failure):
    """A paper log row's (filled, max, mean) in m per 5 s without its failure elite (None for a
    figure of no elite, or a max the failure elite may hide)."""
    walkers = filled - 1
    if walkers < 1:
        return walkers, None, None
    mean = (filled * avg - failure) / walkers
    return walkers, (None if top <= failure else top), mean


def read_paper_logs(path):
    """{size: {log number: rows}} of the paper's logs, rows as read_log's, the failure elite
    taken out of the first four figures and kept in the fifth (the paper's switch counted it)."""
    logs = {}
    with open(path) as f:
        for line in f:
            if line.startswith("#") or line.startswith("size"):
                continue
            size, log, evals, filled, top, avg = line.rstrip("\n").split("\t")
            size, filled = int(size), int(filled)
            walkers, top, avg = without_failure_elite(filled, float(top), float(avg), FAILURE_FITNESS[size])
            speed = lambda v: None if v is None else v / SECONDS_PER_5S
            logs.setdefault(size, {}).setdefault(int(log), []).append(
                (int(evals), walkers, speed(top), speed(avg), filled))
    return {size: {log: sorted(rows) for log, rows in by_log.items()} for size, by_log in logs.items()}


def random_phase_end(rows, niches):
    """The index of the first batch with more than 1 % of the niches filled, as the run counted
    them (the last figure of a row), or None."""
    return next((i for i, row in enumerate(rows) if row[4] > 0.01 * niches), None)


def at_evaluations(rows, evaluations):
    return next((row for row in rows if row[0] == evaluations), None)


def after_batches(rows, niches, batches):
    end = random_phase_end(rows, niches)
    if end is None or end + batches >= len(rows):
        return None
    return rows[end + batches]


def verdict(value, values):
    """"inside" the range of `values`, "above" or "below" it."""
    return "above" if value > max(values) else "below" if value < min(values) else "inside"


def measures(niches):
    """(name, pick) of every comparison point: `pick(rows)` gives a log's figure there, or None."""
    found = []
    columns = [(1, "filled niches"), (2, "max m/s"), (3, "mean m/s")]

    def column_of(pick_row, column):
        return lambda rows: (lambda r: r[column] if r else None)(pick_row(rows))

    found.append(("random phase ends (evaluations)",
                  lambda rows: (lambda i: rows[i][0] if i is not None else None)(random_phase_end(rows, niches))))
    for evaluations in AT_EVALUATIONS[niches]:
        for column, label in columns:
            found.append((f"at {evaluations:,} evaluations: {label}",
                          column_of(lambda rows, e=evaluations: at_evaluations(rows, e), column)))
    for batches in AFTER_BATCHES:
        for column, label in columns:
            name = f"{batches} offspring batch{'' if batches == 1 else 'es'} after the random phase: {label}"
            found.append((name, column_of(lambda rows, b=batches: after_batches(rows, niches, b), column)))
    return found


def comparison(name, paper, ours):
    """One measure's comparison: the paper's and our values, where ours fall among the paper's,
    how many fall outside its range (and which way), and the two two-sample tests."""
    welch_p = stats.welch(ours, paper)[2]
    mw_p = stats.mann_whitney(ours, paper)[1] if ours else None
    verdicts = [verdict(v, paper) for v in ours]
    return {"name": name, "paper": paper, "ours": ours, "verdicts": verdicts,
            "percentiles": [stats.percentile(v, paper) for v in ours],
            "expected_outside": len(ours) * stats.outside_chance(len(paper)),
            "welch": welch_p, "mann_whitney": mw_p}


def spread(values, digits):
    fmt = (lambda v: f"{v:,.0f}") if digits == 0 else (lambda v: f"{v:.{digits}f}")
    return f"{fmt(statistics.median(values))} [{fmt(min(values))}-{fmt(max(values))}]"


def fmt_p(p):
    return "-" if p is None else f"{p:.2g}" if p >= 0.001 else f"{p:.1e}"


# The lines between which `report --into` writes the tables.
BEGIN = "<!-- Part A's tables: python3 tools/reproduction/paper_maps.py report --into REPRODUCTION.md -->"
END = "<!-- end of Part A's tables -->"


def tables_text(args):
    """What `tables` prints, as one string (the figures written as a side effect if asked)."""
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        tables(args)
    return printed.getvalue()


def report(args):
    if getattr(args, "into", None):
        write_between(args.into, BEGIN, END, tables_text(args))
        print(f"{args.into}: Part A's tables rewritten", file=sys.stderr)
    else:
        tables(args)


def load_maps(data):
    """{niches: [map.json of each committed map, with its log rows, sessions and name]}."""
    by_size = {}
    for name in sorted(d for d in os.listdir(data) if os.path.exists(os.path.join(data, d, "map.json"))):
        with open(os.path.join(data, name, "map.json")) as f:
            meta = json.load(f)
        meta["rows"] = read_log(os.path.join(data, name, "log.dat"))
        with open(os.path.join(data, name, "sessions.tsv")) as f:
            meta["sessions"] = [line.rstrip("\n") for line in f if line.strip() and not line.startswith("#")]
        meta["name"] = name
        by_size.setdefault(meta["niches"], []).append(meta)
    for ours in by_size.values():
        ours.sort(key=lambda m: m["seed"])
    return by_size


def tables(args):
    """Prints Part A's tables (and writes its figures) from the committed data."""
    paper = read_paper_logs(os.path.join(args.data, "paper_logs.tsv"))
    for niches, ours in sorted(load_maps(args.data).items()):
        logs = list(paper[niches].values())
        rows = []
        for name, pick in measures(niches):
            theirs = [v for v in map(pick, logs) if v is not None]
            mine = [v for v in (pick(m["rows"]) for m in ours) if v is not None]
            if theirs:
                rows.append(comparison(name, theirs, mine))
        for row, adjusted in zip(rows, stats.holm([r["welch"] for r in rows])):
            row["welch_holm"] = adjusted
        seeds = ", ".join(str(m["seed"]) for m in ours)
        print(f"\n### {niches:,} niches: {len(ours)} gaitmap maps (seeds {seeds}) beside the paper's "
              f"{len(logs)} logs\n")
        print("| measure | the paper: median [range] | gaitmap: median [range] | gaitmap's percentiles "
              "among the paper's logs | outside the paper's range: seen (by chance) | Welch p (Holm) "
              "| Mann-Whitney p (exact) |")
        print("|---|---|---|---|---|---|---|")
        for r in rows:
            digits = 3 if "m/s" in r["name"] else 0
            above, below = r["verdicts"].count("above"), r["verdicts"].count("below")
            seen = above + below
            way = "" if not seen else f", {above} above" if not below else f", {below} below" if not above \
                else f", {above} above, {below} below"
            print(f"| {r['name']} | {spread(r['paper'], digits)} ({len(r['paper'])}) | "
                  f"{spread(r['ours'], digits)} ({len(r['ours'])}) | "
                  f"{', '.join(f'{q:.0f}' for q in r['percentiles'])} | "
                  f"{seen}{way} ({r['expected_outside']:.2f}) | {fmt_p(r['welch'])} ({fmt_p(r['welch_holm'])}) | "
                  f"{fmt_p(r['mann_whitney'])} |")
        figures = sum(len(r["ours"]) for r in rows)
        expected = sum(r["expected_outside"] for r in rows)
        above = sum(r["verdicts"].count("above") for r in rows)
        below = sum(r["verdicts"].count("below") for r in rows)
        percentiles = [q for r in rows for q in r["percentiles"]]
        survivors = [r["name"] for r in rows if r["welch_holm"] is not None and r["welch_holm"] < 0.05]
        print(f"\n* Outside the paper's range: {above + below} of {figures} figures ({above} above, "
              f"{below} below; a sign test of the lean p = {fmt_p(stats.binomial_two_sided(above, above + below))}); "
              f"an identical process would put {expected:.1f} outside by chance (2/(n+1) a figure with n logs). "
              f"Median percentile of all figures: {statistics.median(percentiles):.0f}.")
        print(f"* Welch p below 0.05 after Holm's correction over the {len(rows)} measures: "
              + (", ".join(survivors) if survivors else "none") + ".")
        for m in ours:
            picked = [(name, pick(m["rows"])) for name, pick in measures(niches)]
            inside = sum(verdict(v, r["paper"]) == "inside"
                         for (name, v), r in zip(picked, rows) if v is not None)
            count = sum(v is not None for _, v in picked)
            print(f"* {m['name']}: {inside} of {count} figures inside the paper's range; "
                  f"built by commit {m['commit']}; {m['rows'][-1][0]:,} evaluations in "
                  f"{m['wall_seconds']:,.0f} s on {m['cores']} cores; {offspring_cost(m, niches)}")
        if args.figures:
            path = os.path.join(args.figures, f"paper-maps-{niches // 1000}k.svg")
            if getattr(args, "write_figures", True):
                figure(path, niches, logs, ours)
            print(f"\n![{niches:,} niches]({os.path.relpath(path, ROOT)})")


def offspring_cost(meta, niches):
    """Core-seconds per evaluation in the sessions that evaluated only offspring (random
    genomes cost almost nothing: most never reach the physics)."""
    end = meta["rows"][random_phase_end(meta["rows"], niches)][0]
    seconds = evaluations = 0
    for line in meta["sessions"]:
        started, wall, before, after = line.split("\t")[:4]
        if int(before) >= end:
            seconds += float(wall)
            evaluations += int(after) - int(before)
    if not evaluations:
        return "no session of offspring alone to price them"
    per = meta["cores"] * seconds / evaluations
    return f"offspring {per:.3f} core-s each ({evaluations:,} in sessions of offspring alone)"


def figure(path, niches, logs, ours):
    """Four panels: filled niches against evaluations and against offspring batches after the
    random phase, each as the difference from the paper's median at that point (so that a
    difference of 1 % shows), and the archive's best and mean speed against evaluations; the
    range of all the paper's logs as a grey band, their median as a black line, each gaitmap
    map as a coloured line."""
    end = max(m["rows"][-1][0] for m in ours)
    batches = max(len(m["rows"]) - random_phase_end(m["rows"], niches) - 1 for m in ours)

    def by_evaluations(column, first=0):
        return lambda rows: [(r[0], r[column]) for r in rows
                             if first <= r[0] <= end and r[column] is not None]

    def in_random_phase(rows):
        return [(r[0], r[1]) for r in rows[:random_phase_end(rows, niches) + 1]]

    def after_phase(rows):
        start = random_phase_end(rows, niches)
        return [(b, rows[start + b][1]) for b in range(batches + 1) if start + b < len(rows)]

    panels = [("random phase: niches minus the paper's median", in_random_phase, "evaluations", True),
              ("niches minus the paper's median", after_phase,
               "offspring batches after the random phase", True),
              ("best gait, m/s", by_evaluations(2), "evaluations", False),
              ("archive's mean speed, m/s (from batch 10)", by_evaluations(3, 10 * BATCH), "evaluations", False)]
    width, height, left, pad = 400, 300, 58, 40
    colours = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
               "#17becf", "#bcbd22", "#7f7f7f"]
    legend = [f"the paper's {len(logs)} logs: range (grey), median (black)"] + [m["name"] for m in ours]
    legend_rows = 1 + (len(ours) + 5) // 6
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{len(panels) * width}" height="{height + 14 * legend_rows + 6}" '
             f'font-family="sans-serif" font-size="12">', '<rect width="100%" height="100%" fill="white"/>']
    for p, (label, series, xlabel, from_median) in enumerate(panels):
        x0 = p * width
        paper_at = {}
        for rows in logs:
            for x, y in series(rows):
                paper_at.setdefault(x, []).append(y)
        middle = {x: statistics.median(v) if from_median else 0.0 for x, v in paper_at.items()}
        shown = lambda line: [(x, y - middle[x]) for x, y in line if x in middle]
        ours_series = [shown(series(m["rows"])) for m in ours]
        paper_at = {x: [y - middle[x] for y in v] for x, v in paper_at.items()}
        xs = sorted(paper_at)
        ys = [y for v in paper_at.values() for y in v] + [y for line in ours_series for _, y in line]
        low, high = min(ys), max(ys)
        right = max(xs[-1], max(line[-1][0] for line in ours_series if line))
        sx = lambda x: x0 + left + (width - left - 15) * x / right
        sy = lambda v: height - pad - (height - 2 * pad) * (v - low) / (high - low)
        band = [f"{sx(x):.1f},{sy(max(paper_at[x])):.1f}" for x in xs]
        band += [f"{sx(x):.1f},{sy(min(paper_at[x])):.1f}" for x in reversed(xs)]
        parts.append(f'<polygon points="{" ".join(band)}" fill="#bbbbbb" opacity="0.6"/>')
        median = [f"{sx(x):.1f},{sy(statistics.median(paper_at[x])):.1f}" for x in xs]
        parts.append(f'<polyline points="{" ".join(median)}" fill="none" stroke="black" stroke-width="1.5"/>')
        for line, colour in zip(ours_series, colours):
            points = [f"{sx(x):.1f},{sy(y):.1f}" for x, y in line]
            parts.append(f'<polyline points="{" ".join(points)}" fill="none" stroke="{colour}" stroke-width="1"/>')
        parts.append(f'<line x1="{sx(0)}" y1="{sy(low)}" x2="{sx(right)}" y2="{sy(low)}" stroke="black"/>')
        parts.append(f'<line x1="{sx(0)}" y1="{sy(low)}" x2="{sx(0)}" y2="{sy(high)}" stroke="black"/>')
        for k in range(5):
            x = right * k / 4
            text = f"{x / 1e6:.2f} M" if xlabel == "evaluations" else f"{x:.0f}"
            parts.append(f'<text x="{sx(x):.1f}" y="{height - pad + 15}" text-anchor="middle">{text}</text>')
            v = low + (high - low) * k / 4
            text = f"{v:+,.0f}" if from_median else f"{v:.3f}"
            parts.append(f'<text x="{sx(0) - 4:.1f}" y="{sy(v) + 4:.1f}" text-anchor="end">{text}</text>')
        parts.append(f'<text x="{x0 + width / 2}" y="18" text-anchor="middle">{niches:,} niches: {label}</text>')
        parts.append(f'<text x="{x0 + width / 2}" y="{height - 8}" text-anchor="middle">{xlabel}</text>')
    for i, (text, colour) in enumerate(zip(legend, ["black"] + colours)):
        column, row = (0, 0) if i == 0 else ((i - 1) % 6, 1 + (i - 1) // 6)
        parts.append(f'<text x="{left + 8 + 200 * column}" y="{height + 6 + 14 * row}" fill="{colour}">{text}</text>')
    parts.append("</svg>")
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(parts) + "\n")
    os.replace(tmp, path)


def collect(args):
    os.makedirs(args.into, exist_ok=True)
    shutil.copyfile(args.paper_logs, os.path.join(args.into, "paper_logs.tsv"))
    for run in args.runs:
        name = os.path.basename(os.path.normpath(run))
        out = os.path.join(args.into, name)
        os.makedirs(out, exist_ok=True)
        for file in ["config.toml", "log.dat", "sessions.tsv"]:
            shutil.copyfile(os.path.join(run, file), os.path.join(out, file))
        archives = sorted((f for f in os.listdir(run) if f.startswith("archive_") and f.endswith(".dat")),
                          key=lambda f: int(f[len("archive_"):-len(".dat")]))
        if not archives:
            sys.exit(f"{run} has no archive: stop the run with SIGTERM (it leaves its map) first")
        for old in os.listdir(out):
            if old.startswith("archive_"):
                os.remove(os.path.join(out, old))
        with open(os.path.join(run, archives[-1]), "rb") as src, \
                gzip.open(os.path.join(out, archives[-1] + ".gz"), "wb") as dst:
            shutil.copyfileobj(src, dst)
        with open(os.path.join(run, "config.toml")) as f:
            config = dict(line.split(" = ", 1) for line in f if " = " in line)
        seconds = 0.0
        with open(os.path.join(run, "sessions.tsv")) as f:
            for line in f:
                if line.strip() and not line.startswith("#"):
                    seconds += float(line.split("\t")[1])
        meta = {"commit": args.commit, "niches": int(config["niches"]), "seed": int(config["seed"]),
                "archive": archives[-1] + ".gz", "wall_seconds": seconds, "cores": args.cores}
        with open(os.path.join(out, "map.json"), "w") as f:
            json.dump(meta, f, indent=1)
            f.write("\n")
        print(f"{out}: {archives[-1]}, {seconds:.0f} s")


def check(args):
    """Exits 1 unless the block between Part A's markers in the given file is exactly what the
    committed data regenerates (a stale, reordered or missing line fails CI). The figures are
    named as `report` names them, not written."""
    args.figures, args.write_figures = os.path.join(ROOT, "docs", "reproduction"), False
    if not check_between(args.file, BEGIN, END, tables_text(args)):
        sys.exit(f"{args.file}: Part A's tables are not what the committed data regenerates; "
                 "run tools/reproduction/regenerate.sh")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    c = sub.add_parser("collect", help="copy finished maps into the committed data folder")
    c.add_argument("runs", nargs="+")
    c.add_argument("--commit", required=True, help="the commit whose binaries built the maps")
    c.add_argument("--cores", type=int, default=os.cpu_count())
    c.add_argument("--into", default=DATA)
    c.add_argument("--paper-logs", default=PAPER_LOGS)
    r = sub.add_parser("report", help="the tables and figures of Part A")
    r.add_argument("data", nargs="?", default=DATA)
    r.add_argument("--figures", default=os.path.join(ROOT, "docs", "reproduction"))
    r.add_argument("--into", help="write the tables into this file between its marker lines")
    k = sub.add_parser("check", help="fail unless FILE holds the report as the data regenerates it")
    k.add_argument("file")
    k.add_argument("data", nargs="?", default=DATA)
    args = ap.parse_args()
    {"collect": collect, "report": report, "check": check}[args.command](args)


if __name__ == "__main__":
    main()
