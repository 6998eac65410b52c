#!/usr/bin/env python3
"""The tables of REPRODUCTION.md, computed from an experiment directory that
tools/reproduction/run.sh (or the gaitmap-experiments commands) left behind.

    python3 tools/reproduction/report.py reproduction > tables.md

Reads maps/*/log.dat, maps/*/config.toml, steps.log and progress.log (costs), quality.csv,
adaptation*/records.jsonl and stats*.csv, and prints Markdown: one table per claim of the paper
with the paper's published numbers beside ours, then the cost of the run. Standard library only.
"""

import csv
import json
import math
import re
import statistics
import sys
from datetime import datetime
from pathlib import Path

SCENARIOS = ["S0", "S1", "S2", "S3", "S4"]
DAMAGED = ["S1", "S2", "S3", "S4"]
# The paper's published numbers (GECCO 2021, simulated adaptation and map quality after
# 40 M evaluations), for its 20k and 40k maps; the tripod's speeds are clipped at 0.
PAPER_SPEED = {
    "small": {"S1": 0.482, "S2": 0.480, "S3": 0.425, "S4": 0.304},
    "large": {"S1": 0.415, "S2": 0.408, "S3": 0.366, "S4": 0.292},
    "tripod": {"S1": 0.143, "S2": 0.0, "S3": 0.089, "S4": 0.023},
}
PAPER_TRIALS = {
    "small": {"S1": 2.4, "S2": 2.9, "S3": 9.4, "S4": 23.8},
    "large": {"S1": 2.4, "S2": 3.1, "S3": 8.1, "S4": 18.4},
}
PAPER_QUALITY = {
    "coverage": (0.90, 0.89),
    "max speed (m/s)": (0.501, 0.445),
    "global reliability": (0.81, 0.79),
    "precision": (0.84, 0.81),
}
PAPER_P = {
    "adapted vs tripod, S1-S4": "< 4e-23 (both sizes)",
    "speed S1-S3": "< 9e-17 (20k faster)",
    "trials S4": "< 4e-7 (40k fewer)",
    "global performance": "< 3e-18 (20k higher)",
}


def mean(values):
    return sum(values) / len(values) if values else float("nan")


def sd(values):
    if len(values) < 2:
        return float("nan")
    m = mean(values)
    return math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1))


def fmt(value, digits=3):
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.{digits}f}"


def fmt_p(p):
    if p is None or math.isnan(p):
        return "-"
    return f"{p:.2g}"


def read_records(path):
    if not path.exists():
        return []
    records = []
    for line in path.read_text().splitlines():
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            pass  # a line torn by an interruption
    return records


def read_stats(path):
    if not path.exists():
        return []
    with path.open() as f:
        return list(csv.DictReader(f))


def find_stat(stats, what, scenario, a, b):
    for row in stats:
        if (row["what"], row["scenario"], row["group_a"], row["group_b"]) == (what, scenario, a, b):
            try:
                return float(row["p"])
            except (TypeError, ValueError):
                return float("nan")
    return None


def tripod_speed(record):
    # The paper's tables clip a tripod that drifts backwards at 0.
    return max(record["speed_m_per_s"], 0.0)


def legs_named(failed):
    """"1" -> "leg 1", "3,5" -> "legs 3 and 5"."""
    legs = failed.split(",")
    return f"leg {legs[0]}" if len(legs) == 1 else f"legs {', '.join(legs[:-1])} and {legs[-1]}"


def adapted_s1_s3(records):
    """Each map's mean adapted speed over the combinations of S1-S3, by map name."""
    by = {}
    for r in records:
        if r["kind"] == "adapted" and r["scenario"] in ("S1", "S2", "S3"):
            by.setdefault(r["map"], []).append(r["speed_m_per_s"])
    return {name: mean(v) for name, v in by.items()}


def read_quality(exp):
    with (exp / "quality.csv").open() as f:
        return list(csv.DictReader(f))


