#!/usr/bin/env python3
"""A PyBullet reimplementation of the paper's hexapod simulator, for measuring gaitmap against.

Written for this project from ../shared/spec/hexapod.md: the paper's robot (its own URDF and
meshes, which tools/reference/fetch_paper_robot.sh fetches), the trajectory controller, PyBullet position control at
240 Hz, and the damaged-robot rules (failed legs reset to (0, +90, -150) deg and never commanded,
so they stay under PyBullet's default joint motor). A measuring tool only: nothing in the
project's build, tests or CI runs it.

    python3 tools/reference/hexapod_reference.py                       # undamaged tripod, JSON
    python3 tools/reference/hexapod_reference.py --failed-legs 4 --trace ref.csv
    python3 tools/reference/hexapod_reference.py --all-damage           # S0 and the 21 cases
    python3 tools/reference/hexapod_reference.py --time 5               # seconds per evaluation

The trace CSV has the columns of `gaitmap-adapt eval --trace`, so the two line up step by step.
"""

import argparse
import json
import math
import os
import sys
import time

import numpy as np
import pybullet
import pybullet_data

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import paper_robot  # noqa: E402

DT = 1.0 / 240.0
SAMPLES = 240
CRAB = -math.pi / 6
L1, L2, L3 = 0.05317, 0.10188, 0.14735
LOCKED = (0.0, math.pi / 2, math.radians(-150.0))
SCENARIOS = {
    "S0": [[]],
    "S1": [[1], [2], [3], [4], [5], [6]],
    "S2": [[1, 4], [2, 5], [3, 6]],
    "S3": [[1, 3], [2, 4], [3, 5], [4, 6], [5, 1], [6, 2]],
    "S4": [[1, 2], [2, 3], [3, 4], [4, 5], [5, 6], [6, 1]],
}
TRIPOD = [0.7, 0.6] + sum(
    ([0.5, 0.5, (0.05 - 0.01) / 0.19, 0.5 if leg % 2 == 1 else 0.0, 0.5] for leg in range(1, 7)),
    [],
)


def decode(genes):
    """Genes in [0, 1] to (h, v, per-leg (r, theta, s, phi, beta)), spec 2.1."""
    g = np.asarray(genes, dtype=float)
    lo = np.array([0.0, -1.745, 0.01, 0.0, 0.0])
    hi = np.array([0.3, 1.745, 0.2, 1.0, 1.0])
    return g[0] * 0.2, g[1] * 0.5, g[2:].reshape(6, 5) * (hi - lo) + lo


def ik(p):
    x, y, z = p
    t1 = math.atan2(y, x)
    d = math.hypot(x - L1 * math.cos(t1), y - L1 * math.sin(t1))
    c3 = (d * d + z * z - L2 * L2 - L3 * L3) / (2 * L2 * L3)
    s3 = -math.sqrt(max(1 - c3 * c3, 0.0))
    t3 = math.atan2(s3, c3)
    t2 = math.atan2(z, d) - math.atan2(L3 * s3, L2 + L3 * c3)
    return t1, t2, t3


def fk(t1, t2, t3):
    reach = L1 + L2 * math.cos(t2) + L3 * math.cos(t2 + t3)
    return math.cos(t1) * reach, math.sin(t1) * reach, L2 * math.sin(t2) + L3 * math.sin(t2 + t3)


def leg_table(leg, h, v, params):
    """240 joint-angle samples of one leg (spec 2.2); raises ValueError when infeasible."""
    r, theta, s, phi, beta = params
    psi = (leg - 1) * math.pi / 3
    stride = v * beta
    ground = -h + 0.014
    mid = np.array([r * math.cos(theta), r * math.sin(theta), ground + s])
    u = np.array([math.cos(CRAB - psi), math.sin(CRAB - psi), 0.0])
    foot = np.array([mid[0], mid[1], ground])
    a, b = foot + stride / 2 * u, foot - stride / 2 * u
    ns, nw = int(round(SAMPLES * beta)), int(round(SAMPLES * (1 - beta)))
    if nw == 0 or ns + nw != SAMPLES:
        raise ValueError(f"leg {leg}: duty factor leaves no swing")
    points = [a + (b - a) * (k / (ns - 1) if ns > 1 else 0.0) for k in range(ns)]
    tf = nw * DT
    dv, de = mid - b, a - b
    a3 = 2 / tf**3 * (32 * dv - 11 * de)
    a4 = -3 / tf**4 * (64 * dv - 27 * de)
    a5 = 3 / tf**5 * (64 * dv - 30 * de)
    a6 = -32 / tf**6 * (2 * dv - de)
    for k in range(nw):
        t = k * tf / (nw - 1) if nw > 1 else 0.0
        points.append(b + a3 * t**3 + a4 * t**4 + a5 * t**5 + a6 * t**6)
    shift = int(round(SAMPLES * phi))
    points = points[-shift:] + points[:-shift] if shift % SAMPLES else points
    table = []
    for k, p in enumerate(points):
        q = ik(p)
        back = fk(*q)
        if not all(abs(x - y) <= 1e-8 + 1e-5 * abs(y) for x, y in zip(back, p)):
            raise ValueError(f"leg {leg} sample {k}: out of reach")
        table.append(q)
    return table


