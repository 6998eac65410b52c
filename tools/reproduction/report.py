#!/usr/bin/env python3
"""The tables of an adaptation experiment: Parts B and C of REPRODUCTION.md (through adaptation_parts.py), and
any experiment directory that tools/reproduction/run.sh or the gaitmap-experiments commands
left behind.

    python3 tools/reproduction/report.py reproduction > tables.md

Reads maps/*/log.dat and maps/*/progress.jsonl (costs), quality.csv, adaptation*/records.jsonl
and stats*.csv, and prints Markdown: the regime the maps ran in, one table per claim of the
paper with its published numbers beside ours, the spread between maps and the scale that would
decide what is left open, and the cost of the run. The map is the unit of every comparison
between the sizes (one value a map, Welch's t-test); the adapted gait is set against the tripod
case by case (a paired test); the p-values of these tests are Holm-corrected as one family.
The pooled tests of `gaitmap-experiments stats` (every run a value, as the paper tests) stand
beside them for comparison with the paper's. Standard library only.
"""

import csv
import math
import statistics
import sys
from pathlib import Path

import paper_maps
import progress
import stats as tests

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
PAPER_P = {
    "adapted vs tripod, S1-S4": "< 4e-23 (both sizes)",
    "speed S1-S3": "< 9e-17 (20k faster)",
    "trials S4": "< 4e-7 (40k fewer)",
    "global performance": "< 3e-18 (20k higher)",
}


# The damage combinations of each scenario (21 in all), for weighting the paper's scenario means
# by case as ours are weighted.
COMBINATIONS = {"S1": 6, "S2": 3, "S3": 6, "S4": 6}
# The paper's budget a map (16,737 batches of 2,390) and its niches a size.
PAPER_BUDGET = 40_001_430
PAPER_NICHES = {"small": 20000, "large": 40000}
PAPER_LOGS = Path(paper_maps.DATA) / "paper_logs.tsv"


def mean(values):
    return sum(values) / len(values) if values else float("nan")


def sd(values):
    if len(values) < 2:
        return float("nan")
    m = mean(values)
    return math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1))


def pooled_sd(groups):
    """The standard deviation pooled over the groups that have one (two values or more), each
    weighted by its values less one, and its degrees of freedom (their sum): with equal groups,
    the root of the mean variance; with a group of one value, the others' alone. NaN (and 0)
    when no group has two values."""
    spread = [(len(g) - 1, sd(g)) for g in groups if len(g) >= 2]
    freedom = sum(df for df, _ in spread)
    if not freedom:
        return float("nan"), 0
    return math.sqrt(sum(df * s * s for df, s in spread) / freedom), freedom


def sd_low_end(spread, freedom, level=0.95):
    """The low end of the two-sided `level` interval of a standard deviation estimated with
    `freedom` degrees of freedom (from the chi-square distribution): the least spread between
    maps that the maps seen leave plausible, and so the fewest maps a plan could count on."""
    return spread * math.sqrt(freedom / tests.chi2_quantile(1 - (1 - level) / 2, freedom))


def fmt(value, digits=3, sign=""):
    """A number with `digits` decimals (`sign` "+" to show it always), "-" for none or NaN."""
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:{sign}.{digits}f}"


def span(values, render):
    """"min-max" of some values as `render` writes them, or the one value where both read the
    same (a size with one map)."""
    low, high = render(min(values)), render(max(values))
    return low if low == high else f"{low}-{high}"


def spread_cell(values, digits=3):
    """"mean (min-max)" of some values, the value alone where they all read the same (one map),
    "-" for none (a size with no finished map yet)."""
    if not values:
        return "-"
    middle, ends = fmt(mean(values), digits), span(values, lambda v: fmt(v, digits))
    return middle if ends == middle else f"{middle} ({ends})"


fmt_p = paper_maps.fmt_p


def weighted(scenario_means, scenarios):
    """A mean over the combinations of `scenarios` from per-scenario means."""
    n = sum(COMBINATIONS[s] for s in scenarios)
    return sum(scenario_means[s] * COMBINATIONS[s] for s in scenarios) / n