def best_speed(row):
    """A quality.csv row's best speed in m/s (global performance is it over 0.5 m/s)."""
    return float(row["global_performance"]) * 0.5


def two_sizes(exp):
    """The two map sizes the report compares, smaller first."""
    sizes = sorted({int(r["size"]) for r in read_quality(exp)})
    if len(sizes) != 2:
        sys.exit(f"error: {exp}/quality.csv has sizes {sizes}: the report compares exactly two")
    return sizes


def claim_tables(exp, small, large):
    """The tables of the paper's four claims and the per-map table, from an experiment
    directory; returns the lines and each M-BOA preset's records."""
    lines, presets = [], []
    for preset, suffix in (("mailer2021", ""), ("cully2015", "-cully2015")):
        records = read_records(exp / f"adaptation{suffix}" / "records.jsonl")
        if records:
            stats = read_stats(exp / f"stats{suffix}.csv")
            lines += adaptation_tables(records, stats, small, large, preset)
            presets.append((preset, records))
    lines += quality_table(exp, read_stats(exp / "stats.csv"), small, large)
    lines.append("### Per map\n")
    lines += per_map_table(exp, presets)
    return lines, presets


def per_map_table(exp, presets):
    """Per map: its best intact gait, its mean adapted speed over S1-S3 and the cases where
    the adapted gait beat the tripod, per preset; then the spread between maps of a size,
    which is what the comparisons between sizes are up against."""
    rows = read_quality(exp)
    names = [preset for preset, _ in presets]
    out = ["| map | best intact gait (m/s) | "
           + " | ".join(f"S1-S3 adapted, {n} (m/s) | faster than the tripod, {n}" for n in names)
           + " |", "|---|---|" + "---|---|" * len(names)]
    by_preset = []
    for _, records in presets:
        tripod = {r["failed_legs"]: tripod_speed(r) for r in records if r["kind"] == "tripod"}
        wins = {}
        for r in records:
            if r["kind"] == "adapted" and r["scenario"] in DAMAGED:
                n, better = wins.get(r["map"], (0, 0))
                wins[r["map"]] = (n + 1, better + (r["speed_m_per_s"] > tripod[r["failed_legs"]]))
        by_preset.append((adapted_s1_s3(records), wins))
    for row in rows:
        name = row["map"]
        cells = [fmt(best_speed(row))]
        for speeds, wins in by_preset:
            n, better = wins.get(name, (0, 0))
            cells += [fmt(speeds.get(name)), f"{better} of {n}"]
        out.append(f"| {name} | " + " | ".join(cells) + " |")
    out.append("")
    sizes = sorted({int(r["size"]) for r in rows})
    spreads = []
    for size in sizes:
        best = [best_speed(r) for r in rows if int(r["size"]) == size]
        parts = [f"best intact gait {fmt(sd(best))}"]
        for name, (speeds, _) in zip(names, by_preset):
            v = [speeds[r["map"]] for r in rows if int(r["size"]) == size and r["map"] in speeds]
            parts.append(f"S1-S3 adapted {fmt(sd(v))} ({name})")
        spreads.append(f"{size} niches {', '.join(parts)}")
    out.append(f"Standard deviation between the maps of a size, m/s: {'; '.join(spreads)}.")
    out.append("")
    return out


# The paper's differences between its sizes, relative to its larger maps: S1-S3 adapted speed
# (20k 0.462 against 40k 0.396 m/s) and best speed (0.501 against 0.445).
PAPER_RELATIVE = {
    "S1-S3": (sum(PAPER_SPEED["small"][s] for s in ("S1", "S2", "S3"))
              / sum(PAPER_SPEED["large"][s] for s in ("S1", "S2", "S3")) - 1.0),
    "best speed": PAPER_QUALITY["max speed (m/s)"][0] / PAPER_QUALITY["max speed (m/s)"][1] - 1.0,
}


