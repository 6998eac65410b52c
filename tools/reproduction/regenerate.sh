#!/bin/sh
# Every table and figure of REPRODUCTION.md from the committed data, in one command: Part A's
# (paper_maps.py, from reproduction-data/paper-maps), the comparison with the paper's own
# simulator (paper_simulator.py, from reproduction-data/paper-simulator) and Part B's (part_b.py,
# from reproduction-data/adaptation), with the release binaries in BIN, default target/release.
# Only the text between each part's marker lines and the figures are rewritten.
#
#   tools/reproduction/regenerate.sh
set -eu
cd "$(dirname "$0")/../.."
BIN=${BIN:-target/release}
python3 tools/reproduction/paper_maps.py report --into REPRODUCTION.md
python3 tools/reproduction/paper_simulator.py report --bin "$BIN" --into
python3 tools/reproduction/part_b.py report --bin "$BIN" --figures docs/reproduction/part-b \
    --into REPRODUCTION.md