def read_records(path):
    return progress.read_jsonl(path) if path.exists() else []


def read_stats(path):
    if not path.exists():
        return []
    with path.open() as f:
        return list(csv.DictReader(f))


def find_stat(stats, what, scenario, a, b):
    """A p-value of `gaitmap-experiments stats` (its tests pool every run, as the paper's)."""
    for row in stats:
        if (row["what"], row["scenario"], row["group_a"], row["group_b"]) == (what, scenario, a, b):
            try:
                return float(row["p"])
            except (TypeError, ValueError):
                return None
    return None


def tripod_speed(record):
    # The paper's tables clip a tripod that drifts backwards at 0.
    return max(record["speed_m_per_s"], 0.0)


def legs_named(failed):
    """"1" -> "leg 1", "3,5" -> "legs 3 and 5"."""
    legs = failed.split(",")
    return f"leg {legs[0]}" if len(legs) == 1 else f"legs {', '.join(legs[:-1])} and {legs[-1]}"


def per_map(records, scenarios, value=lambda r: r["speed_m_per_s"]):
    """Each map's mean of `value` over its adapted runs in `scenarios`, by map name (a map whose
    every value is None has none)."""
    by = {}
    for r in records:
        if r["kind"] == "adapted" and r["scenario"] in scenarios:
            v = value(r)
            if v is not None:
                by.setdefault(r["map"], []).append(v)
    return {name: mean(v) for name, v in by.items()}


def adapted_s1_s3(records):
    """Each map's mean adapted speed over the combinations of S1-S3, by map name."""
    return per_map(records, ("S1", "S2", "S3"))


def kept_from_intact(best):
    """A record's adapted speed over its map's best intact gait (None for a map whose best gait
    does not walk)."""
    return lambda r: r["speed_m_per_s"] / best[r["map"]] if best[r["map"]] > 0 else None


def read_quality(exp):
    with (exp / "quality.csv").open() as f:
        return list(csv.DictReader(f))


def best_speed(row):
    """A quality.csv row's best speed in m/s (global performance is it over 0.5 m/s)."""
    return float(row["global_performance"]) * 0.5


def two_sizes(exp, design=None):
    """The two map sizes the report compares, smaller first: those of the quality table, or
    the experiment's `design` (a pair), of which a size may have no finished map yet."""
    sizes = sorted({int(r["size"]) for r in read_quality(exp)})
    if design is not None:
        if not set(sizes) <= set(design):
            sys.exit(f"error: {exp}/quality.csv has sizes {sizes}: the experiment has {list(design)}")
        return sorted(design)
    if len(sizes) != 2:
        sys.exit(f"error: {exp}/quality.csv has sizes {sizes}: the report compares exactly two")
    return sizes


def by_size(values, rows, size):
    """The values of the maps of one size, in the quality table's order."""
    return [values[r["map"]] for r in rows if int(r["size"]) == size and r["map"] in values]


# Each quality measure: its value in a quality.csv row, the paper's for its 20k and 40k maps
# after 40 M evaluations (None where the paper gives none), and the digits to show.
QUALITY = {
    "coverage": (lambda r: float(r["coverage"]), (0.90, 0.89), 3),
    "max speed (m/s)": (best_speed, (0.501, 0.445), 3),
    "global reliability": (lambda r: float(r["global_reliability"]), (0.81, 0.79), 3),
    "precision": (lambda r: float(r["precision"]), (0.84, 0.81), 3),
    "QD-score (m)": (lambda r: float(r["qd_score"]), (None, None), 0),
}