def load_robot(client, urdf, height, package_root):
    client.setAdditionalSearchPath(pybullet_data.getDataPath())
    ground = client.loadURDF("plane.urdf")
    client.changeDynamics(ground, -1, lateralFriction=0.7)
    client.setAdditionalSearchPath(package_root)
    orientation = client.getQuaternionFromEuler([0, 0, -CRAB])
    flags = pybullet.URDF_USE_INERTIA_FROM_FILE | pybullet.URDF_USE_SELF_COLLISION
    robot = client.loadURDF(urdf, [0, 0, height], orientation, flags=flags)
    joints = {}
    for j in range(client.getNumJoints(robot)):
        info = client.getJointInfo(robot, j)
        _, leg, kind = info[1].decode().split("_")
        joints[(int(leg), int(kind))] = (j, info[8], info[9], info[10], info[11])
    for leg in range(1, 7):
        client.changeDynamics(robot, joints[(leg, 3)][0], lateralFriction=0.7)
        client.setCollisionFilterPair(robot, robot, -1, joints[(leg, 2)][0], 0)
    return ground, robot, joints


def evaluate(urdf, package_root, genes, failed, duration, collisions, trace=None):
    client = pybullet.connect(pybullet.DIRECT)
    try:
        return run(client, urdf, package_root, genes, failed, duration, collisions, trace)
    finally:
        pybullet.disconnect(client)


class Client:
    """pybullet calls bound to one physics client."""

    def __init__(self, cid):
        self.cid = cid

    def __getattr__(self, name):
        fn = getattr(pybullet, name)
        return lambda *a, **k: fn(*a, physicsClientId=self.cid, **k)


def run(cid, urdf, package_root, genes, failed, duration, collisions, trace):
    c = Client(cid)
    c.setGravity(0, 0, -9.81)
    c.setTimeStep(DT)
    h, v, legs = decode(genes)
    tables = {leg: leg_table(leg, h, v, legs[leg - 1]) for leg in range(1, 7)}
    ground, robot, joints = load_robot(c, urdf, h, package_root)
    for (leg, kind), (j, *_rest) in joints.items():
        if leg in failed:
            c.resetJointState(robot, j, LOCKED[kind - 1])
        else:
            c.resetJointState(robot, j, tables[leg][0][kind - 1])
            c.setJointMotorControl2(robot, j, pybullet.VELOCITY_CONTROL, force=0.1)
    tibias = {joints[(leg, 3)][0]: leg for leg in range(1, 7)}
    steps = int(round(duration / DT))
    contact = np.zeros(6)
    lowest = {leg: [math.inf] * 3 for leg in failed}
    highest = {leg: [-math.inf] * 3 for leg in failed}
    reason = "completed"
    stopped_by = None
    for n in range(steps):
        k = n % SAMPLES
        targets = {}
        for (leg, kind), (j, lo, hi, effort, vmax) in joints.items():
            target = LOCKED[kind - 1] if leg in failed else tables[leg][k][kind - 1]
            targets[(leg, kind)] = target
            if leg in failed:
                continue
            target = min(max(lo, target), hi)
            c.setJointMotorControl2(
                robot, j, pybullet.POSITION_CONTROL, targetPosition=target, force=effort,
                maxVelocity=vmax,
            )
        if collisions and n > 0:
            points = c.getContactPoints(robot, robot)
            if points:
                reason = f"robot collision at step {n}"
                stopped_by = closest(points, joints)
                break
            points = [p for p in c.getContactPoints(robot, ground) if p[3] not in tibias]
            if points:
                reason = f"body-ground contact at step {n}"
                stopped_by = closest(points, joints, ground=True)
                break
        c.stepSimulation()
        feet = [False] * 6
        for p in c.getContactPoints(robot, ground):
            if p[3] in tibias:
                feet[tibias[p[3]] - 1] = True
        contact += feet
        if not failed and trace is None:
            continue  # nothing more to read: keep the timed loop as lean as the paper's
        angles = {key: c.getJointState(robot, j)[0] for key, (j, *_r) in joints.items()}
        for leg in failed:
            for kind in range(3):
                q = angles[(leg, kind + 1)]
                lowest[leg][kind] = min(lowest[leg][kind], q)
                highest[leg][kind] = max(highest[leg][kind], q)
        if trace is not None:
            pos, orn = c.getBasePositionAndOrientation(robot)
            rpy = c.getEulerFromQuaternion(orn)
            row = [n, (n + 1) * DT, *pos, *rpy]
            row += [angles[(leg, kind)] for leg in range(1, 7) for kind in (1, 2, 3)]
            row += [targets[(leg, kind)] for leg in range(1, 7) for kind in (1, 2, 3)]
            trace.write(f"{row[0]}," + ",".join(f"{x:.6f}" for x in row[1:]))
            trace.write("," + ",".join(str(int(f)) for f in feet) + "\n")
    pos, orn = c.getBasePositionAndOrientation(robot)
    yaw = c.getEulerFromQuaternion(orn)[2] + CRAB
    performance = pos[0] if reason == "completed" else 0.0
    return {
        "failed_legs": sorted(failed),
        "speed_m_per_s": performance / duration,
        "performance_m": performance,
        "y_m": pos[1],
        "yaw_change_rad": yaw,
        "descriptor": (contact / steps).round(4).tolist() if reason == "completed" else [0] * 6,
        "termination": reason,
        # The contact that stopped a map-building run: the two parts and the separation of
        # its closest point, m (negative: overlapping).
        "contact": stopped_by,
        "locked_drift_deg": {
            str(leg): [
                [round(math.degrees(lowest[leg][k]), 2), round(math.degrees(highest[leg][k]), 2)]
                for k in range(3)
            ]
            for leg in sorted(failed)
        },
    }