def maps_needed(spread, difference, alpha=0.05, power=0.8):
    """Maps a size for a two-sided two-sample t-test, one value a map, to find `difference`
    against a between-map standard deviation `spread`: the normal approximation plus
    Guenther's correction for the t-distribution."""
    z = statistics.NormalDist()
    za, zb = z.inv_cdf(1 - alpha / 2), z.inv_cdf(power)
    n = 2 * ((za + zb) * spread / abs(difference)) ** 2 + za * za / 4
    return math.ceil(n)


def beyond(maps, most=1000):
    """A count of maps, or "> 1,000" where the difference is too small to find in practice."""
    return f"> {most:,}" if maps > most else str(maps)


def deciding_table(exp, presets, small, large):
    """The comparisons between sizes left open, as maps a size needed to decide them (p < 0.05,
    80 % power): for a difference of the paper's relative size, and for the one seen here.
    Returns the lines and the largest count for the paper's difference (0 if none is known)."""
    rows = read_quality(exp)
    measures = [("best intact gait", "best speed",
                 {r["map"]: best_speed(r) for r in rows})]
    measures += [(f"S1-S3 adapted speed, {name}", "S1-S3", adapted_s1_s3(records))
                 for name, records in presets]
    out = ["| measure, one value a map | maps a size here | sd between maps | difference seen | "
           "the paper's difference | that difference here | maps a size to find it | "
           "maps a size to find the one seen |", "|---|---|---|---|---|---|---|---|"]
    most = 0
    for label, paper, values in measures:
        of = [[values[r["map"]] for r in rows if int(r["size"]) == size and r["map"] in values]
              for size in (small, large)]
        spread = math.sqrt((sd(of[0]) ** 2 + sd(of[1]) ** 2) / 2)
        seen = mean(of[0]) - mean(of[1])
        paper_here = PAPER_RELATIVE[paper] * mean(of[1])
        # A size with one map (or none that varies) has no spread to plan from.
        known = math.isfinite(spread) and spread > 0
        needed = maps_needed(spread, paper_here) if known else None
        most = max(most, needed or 0)
        out.append(f"| {label} | {min(len(v) for v in of)} | {fmt(spread)} | {seen:+.3f} m/s | "
                   f"{PAPER_RELATIVE[paper] * 100:+.0f} % | {paper_here:+.3f} m/s | "
                   f"{needed or '-'} | {beyond(maps_needed(spread, seen)) if known and seen else '-'} |")
    out.append("")
    out.append("(Differences: the smaller size minus the larger; the paper's relative to its "
               "40k maps, applied to our larger maps. Two-sided t-test between the sizes at "
               "p < 0.05 with 80 % power; the sd pooled over the two sizes.)")
    out.append("")
    return out, most