class Family:
    """The tests of one report, Holm-corrected together: each is added under a key before any
    table is written, and a table asks for its raw and corrected p."""

    def __init__(self):
        self.keys, self.raw = [], []

    def add(self, key, p):
        self.keys.append(key)
        self.raw.append(p)

    def p(self, key):
        return self.raw[self.keys.index(key)]

    def holm(self, key):
        return tests.holm(self.raw)[self.keys.index(key)]

    def cell(self, key):
        """"p (Holm)" of a test."""
        return f"{fmt_p(self.p(key))} ({fmt_p(self.holm(key))})"

    def __len__(self):
        """The tests that could be run (a size with fewer than two maps has no spread to test)."""
        return sum(p is not None for p in self.raw)


def paired_by_case(records, size):
    """For every damage combination, the mean adapted speed of the size's maps minus the
    tripod's speed under it."""
    tripod = {r["failed_legs"]: tripod_speed(r) for r in records if r["kind"] == "tripod"}
    cases = {}
    for r in records:
        if r["kind"] == "adapted" and r["niches"] == size and r["scenario"] in DAMAGED:
            cases.setdefault(r["failed_legs"], []).append(r["speed_m_per_s"])
    return [mean(v) - tripod[legs] for legs, v in sorted(cases.items())]


def size_tests(rows, presets, small, large):
    """Every test of the report, in one Holm family: per preset the adapted speed against the
    tripod (paired by case, per size), and between the sizes (one value a map, Welch) the
    adapted speed per scenario and over S1-S3, the speed kept from the intact gait, the trials
    in S4; then the quality measures."""
    family = Family()
    best = {r["map"]: best_speed(r) for r in rows}
    for preset, records in presets:
        for size in (small, large):
            family.add((preset, "tripod", size), tests.paired_t(paired_by_case(records, size))[2])
        for sc in DAMAGED + ["S1-S3"]:
            scs = ["S1", "S2", "S3"] if sc == "S1-S3" else [sc]
            values = per_map(records, scs)
            family.add((preset, "speed", sc),
                       tests.welch(by_size(values, rows, small), by_size(values, rows, large))[2])
        for sc in DAMAGED:
            values = per_map(records, [sc], kept_from_intact(best))
            family.add((preset, "kept", sc),
                       tests.welch(by_size(values, rows, small), by_size(values, rows, large))[2])
        values = per_map(records, ["S4"], lambda r: r["trials"])
        family.add((preset, "trials", "S4"),
                   tests.welch(by_size(values, rows, small), by_size(values, rows, large))[2])
    for name, (get, _, _) in QUALITY.items():
        values = {r["map"]: get(r) for r in rows}
        family.add(("quality", name),
                   tests.welch(by_size(values, rows, small), by_size(values, rows, large))[2])
    return family