def link_name(link, joints):
    """The project's name of a robot link index (the base is -1)."""
    if link == -1:
        return "the body"
    kinds = {1: "coxa", 2: "femur", 3: "tibia"}
    for (leg, kind), (j, *_rest) in joints.items():
        if j == link:
            return f"the {kinds[kind]} of leg {leg}"
    raise ValueError(f"no joint has link index {link}")


def closest(points, joints, ground=False):
    """The parts and the separation of the closest of these contact points."""
    p = min(points, key=lambda p: p[8])
    other = "the ground" if ground else link_name(p[4], joints)
    return {"parts": [link_name(p[3], joints), other], "separation_m": p[8]}


def trace_header():
    cols = ["step", "time_s", "x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad"]
    for prefix in ("q", "target"):
        cols += [f"{prefix}_{k}_{leg}_rad" for leg in range(1, 7) for k in ("coxa", "femur", "tibia")]
    cols += [f"foot_{leg}" for leg in range(1, 7)]
    return ",".join(cols) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    paper_robot.add_argument(ap)
    ap.add_argument("--genome", help="32 comma-separated genes (default: the tripod)")
    ap.add_argument("--failed-legs", default="", help="e.g. 1,4")
    ap.add_argument("--all-damage", action="store_true", help="S0 and the 21 damaged cases")
    ap.add_argument("--duration", type=float, default=5.0)
    ap.add_argument("--collisions", action="store_true", help="map-building early stops")
    ap.add_argument("--trace", help="write a per-step CSV trace here")
    ap.add_argument(
        "--time", type=int, metavar="N",
        help="time N map-building evaluations (collision checks on, as the paper's), print s each",
    )
    args = ap.parse_args()
    robot = paper_robot.checked(args.paper_robot)
    urdf = os.path.join(robot, paper_robot.URDF)
    genes = [float(g) for g in args.genome.split(",")] if args.genome else TRIPOD
    failed = [int(x) for x in args.failed_legs.split(",") if x.strip()]
    if args.time:
        start = time.perf_counter()
        for _ in range(args.time):
            evaluate(urdf, robot, genes, failed, args.duration, not failed)
        per = (time.perf_counter() - start) / args.time
        print(json.dumps({"seconds_per_evaluation": per, "evaluations": args.time}))
        return
    if args.all_damage:
        for name, cases in SCENARIOS.items():
            for legs in cases:
                result = evaluate(urdf, robot, genes, legs, args.duration, False)
                result["scenario"] = name
                print(json.dumps(result), flush=True)
        return
    out = None
    if args.trace:
        out = open(args.trace, "w")
        out.write(trace_header())
    try:
        result = evaluate(urdf, robot, genes, failed, args.duration, args.collisions, out)
    finally:
        if out:
            out.close()
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
