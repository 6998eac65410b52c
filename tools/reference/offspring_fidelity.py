#!/usr/bin/env python3
"""Map-building fidelity: the same genomes in gaitmap and in the reference simulator, compared.

Takes genomes (one a line, comma-separated; `gaitmap-master offspring` breeds them from a map),
evaluates each in map-building mode with the reference (PyBullet, its collision rule) and with
`gaitmap-adapt batch`, and prints the confusion table of the outcome classes (infeasible /
collided / completed), the contacts behind every disagreement, and the agreement figures of
issue 24's goal (class, step, speed, duty factors).

    python3 tools/reference/offspring_fidelity.py offspring.csv --reference ref.jsonl
    python3 tools/reference/offspring_fidelity.py offspring.csv --reference ref.jsonl \\
        --fixture common/tests/data/offspring_reference.tsv --fixture-count 300

--reference caches the reference's outcomes (the slow part): computed and written when the file
is missing, read when it is there, so gaitmap's side can be rerun after a change in seconds.
--fixture writes genomes with the reference's outcomes in the format of the cargo test
`sim::offspring_fidelity`.
"""

import argparse
import json
import multiprocessing
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import hexapod_reference as ref  # noqa: E402
import paper_robot  # noqa: E402

ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
CLASSES = ("infeasible", "collided", "completed")


def read_genomes(path):
    genomes = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line and not line.startswith("#"):
                genomes.append([float(g) for g in line.strip("[]").split(",")])
    return genomes


def reference_outcome(job):
    """One genome in the reference, as the class, the step after which it stopped (the
    reference checks the previous step's contacts before stepping, so its step n is gaitmap's
    n - 1), the contact, speed and duty factors."""
    robot, genes = job
    urdf = os.path.join(robot, paper_robot.URDF)
    try:
        r = ref.evaluate(urdf, robot, genes, [], 5.0, True)
    except ValueError as why:
        return {"outcome": "infeasible", "step": None, "contact": None, "why": str(why),
                "speed_m_per_s": 0.0, "descriptor": [0.0] * 6}
    term = r["termination"]
    if term == "completed":
        outcome, step = "completed", None
    else:
        outcome, step = "collided", int(term.rsplit(" ", 1)[1]) - 1
    return {"outcome": outcome, "step": step, "contact": r["contact"],
            "speed_m_per_s": r["speed_m_per_s"], "descriptor": r["descriptor"]}


def reference_outcomes(genomes, cache, jobs, robot):
    if cache and os.path.exists(cache):
        with open(cache) as f:
            rows = [json.loads(line) for line in f if line.strip()]
        if len(rows) != len(genomes):
            sys.exit(f"{cache} holds {len(rows)} outcomes for {len(genomes)} genomes: delete it")
        return rows
    with multiprocessing.Pool(jobs) as pool:
        rows = []
        for i, row in enumerate(pool.imap(reference_outcome, [(robot, g) for g in genomes])):
            rows.append(row)
            if (i + 1) % 50 == 0:
                print(f"reference: {i + 1}/{len(genomes)}", file=sys.stderr, flush=True)
    if cache:
        tmp = cache + ".tmp"
        with open(tmp, "w") as f:
            f.writelines(json.dumps(r) + "\n" for r in rows)
        os.replace(tmp, cache)
    return rows


def gaitmap_outcomes(genomes_path, binary):
    with tempfile.NamedTemporaryFile(suffix=".jsonl") as out:
        subprocess.run([binary, "batch", genomes_path, "--out", out.name], check=True)
        with open(out.name) as f:
            return [json.loads(line) for line in f if line.strip()]


def share(hits, total):
    return f"{hits}/{total} ({100.0 * hits / total:.1f} %)" if total else "0/0"