def regime_table(exp, rows, presets, small, large):
    """The regime the maps ran in beside the paper's: where the random phase ends and what
    share of the budget it takes, the offspring evaluations a niche, the best intact gait
    against the intact tripod."""
    tripod = next((tripod_speed(r) for _, records in presets for r in records
                   if r["kind"] == "tripod" and r["scenario"] == "S0"), None)
    out = ["| maps | niches | evaluations a map | the random phase ends (evaluations) | "
           "its share of the budget | offspring evaluations a niche | best intact gait (m/s) |",
           "|---|---|---|---|---|---|---|"]
    below = {}
    for size in (small, large):
        ends, budgets, offspring = [], [], []
        for r in rows:
            if int(r["size"]) != size:
                continue
            log = paper_maps.read_log(exp / "maps" / r["map"] / "log.dat")
            end = paper_maps.random_phase_end(log, size)
            budget = log[-1][0]
            ends.append(log[end][0] if end is not None else budget)
            budgets.append(budget)
            offspring.append((budget - ends[-1]) / size)
        best = [best_speed(r) for r in rows if int(r["size"]) == size]
        if not best:
            out.append(f"| here, no map finished yet | {size:,} | - | - | - | - | - |")
            continue
        below[size] = (sum(b < tripod for b in best) if tripod else None, len(best))
        shares = [e / b * 100 for e, b in zip(ends, budgets)]
        out.append(f"| here, {len(best)} map{'' if len(best) == 1 else 's'} | {size:,} | {max(budgets):,} | "
                   f"{span(ends, '{:,}'.format)} | {span(shares, '{:.0f}'.format)} % | "
                   f"{mean(offspring):,.0f} | {span(best, '{:.3f}'.format)} |")
    if PAPER_LOGS.exists():
        logs = paper_maps.read_paper_logs(PAPER_LOGS)
        for key, label in (("small", "20k"), ("large", "40k")):
            niches = PAPER_NICHES[key]
            ends = [rows_[i][0] for rows_ in logs.get(niches, {}).values()
                    if (i := paper_maps.random_phase_end(rows_, niches)) is not None]
            if not ends:
                continue
            median = statistics.median(ends)
            out.append(f"| the paper's {label}, its {len(ends)} published logs | {niches:,} | "
                       f"{PAPER_BUDGET:,} | {min(ends):,}-{max(ends):,} | "
                       f"{min(ends) / PAPER_BUDGET * 100:.1f}-{max(ends) / PAPER_BUDGET * 100:.1f} % | "
                       f"{(PAPER_BUDGET - median) / niches:,.0f} | "
                       f"{QUALITY['max speed (m/s)'][1][0 if key == 'small' else 1]:.3f} (its mean) |")
    out.append("")
    if tripod is not None:
        counts = "; ".join(f"{size} niches {n} of {m}" for size, (n, m) in below.items())
        out.append(f"The intact tripod walks {tripod:.3f} m/s. Maps whose best intact gait is "
                   f"below it: {counts}; the paper's maps are far above it. Offspring evaluations "
                   f"a niche: the budget after the random phase over the niches (the paper's from "
                   f"its logs' median random phase).")
        out.append("")
    return out


def claim_tables(exp, small, large):
    """The regime, the tables of the paper's four claims, the speed kept from the intact gait
    and the per-map table, from an experiment directory; returns the lines and each M-BOA
    preset's records."""
    rows = read_quality(exp)
    presets = []
    for preset, suffix in (("mailer2021", ""), ("cully2015", "-cully2015")):
        records = read_records(exp / f"adaptation{suffix}" / "records.jsonl")
        if records:
            presets.append((preset, records, read_stats(exp / f"stats{suffix}.csv")))
    family = size_tests(rows, [(p, r) for p, r, _ in presets], small, large)
    lines = ["### The regime of these maps\n"]
    lines += regime_table(exp, rows, [(p, r) for p, r, _ in presets], small, large)
    lines.append(f"Every p-value in brackets below is Holm's correction over the {len(family)} "
                 f"tests of this part (the adapted gait against the tripod, and the comparisons "
                 f"between the sizes, for both presets, and the quality measures).")
    lines.append("")
    for preset, records, stats in presets:
        lines += adaptation_tables(records, stats, family, rows, small, large, preset)
    lines += quality_table(exp, rows, family, small, large)
    lines.append("### Per map\n")
    lines += per_map_table(exp, [(p, r) for p, r, _ in presets])
    return lines, [(p, r) for p, r, _ in presets]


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
            parts.append(f"S1-S3 adapted {fmt(sd(by_size(speeds, rows, size)))} ({name})")
        spreads.append(f"{size} niches {', '.join(parts)}")
    out.append(f"Standard deviation between the maps of a size, m/s: {'; '.join(spreads)}.")
    out.append("")
    return out