def adaptation_tables(records, stats, small, large, preset):
    out = [f"### M-BOA preset {preset}\n"]
    adapted = [r for r in records if r["kind"] == "adapted"]
    tripod = {r["failed_legs"]: r for r in records if r["kind"] == "tripod"}
    by = {}
    for r in adapted:
        by.setdefault((r["niches"], r["scenario"]), []).append(r)
    trip_by = {}
    for r in tripod.values():
        trip_by.setdefault(r["scenario"], []).append(tripod_speed(r))

    out.append("**Claim 1: the adapted gait beats the tripod in every damage scenario** "
               "(mean speed in m/s over the scenario's combinations and all maps; min-max in brackets)\n")
    out.append(f"| scenario | adapted {small} | adapted {large} | tripod | paper 20k | paper 40k | paper tripod |")
    out.append("|---|---|---|---|---|---|---|")
    for sc in SCENARIOS:
        cells = []
        for size in (small, large):
            v = [r["speed_m_per_s"] for r in by.get((size, sc), [])]
            cells.append(f"{fmt(mean(v))} ({fmt(min(v)) if v else '-'}-{fmt(max(v)) if v else '-'})")
        t = trip_by.get(sc, [])
        paper = [PAPER_SPEED[k].get(sc) for k in ("small", "large", "tripod")]
        out.append(f"| {sc} | {cells[0]} | {cells[1]} | {fmt(mean(t))} | "
                   + " | ".join(fmt(p) if p is not None else "-" for p in paper) + " |")
    wins = {}
    for size in (small, large):
        n = better = 0
        for r in adapted:
            if r["niches"] == size and r["scenario"] in DAMAGED:
                n += 1
                better += r["speed_m_per_s"] > tripod_speed(tripod[r["failed_legs"]])
        wins[size] = (better, n)
    out.append("")
    out.append(f"Cases where the adapted gait is faster than the tripod under the same damage: "
               f"{small} niches {wins[small][0]} of {wins[small][1]}, "
               f"{large} niches {wins[large][0]} of {wins[large][1]}.")
    losses = [f"{r['map']} with {legs_named(r['failed_legs'])} failed ({fmt(r['speed_m_per_s'])} "
              f"against {fmt(tripod_speed(tripod[r['failed_legs']]))} m/s)"
              for r in adapted if r["scenario"] in DAMAGED
              and r["speed_m_per_s"] <= tripod_speed(tripod[r["failed_legs"]])]
    out.append(f"Not faster: {'; '.join(losses) if losses else 'none'}.")
    out.append("")
    out.append("| Welch's t-test, S1-S4 pooled | mean adapted | mean tripod | p (ours) | p (paper) |")
    out.append("|---|---|---|---|---|")
    for size in (small, large):
        p = find_stat(stats, "speed (m/s)", "S1-S4", f"adapted {size}", "tripod")
        a = [r["speed_m_per_s"] for r in adapted if r["niches"] == size and r["scenario"] in DAMAGED]
        t = [tripod_speed(r) for r in tripod.values() if r["scenario"] in DAMAGED]
        out.append(f"| adapted {size} vs tripod | {fmt(mean(a))} | {fmt(mean(t))} | {fmt_p(p)} | "
                   f"{PAPER_P['adapted vs tripod, S1-S4']} |")
    out.append("")

    out.append("**Claim 2: the trials needed grow with the damage** (mean trials; sd in brackets)\n")
    out.append(f"| scenario | {small} niches | {large} niches | paper 20k | paper 40k | "
               f"stopped at the trial limit ({small} / {large}) |")
    out.append("|---|---|---|---|---|---|")
    for sc in SCENARIOS:
        cells, limits = [], []
        for size in (small, large):
            v = [r["trials"] for r in by.get((size, sc), [])]
            cells.append(f"{fmt(mean(v), 1)} ({fmt(sd(v), 1)})")
            limits.append(str(sum(r["stop"] == "trial-limit" for r in by.get((size, sc), []))))
        paper = [PAPER_TRIALS[k].get(sc) for k in ("small", "large")]
        out.append(f"| {sc} | {cells[0]} | {cells[1]} | "
                   + " | ".join(fmt(p, 1) if p is not None else "-" for p in paper)
                   + f" | {' / '.join(limits)} |")
    p = find_stat(stats, "trials", "S4", str(small), str(large))
    out.append("")
    out.append(f"Welch's t-test of trials in S4 between the sizes: p = {fmt_p(p)} "
               f"(paper: p {PAPER_P['trials S4']}).")
    out.append("")

    out.append(f"**Claim 3: the smaller map adapts to faster gaits** (mean speed in m/s; p of Welch's "
               f"t-test between the sizes)\n")
    out.append(f"| scenario | {small} niches | {large} niches | p | paper 20k | paper 40k |")
    out.append("|---|---|---|---|---|---|")
    for sc in DAMAGED + ["S1-S3"]:
        scs = ["S1", "S2", "S3"] if sc == "S1-S3" else [sc]
        a = [r["speed_m_per_s"] for r in adapted if r["niches"] == small and r["scenario"] in scs]
        b = [r["speed_m_per_s"] for r in adapted if r["niches"] == large and r["scenario"] in scs]
        p = find_stat(stats, "speed (m/s)", sc, str(small), str(large))
        if sc == "S1-S3":
            paper = ("-", f"p {PAPER_P['speed S1-S3']}")
        else:
            paper = (fmt(PAPER_SPEED["small"][sc]), fmt(PAPER_SPEED["large"][sc]))
        out.append(f"| {sc} | {fmt(mean(a))} | {fmt(mean(b))} | {fmt_p(p)} | {paper[0]} | {paper[1]} |")
    out.append("")
    return out


