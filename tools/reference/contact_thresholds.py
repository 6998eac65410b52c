#!/usr/bin/env python3
"""Measures when the reference (PyBullet) starts reporting a contact, pair by pair.

The paper's map-building rule ends a walk on any contact point PyBullet reports, and PyBullet
reports points before the links touch. This script poses the paper's robot, moves one joint
(or the body's height) until a contact point of the pair appears, bisects to 1e-9 rad (or m),
and prints the separation PyBullet reports there, with the true separation of the two convex
hulls for the first pair (PyBullet's separations are the hulls' less 1 mm of margin on each).
gaitmap's map-building rule takes its distances from these figures (`sim::hulls`).

    python3 tools/reference/contact_thresholds.py

Needs pybullet, numpy and scipy.
"""

import argparse
import os
import sys

import numpy as np
import pybullet
import pybullet_data
from scipy.spatial import ConvexHull

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import paper_robot  # noqa: E402
from collision_hulls import stl_vertices  # noqa: E402


def hull_distance(a, b):
    """Separation of the convex hulls of two point sets (negative: they overlap)."""
    diff = (a[:, None, :] - b[None, :, :]).reshape(-1, 3)
    hull = ConvexHull(diff)
    offsets = hull.equations[:, 3]
    if (offsets <= 0).all():
        return max(offsets)  # the origin inside: minus the depth
    best = np.inf
    for simplex in hull.simplices:
        best = min(best, point_triangle_distance(np.zeros(3), *diff[simplex]))
    return best


def point_triangle_distance(p, a, b, c):
    """Distance from p to the triangle abc (by minimising over a fine barycentric grid, then
    refining around the best point)."""
    best, centre, span = np.inf, np.array([1 / 3, 1 / 3]), 1.0
    for _ in range(30):
        u, v = np.meshgrid(np.linspace(-span, span, 9), np.linspace(-span, span, 9))
        u, v = (u.ravel() + centre[0]).clip(0, 1), (v.ravel() + centre[1]).clip(0, 1)
        over = u + v > 1
        u[over], v[over] = u[over] / (u + v)[over], v[over] / (u + v)[over]
        points = a + np.outer(u, b - a) + np.outer(v, c - a)
        d = np.linalg.norm(points - p, axis=1)
        i = d.argmin()
        best, centre, span = d[i], np.array([u[i], v[i]]), span / 2
    return best