# The paper's differences between its sizes, relative to its larger maps: S1-S3 adapted speed
# weighted by case as ours is (20k 0.459 against 40k 0.394 m/s) and best speed (0.501 against
# 0.445).
PAPER_RELATIVE = {
    "S1-S3": (weighted(PAPER_SPEED["small"], ["S1", "S2", "S3"])
              / weighted(PAPER_SPEED["large"], ["S1", "S2", "S3"]) - 1.0),
    "best speed": QUALITY["max speed (m/s)"][1][0] / QUALITY["max speed (m/s)"][1][1] - 1.0,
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
    Returns the lines, the largest count for the paper's difference (0 if none is known), and
    the largest if the spread is at the low end of its 95 % interval."""
    rows = read_quality(exp)
    measures = [("best intact gait", "best speed",
                 {r["map"]: best_speed(r) for r in rows})]
    measures += [(f"S1-S3 adapted speed, {name}", "S1-S3", adapted_s1_s3(records))
                 for name, records in presets]
    out = ["| measure, one value a map | maps a size here | sd between maps | difference seen | "
           "the paper's difference | that difference here | maps a size to find it | "
           "the same at the low end of the sd's 95 % interval | "
           "maps a size to find the one seen |", "|---|---|---|---|---|---|---|---|---|"]
    most = fewest = 0
    for label, paper, values in measures:
        of = [by_size(values, rows, size) for size in (small, large)]
        spread, freedom = pooled_sd(of)
        seen = mean(of[0]) - mean(of[1])
        paper_here = PAPER_RELATIVE[paper] * mean(of[1])
        # A size with one map (or none that varies) has no spread to plan from.
        known = math.isfinite(spread) and spread > 0
        needed = maps_needed(spread, paper_here) if known else None
        least = maps_needed(sd_low_end(spread, freedom), paper_here) if known else None
        most, fewest = max(most, needed or 0), max(fewest, least or 0)
        counts = (str(len(of[0])) if len(of[0]) == len(of[1])
                  else f"{len(of[0])} ({small}), {len(of[1])} ({large})")
        out.append(f"| {label} | {counts} | {fmt(spread)} | {fmt(seen, sign='+')} m/s | "
                   f"{PAPER_RELATIVE[paper] * 100:+.0f} % | {fmt(paper_here, sign='+')} m/s | "
                   f"{needed or '-'} | {least or '-'} | {beyond(maps_needed(spread, seen)) if known and seen else '-'} |")
    out.append("")
    out.append("(An 80 %-power estimate: the maps a size that a two-sided t-test between the "
               "sizes, one value a map, at p < 0.05 needs to find the difference 4 times in 5, "
               "if the spread between maps is what these few maps show (the sd pooled over the "
               "sizes that have two maps or more, each weighted by its maps less one; from few "
               "maps the sd, and so the count, is itself uncertain: the column before the last is "
               "the count if the true sd is as small as the low end of its 95 % interval, from the "
               "chi-square distribution with the pooled degrees of freedom). Differences: the "
               "smaller size minus the larger; the paper's relative to its 40k maps, applied to "
               "our larger maps.)")
    out.append("")
    return out, most, fewest


def adaptation_tables(records, stats, family, rows, small, large, preset):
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
            cells.append(spread_cell(v))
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
    counts = ", ".join(f"{size} niches {better} of {n}" for size, (better, n) in wins.items() if n)
    out.append(f"Cases where the adapted gait is faster than the tripod under the same damage: "
               f"{counts}.")
    losses = [f"{r['map']} with {legs_named(r['failed_legs'])} failed ({fmt(r['speed_m_per_s'])} "
              f"against {fmt(tripod_speed(tripod[r['failed_legs']]))} m/s)"
              for r in adapted if r["scenario"] in DAMAGED
              and r["speed_m_per_s"] <= tripod_speed(tripod[r["failed_legs"]])]
    out.append(f"Not faster: {'; '.join(losses) if losses else 'none'}.")
    out.append("")
    out.append("| adapted against the tripod, S1-S4 | mean difference by case (m/s) | "
               "cases where the size's mean is faster | paired t-test p (Holm) | sign test p | "
               "Welch p, every run pooled |")
    out.append("|---|---|---|---|---|---|")
    for size in (small, large):
        d = paired_by_case(records, size)
        faster = sum(x > 0 for x in d)
        pooled = find_stat(stats, "speed (m/s)", "S1-S4", f"adapted {size}", "tripod")
        sign_p = tests.binomial_two_sided(faster, len(d)) if d else None
        out.append(f"| {size} niches | {fmt(mean(d), sign='+')} | {faster} of {len(d)} | "
                   f"{family.cell((preset, 'tripod', size))} | {fmt_p(sign_p)} | {fmt_p(pooled)} |")
    out.append("")
    out.append(f"(Paired by damage combination: each case's adapted speed is the mean over the "
               f"size's maps, against the one tripod walk under that damage. The paper's "
               f"p {PAPER_P['adapted vs tripod, S1-S4']} is Welch's test over its runs pooled, "
               f"20 maps x 21 combinations a size: another n and another test, so it shows the "
               f"direction to compare, not a strength of evidence.)")
    out.append("")

    out.append("**Claim 2: the trials needed grow with the damage** (mean trials over the runs; sd in brackets)\n")
    out.append(f"| scenario | {small} niches | {large} niches | paper 20k | paper 40k | "
               f"stopped at the trial limit ({small} / {large}) | stopped on a niche already "
               f"tried ({small} / {large}) |")
    out.append("|---|---|---|---|---|---|---|")
    above = []
    for sc in SCENARIOS:
        cells, limits, tried, means = [], [], [], []
        for size in (small, large):
            runs = by.get((size, sc), [])
            v = [r["trials"] for r in runs]
            means.append(mean(v))
            cells.append(f"{fmt(mean(v), 1)} ({fmt(sd(v), 1)})")
            limits.append(str(sum(r["stop"] == "trial-limit" for r in runs)))
            tried.append(str(sum(r["stop"] == "already-tried" for r in runs)))
        paper = [PAPER_TRIALS[k].get(sc) for k in ("small", "large")]
        if None not in paper and all(m > p for m, p in zip(means, paper)):
            above.append(f"{sc} ({means[0]:.2f} and {means[1]:.2f} against {paper[0]} and {paper[1]})")
        out.append(f"| {sc} | {cells[0]} | {cells[1]} | "
                   + " | ".join(fmt(p, 1) if p is not None else "-" for p in paper)
                   + f" | {' / '.join(limits)} | {' / '.join(tried)} |")
    pooled = find_stat(stats, "trials", "S4", str(small), str(large))
    out.append("")
    out.append(f"Trials in S4 between the sizes, one value a map (its mean over S4's combinations), "
               f"Welch's t-test: p = {family.cell((preset, 'trials', 'S4'))}; every run pooled: "
               f"p = {fmt_p(pooled)} (the paper, pooled: p {PAPER_P['trials S4']}). "
               f"More trials than the paper's at both sizes: {'; '.join(above) if above else 'none'}.")
    out.append("")

    out.append(f"**Claim 3: the smaller map adapts to faster gaits** (mean speed in m/s over the "
               f"runs; p of Welch's t-test between the sizes, one value a map, Holm in brackets, "
               f"and with every run pooled)\n")
    out.append(f"| scenario | {small} niches | {large} niches | p, one value a map (Holm) | "
               f"p, every run pooled | paper 20k | paper 40k |")
    out.append("|---|---|---|---|---|---|---|")
    for sc in DAMAGED + ["S1-S3"]:
        scs = ["S1", "S2", "S3"] if sc == "S1-S3" else [sc]
        a = [r["speed_m_per_s"] for r in adapted if r["niches"] == small and r["scenario"] in scs]
        b = [r["speed_m_per_s"] for r in adapted if r["niches"] == large and r["scenario"] in scs]
        pooled = find_stat(stats, "speed (m/s)", sc, str(small), str(large))
        paper = [weighted(PAPER_SPEED[k], scs) for k in ("small", "large")]
        out.append(f"| {sc} | {fmt(mean(a))} | {fmt(mean(b))} | {family.cell((preset, 'speed', sc))} | "
                   f"{fmt_p(pooled)} | {fmt(paper[0])} | {fmt(paper[1])} |")
    out.append("")
    out.append(f"(S1-S3: the mean over its 15 combinations, the paper's weighted by case in the "
               f"same way; its text's 0.462 and 0.396 are the unweighted means of its scenario "
               f"means. The paper, pooled: p {PAPER_P['speed S1-S3']}.)")
    out.append("")

    best = {r["map"]: best_speed(r) for r in rows}
    out.append("**The speed kept from the intact gait** (each run's adapted speed over its map's "
               "best intact gait, mean over the runs; p of Welch's t-test between the sizes, one "
               "value a map, Holm in brackets; the paper's: its mean adapted speed over its maps' "
               "mean best speed)\n")
    out.append(f"| scenario | {small} niches | {large} niches | p, one value a map (Holm) | paper 20k | paper 40k |")
    out.append("|---|---|---|---|---|---|")
    kept = kept_from_intact(best)
    paper_best = QUALITY["max speed (m/s)"][1]
    for sc in DAMAGED:
        cells = [fmt(mean([k for r in by.get((size, sc), []) if (k := kept(r)) is not None]), 2) for size in (small, large)]
        out.append(f"| {sc} | {cells[0]} | {cells[1]} | {family.cell((preset, 'kept', sc))} | "
                   f"{PAPER_SPEED['small'][sc] / paper_best[0]:.2f} | "
                   f"{PAPER_SPEED['large'][sc] / paper_best[1]:.2f} |")
    out.append("")
    return out


def quality_table(exp, rows, family, small, large):
    out = ["**Claim 4: map quality** (mean over the maps of a size; min-max in brackets; p of "
           "Welch's t-test between the sizes, one value a map, Holm in brackets; the paper's "
           "after 40 M evaluations)\n"]
    out.append(f"| metric | {small} niches | {large} niches | p (Holm) | paper 20k | paper 40k |")
    out.append("|---|---|---|---|---|---|")
    for name, (get, paper, digits) in QUALITY.items():
        cells = []
        for size in (small, large):
            v = [get(r) for r in rows if int(r["size"]) == size]
            cells.append(spread_cell(v, digits))
        out.append(f"| {name} | {cells[0]} | {cells[1]} | {family.cell(('quality', name))} | "
                   + " | ".join(f"{p:g}" if p is not None else "-" for p in paper) + " |")
    out.append("")
    out.append(f"(The paper's p {PAPER_P['global performance']} for the best speed is over its 20 "
               f"maps a size. QD-score: the sum of the elites' performances, metres per 5 s; the "
               f"paper gives none.)")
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


def cost_table(exp):
    """Per map: the core-seconds its random genomes and its offspring cost, from the CPU time
    its progress.jsonl records (sessions with in-process workers only); maps without one
    (built before 2026-12-19) are named and left out."""
    out = ["| map | evaluations | random genomes timed | core-s each | offspring timed | core-s each |",
           "|---|---|---|---|---|---|"]
    total = [0.0, 0.0]
    missing = []
    for d in sorted((exp / "maps").iterdir(), key=lambda d: (int(d.name.split("-")[0]), d.name)):
        path = d / "progress.jsonl"
        if not path.exists():
            missing.append(d.name)
            continue
        records = progress.read_jsonl(path)
        random_cpu, random_n = progress.core_seconds(records, offspring=False)
        cpu, n = progress.core_seconds(records, offspring=True)
        total[0] += cpu
        total[1] += n
        each = lambda c, k: fmt(c / k, 4) if k else "-"
        out.append(f"| {d.name} | {records[-1]['evaluations']:,} | {random_n:,.0f} | "
                   f"{each(random_cpu, random_n)} | {n:,.0f} | {each(cpu, n)} |")
    if total[1]:
        per = total[0] / total[1]
        out.append(f"| all | | | | {total[1]:,.0f} | {per:.3f} |")
        out.append("")
        core_hours = 40 * PAPER_BUDGET * per / 3600
        out.append(f"At {per:.3f} core-seconds per offspring, the paper's 40 maps of "
                   f"{PAPER_BUDGET:,} evaluations would need about {core_hours:,.0f} core-hours.")
    out.append("")
    if missing:
        out.append(f"No progress.jsonl (built before 2026-12-19), so not timed: {', '.join(missing)}.")
        out.append("")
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