def quality_table(exp, stats, small, large):
    rows = read_quality(exp)
    # name in the table: (its value in quality.csv, the name of its test in stats.csv)
    cols = {
        "coverage": (lambda r: float(r["coverage"]), "coverage"),
        "max speed (m/s)": (best_speed, "global performance"),
        "global reliability": (lambda r: float(r["global_reliability"]), "global reliability"),
        "precision": (lambda r: float(r["precision"]), "precision"),
    }
    out = ["**Claim 4: map quality** (mean over the maps of a size; min-max in brackets; p of "
           "Welch's t-test between the sizes, one value a map; the paper's after 40 M "
           "evaluations)\n"]
    out.append(f"| metric | {small} niches | {large} niches | p | paper 20k | paper 40k |")
    out.append("|---|---|---|---|---|---|")
    for name, (get, test) in cols.items():
        cells = []
        for size in (small, large):
            v = [get(r) for r in rows if int(r["size"]) == size]
            cells.append(f"{fmt(mean(v))} ({fmt(min(v))}-{fmt(max(v))})")
        p = find_stat(stats, test, "", str(small), str(large))
        p20, p40 = PAPER_QUALITY[name]
        out.append(f"| {name} | {cells[0]} | {cells[1]} | {fmt_p(p)} | "
                   f"{fmt(p20, 2 if name != 'max speed (m/s)' else 3)} | "
                   f"{fmt(p40, 2 if name != 'max speed (m/s)' else 3)} |")
    p = find_stat(stats, "global performance", "", str(small), str(large))
    out.append("")
    out.append(f"Welch's t-test of global performance between the sizes: p = {fmt_p(p)} "
               f"(paper: p {PAPER_P['global performance']}).")
    out.append("")
    out.append("| map | coverage | max speed (m/s) | reliability | precision | QD-score (m) |")
    out.append("|---|---|---|---|---|---|")
    for r in rows:
        out.append(f"| {r['map']} | {fmt(float(r['coverage']))} | {fmt(best_speed(r))} | "
                   f"{fmt(float(r['global_reliability']))} | {fmt(float(r['precision']))} | "
                   f"{fmt(float(r['qd_score']), 2)} |")
    out.append("")
    return out


