#!/usr/bin/env python3
"""Writes common/robot/hulls.txt: the convex hull of each link mesh of the paper's robot.

PyBullet collides a URDF's STL meshes as their convex hulls, so the reference's map-building
collision rule (any contact ends the walk) sees those hulls, not the meshes' bounding boxes.
gaitmap checks that rule against the same hulls; this script derives them from the meshes in
tools/reference/paper-robot (see paper_robot.py; each link's frame, metres), rounded to 1 um.

    python3 tools/reference/collision_hulls.py            # rewrites common/robot/hulls.txt

Needs numpy and scipy.
"""

import argparse
import os
import struct

import numpy as np
from scipy.spatial import ConvexHull

import paper_robot

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
LINKS = ("base", "coxa", "femur", "tibia")


def stl_vertices(path):
    """The distinct vertices of a binary STL file."""
    data = open(path, "rb").read()
    count = struct.unpack("<I", data[80:84])[0]
    facet = np.dtype([("normal", "<3f4"), ("corners", "<9f4"), ("attribute", "<u2")])
    facets = np.frombuffer(data[84:84 + facet.itemsize * count], dtype=facet)
    return np.unique(facets["corners"].reshape(-1, 3).astype(float), axis=0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    paper_robot.add_argument(ap)
    ap.add_argument("--out", default=os.path.join(ROOT, "common", "robot", "hulls.txt"))
    args = ap.parse_args()
    robot = paper_robot.checked(args.paper_robot)
    lines = [
        "# The convex hull of each link mesh of the paper's robot, as PyBullet collides it:",
        "# `link x y z` per hull vertex, in the link's frame, m. Written by",
        "# tools/reference/collision_hulls.py from the meshes of the paper's robot.",
    ]
    for link in LINKS:
        points = stl_vertices(paper_robot.mesh(robot, link))
        hull = points[ConvexHull(points).vertices]
        hull = hull[np.lexsort(hull.T[::-1])]
        lines += [f"{link} {x:.6f} {y:.6f} {z:.6f}" for x, y, z in hull]
        print(f"{link}: {len(points)} vertices, {len(hull)} on the hull")
    tmp = args.out + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