class Robot:
    """The paper's robot in a PyBullet world of its own, posed at will."""

    def __init__(self, folder):
        self.c = pybullet.connect(pybullet.DIRECT)
        pybullet.setAdditionalSearchPath(folder, physicsClientId=self.c)
        urdf = os.path.join(folder, paper_robot.URDF)
        flags = pybullet.URDF_USE_INERTIA_FROM_FILE | pybullet.URDF_USE_SELF_COLLISION
        self.id = pybullet.loadURDF(urdf, [0, 0, 0.5], flags=flags, physicsClientId=self.c)
        self.plane = pybullet.loadURDF(os.path.join(pybullet_data.getDataPath(), "plane.urdf"),
                                       physicsClientId=self.c)
        self.joints = {}
        for j in range(pybullet.getNumJoints(self.id, physicsClientId=self.c)):
            _, leg, kind = pybullet.getJointInfo(self.id, j, physicsClientId=self.c)[1].decode().split("_")
            self.joints[(int(leg), int(kind))] = j
        for leg in range(1, 7):
            pybullet.setCollisionFilterPair(self.id, self.id, -1, self.joints[(leg, 2)], 0,
                                            physicsClientId=self.c)

    def pose(self, angles, height=0.5):
        for key, j in self.joints.items():
            pybullet.resetJointState(self.id, j, angles.get(key, 0.0), physicsClientId=self.c)
        pybullet.resetBasePositionAndOrientation(self.id, [0, 0, height], [0, 0, 0, 1],
                                                 physicsClientId=self.c)
        pybullet.performCollisionDetection(physicsClientId=self.c)

    def contact(self, a, b):
        """The smallest separation PyBullet reports between links a and b (b None: the
        ground), or None."""
        if b is None:
            points = pybullet.getContactPoints(self.id, self.plane, physicsClientId=self.c)
            points = [p for p in points if p[3] == a]
        else:
            points = pybullet.getContactPoints(self.id, self.id, physicsClientId=self.c)
            points = [p for p in points if {p[3], p[4]} == {a, b}]
        return min((p[8] for p in points), default=None)

    def world_hull(self, link, vertices):
        state = pybullet.getLinkState(self.id, link, computeForwardKinematics=True,
                                      physicsClientId=self.c)
        rotation = np.array(pybullet.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        return vertices @ rotation.T + np.array(state[4])


def threshold(robot, family, a, b, near, apart):
    """Walks the family's parameter from an apart pose towards `near` to the first pose with a
    contact, bisects between the two; returns the reported separation at the last touching
    pose and that parameter."""
    touching = None
    for x in np.linspace(apart, near, 400):
        robot.pose(*family(x))
        if robot.contact(a, b) is not None:
            touching = x
            break
        apart = x
    if touching is None:
        sys.exit(f"links {a} and {b} never touch on the way")
    for _ in range(40):
        middle = (touching + apart) / 2
        robot.pose(*family(middle))
        if robot.contact(a, b) is None:
            apart = middle
        else:
            touching = middle
    robot.pose(*family(touching))
    return robot.contact(a, b), touching


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    paper_robot.add_argument(ap)
    args = ap.parse_args()
    folder = paper_robot.checked(args.paper_robot)
    robot = Robot(folder)
    j = robot.joints
    hulls = {}
    for link in ("coxa", "tibia"):
        mesh = paper_robot.mesh(folder, link)
        points = stl_vertices(mesh)
        hulls[link] = points[ConvexHull(points).vertices]
    cases = [
        # name, links, pose of a parameter, the parameter's near end and its apart end
        ("coxa-tibia (leg 1)", (j[(1, 1)], j[(1, 3)]),
         lambda t: ({(1, 2): 1.2, (1, 3): t},), -2.75, -2.6),
        ("coxa-coxa (legs 1, 2)", (j[(1, 1)], j[(2, 1)]),
         lambda a: ({(1, 1): a, (2, 1): -a},), 1.5, 0.0),
        ("femur-femur (legs 1, 2)", (j[(1, 2)], j[(2, 2)]),
         lambda a: ({(1, 1): a, (2, 1): -a},), 1.5, 0.0),
        ("coxa-femur (legs 1, 2)", (j[(1, 1)], j[(2, 2)]),
         lambda a: ({(1, 1): a, (2, 1): -a, (2, 2): 1.0},), 1.5, 0.0),
        ("tibia-tibia (legs 1, 2)", (j[(1, 3)], j[(2, 3)]),
         lambda a: ({(1, 1): a, (2, 1): -a},), 1.1, 0.0),
        ("coxa-ground (leg 1)", (j[(1, 1)], None),
         lambda z: ({(leg, 2): 1.5 for leg in range(1, 7)}, z), 0.0, 0.3),
        ("femur-ground (leg 1)", (j[(1, 2)], None),
         lambda z: ({(leg, 3): 1.5 for leg in range(1, 7)}, z), 0.0, 0.3),
        ("tibia-ground (leg 1)", (j[(1, 3)], None), lambda z: ({}, z), 0.0, 0.3),
    ]
    for name, (a, b), family, near, apart in cases:
        reported, parameter = threshold(robot, family, a, b, near, apart)
        line = f"{name:<26} reported {1000 * reported:7.4f} mm"
        if name.startswith("coxa-tibia"):
            robot.pose(*family(parameter))
            true = hull_distance(robot.world_hull(a, hulls["coxa"]), robot.world_hull(b, hulls["tibia"]))
            line += f"  (the hulls {1000 * true:.4f} mm apart)"
        print(line)


if __name__ == "__main__":
    main()