def progress_table(exp, small, large):
    """Mean best speed and coverage of each size's maps at fractions of the budget: how fast
    the maps were still improving when the budget ran out."""
    logs = {}
    for d in sorted((exp / "maps").iterdir()):
        if (d / "log.dat").exists() and (d / "summary.json").exists():
            rows = [line.split() for line in (d / "log.dat").read_text().splitlines()]
            logs.setdefault(int(d.name.split("-")[0]), []).append(
                [(int(r[0]), int(r[1]), float(r[2])) for r in rows])
    budget = min(log[-1][0] for runs in logs.values() for log in runs)
    marks = [budget * q // 4 for q in (1, 2, 3, 4)]
    out = ["| niches | " + " | ".join(f"after {m:,} evaluations" for m in marks) + " |"]
    out.append("|---|" + "---|" * len(marks))
    for size in (small, large):
        cells = []
        for m in marks:
            at = [next(r for r in reversed(log) if r[0] <= m) if log[0][0] <= m else (0, 0, 0.0)
                  for log in logs.get(size, [])]
            speed = mean([r[2] / 5.0 for r in at])
            cover = mean([r[1] / size for r in at])
            cells.append(f"{fmt(speed)} m/s, {fmt(cover, 2)} filled")
        out.append(f"| {size} | " + " | ".join(cells) + " |")
    out.append("")
    out.append("(Best speed in the map and share of niches filled, mean over the maps of a size, "
               "from their logs.)")
    out.append("")
    return out


def parse_time(text):
    return datetime.strptime(text[:19], "%Y-%m-%dT%H:%M:%S")


def cost_table(exp):
    """Per map: evaluations in and after the random phase, and the wall time of the
    evolution from the master's progress lines."""
    steps = (exp / "steps.log").read_text().splitlines()
    progress = re.compile(r"^(\S+)\s+INFO .*run::progress: generation evaluations=(\d+) elites=(\d+)")
    running = re.compile(r"^(\S+)\s+INFO .*map build running dir=(\S+) niches=(\d+)")
    maps, current = {}, None
    for line in steps:
        m = running.match(line)
        if m:
            current = Path(m.group(2)).name
            maps.setdefault(current, {"start": parse_time(m.group(1)), "points": []})
            continue
        m = progress.match(line)
        if m and current:
            maps[current]["points"].append((parse_time(m.group(1)), int(m.group(2))))
    out = ["| map | evaluations | of them in the random phase | random phase (s) | "
           "evolution (s) | core-s per evolution evaluation |"]
    out.append("|---|---|---|---|---|---|")
    total_evo_s = total_evo_evals = 0.0
    for name in sorted(maps, key=lambda n: (int(n.split("-")[0]), n)):
        niches = int(name.split("-")[0])
        log = [line.split() for line in (exp / "maps" / name / "log.dat").read_text().splitlines()]
        evals = int(log[-1][0])
        random_end = next((int(l[0]) for l in log if int(l[1]) > niches // 100), evals)
        info = maps[name]
        # The first progress line at or after the random phase's end starts the evolution clock.
        after = [(t, n) for t, n in info["points"] if n >= random_end]
        if len(after) < 2:
            continue
        t0, n0 = after[0]
        t1, n1 = after[-1]
        random_s = (t0 - info["start"]).total_seconds()
        evo_s = (t1 - t0).total_seconds()
        per = 2 * evo_s / (n1 - n0) if n1 > n0 else float("nan")
        total_evo_s += evo_s
        total_evo_evals += n1 - n0
        out.append(f"| {name} | {evals} | {random_end} | {random_s:.0f} | {evo_s:.0f} | {fmt(per)} |")
    per_evaluation = 2 * total_evo_s / total_evo_evals
    # The paper's experiment: 40 maps of 40,001,430 evaluations (16,737 batches of 2,390).
    paper_evaluations = 40 * 40_001_430
    core_hours = paper_evaluations * per_evaluation / 3600
    out.append(f"| all | | | | {total_evo_s:.0f} | {fmt(per_evaluation)} |")
    out.append("")
    out.append("(Timed from the master's progress lines, about every 10 s; the evolution clock "
               "starts at the first line after the random phase. 2 cores.)")
    out.append("")
    out.append(f"At {per_evaluation:.3f} core-seconds per evaluation, the paper's 40 maps x "
               f"40,001,430 evaluations need {core_hours:,.0f} core-hours: "
               f"{core_hours / 240:,.0f} hours ({core_hours / 240 / 24:.1f} days) on 240 cores.")
    out.append("")
    plog = exp / "progress.log"
    if plog.exists():
        out.append("Steps of the run (progress.log):\n")
        out.append("```")
        out.extend(plog.read_text().splitlines())
        out.append("```")
    return out


def main():
    exp = Path(sys.argv[1] if len(sys.argv) > 1 else "reproduction")
    small, large = two_sizes(exp)
    lines = [f"## Tables ({small} niches in place of the paper's 20,000, {large} for its 40,000)\n"]
    claims, presets = claim_tables(exp, small, large)
    lines += claims
    lines.append("### The scale that would decide the comparisons between sizes\n")
    lines += deciding_table(exp, presets, small, large)[0]
    lines.append("### The maps over their budget\n")
    lines += progress_table(exp, small, large)
    lines.append("## Cost\n")
    lines += cost_table(exp)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
