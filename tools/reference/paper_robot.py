"""Where the reference tools find the paper's robot (its URDF and STL meshes).

The files are the paper's (chrismailer/hexapod-sim at a9f4afa, path urdf/); their licence is not
stated, so the project does not carry them. `tools/reference/fetch_paper_robot.sh` puts them in
tools/reference/paper-robot/ (ignored by git), where every reference tool looks by default;
`--paper-robot DIR` or GAITMAP_PAPER_ROBOT points elsewhere. Standard library only.
"""

import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT = os.environ.get("GAITMAP_PAPER_ROBOT", os.path.join(HERE, "paper-robot"))
URDF = os.path.join("urdf", "hexapod_simplified.urdf")


def add_argument(parser):
    """Adds --paper-robot (the folder holding urdf/) to a tool's command line."""
    parser.add_argument("--paper-robot", default=DEFAULT,
                        help="folder holding the paper's urdf/ (default: tools/reference/paper-robot, "
                             "or GAITMAP_PAPER_ROBOT)")


def checked(folder):
    """`folder` if it holds the paper's URDF; otherwise exits with one line saying how to get it."""
    if not os.path.exists(os.path.join(folder, URDF)):
        sys.exit(f"no paper robot at {folder} (missing {URDF}): run tools/reference/fetch_paper_robot.sh "
                 "or pass --paper-robot DIR")
    return folder


def mesh(folder, link):
    """The path of a link's simplified STL mesh."""
    return os.path.join(folder, "urdf", "meshes", "simplified", f"{link}_mesh.STL")