def compare(ours, theirs):
    """Prints the table and the goal's figures; returns whether every goal is met."""
    n = len(ours)
    table = {(a, b): 0 for a in CLASSES + ("non-finite",) for b in CLASSES}
    for o, t in zip(ours, theirs):
        table[(o["outcome"], t["outcome"])] += 1
    print(f"{n} genomes; rows: gaitmap, columns: the reference")
    print(f"{'':>12}" + "".join(f"{c:>12}" for c in CLASSES))
    for a in CLASSES + ("non-finite",):
        print(f"{a:>12}" + "".join(f"{table[(a, b)]:>12}" for b in CLASSES))
    same = sum(table[(c, c)] for c in CLASSES)
    walks_here = table[("completed", "collided")]
    walks_there = table[("collided", "completed")]
    both_collided = [(o, t) for o, t in zip(ours, theirs)
                     if o["outcome"] == t["outcome"] == "collided"]
    both_walked = [(o, t) for o, t in zip(ours, theirs)
                   if o["outcome"] == t["outcome"] == "completed"]
    steps_close = sum(abs(o["step"] - t["step"]) <= 5 for o, t in both_collided)
    speeds_close = sum(abs(o["speed_m_per_s"] - t["speed_m_per_s"]) <= 0.03
                       for o, t in both_walked)
    duties_close = sum(max(abs(a - b) for a, b in zip(o["descriptor"], t["descriptor"])) <= 0.05
                       for o, t in both_walked)
    goals = [
        ("same class", same, n, 0.98),
        ("collided at the same step (+-5)", steps_close, len(both_collided), 0.95),
        ("speed within 0.03 m/s", speeds_close, len(both_walked), 0.99),
        ("every duty factor within 0.05", duties_close, len(both_walked), 0.95),
    ]
    met = True
    for name, hits, total, goal in goals:
        ok = total == 0 or hits >= goal * total
        met &= ok
        print(f"{name:<34} {share(hits, total):>22}  goal {100 * goal:.0f} %  "
              f"{'met' if ok else 'NOT met'}")
    bias = (walks_here - walks_there) / n
    ok = bias <= 0.005
    met &= ok
    print(f"{'completes here, collides there':<34} {share(walks_here, n):>22}  "
          f"the reverse {share(walks_there, n)}: {100 * bias:+.1f} points, "
          f"goal <= +0.5  {'met' if ok else 'NOT met'}")
    print("\ndisagreements (gaitmap | the reference):")
    for i, (o, t) in enumerate(zip(ours, theirs)):
        if o["outcome"] == t["outcome"]:
            continue
        contact = t.get("contact") or {}
        there = t["outcome"]
        if contact:
            there += (f" at step {t['step']}: {' / '.join(contact['parts'])}, "
                      f"separation {1000 * contact['separation_m']:+.2f} mm")
        here = o["termination"]
        print(f"  genome {i + 1}: {here} | {there}")
    return met


def write_fixture(path, genomes, theirs, count, command):
    """The first `count` genomes with the reference's outcomes, for `sim::offspring_fidelity`."""
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write("# Map-building outcomes of bred offspring in the reference simulator\n")
        f.write(f"# (tools/reference/hexapod_reference.py, PyBullet), written by:\n# {command}\n")
        f.write("# outcome\tstep\tspeed_m_per_s\tduty factors (6, comma-separated)\tgenome (32)\n")
        for genes, t in list(zip(genomes, theirs))[:count]:
            step = "-" if t["step"] is None else str(t["step"])
            duty = ",".join(f"{d:.4f}" for d in t["descriptor"])
            f.write(f"{t['outcome']}\t{step}\t{t['speed_m_per_s']:.6f}\t{duty}\t"
                    + ",".join(repr(g) for g in genes) + "\n")
    os.replace(tmp, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("genomes", help="one genome a line, comma-separated")
    ap.add_argument("--reference", help="cache of the reference's outcomes (JSON lines)")
    paper_robot.add_argument(ap)
    ap.add_argument("--gaitmap", default=os.path.join(ROOT, "target", "release", "gaitmap-adapt"),
                    help="the gaitmap-adapt binary")
    ap.add_argument("--jobs", type=int, default=os.cpu_count(), help="reference processes")
    ap.add_argument("--fixture", help="write the cargo test's fixture here")
    ap.add_argument("--fixture-count", type=int, default=300)
    args = ap.parse_args()
    genomes = read_genomes(args.genomes)
    theirs = reference_outcomes(genomes, args.reference, args.jobs, paper_robot.checked(args.paper_robot))
    if args.fixture:
        write_fixture(args.fixture, genomes, theirs, args.fixture_count, " ".join(sys.argv))
    ours = gaitmap_outcomes(args.genomes, args.gaitmap)
    if len(ours) != len(genomes):
        sys.exit(f"gaitmap gave {len(ours)} outcomes for {len(genomes)} genomes")
    sys.exit(0 if compare(ours, theirs) else 1)


if __name__ == "__main__":
    main()
