#!/bin/sh
# Puts the paper's robot (URDF and STL meshes of chrismailer/hexapod-sim at a9f4afa, the commit
# the paper pins) in tools/reference/paper-robot/, where the reference tools look for it. The
# files are the paper's and not carried by this project (their licence is not stated), so this
# fetches them from the paper's repository; it needs git and access to GitHub.
#
#   tools/reference/fetch_paper_robot.sh [DEST]
set -eu
HERE=$(cd "$(dirname "$0")" && pwd)
DEST=${1:-$HERE/paper-robot}
COMMIT=a9f4afa0074e9a9ca2837042b2d20dab1a2dab6a
if [ -f "$DEST/urdf/hexapod_simplified.urdf" ]; then
    echo "$DEST holds the paper's robot already"
    exit 0
fi
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
git clone --quiet https://github.com/chrismailer/hexapod-sim "$WORK/hexapod-sim"
git -C "$WORK/hexapod-sim" checkout --quiet "$COMMIT"
mkdir -p "$DEST.tmp"
cp -R "$WORK/hexapod-sim/urdf" "$DEST.tmp/urdf"
mv "$DEST.tmp" "$DEST"
echo "the paper's robot (hexapod-sim $COMMIT) is in $DEST"
