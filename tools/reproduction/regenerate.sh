#!/bin/sh
# Every table and figure of REPRODUCTION.md from the committed data, in one command: Part A's
# (paper_maps.py, from reproduction-data/paper-maps), the comparison with the paper's own
# simulator (paper_simulator.py, from reproduction-data/paper-simulator), Part B's and Part C's
# (adaptation_parts.py, from reproduction-data/adaptation and reproduction-data/part-c, with
# Part C's maps still building from reproduction-data/in-progress), with the release binaries
# in BIN, default target/release.
# Only the text between each part's marker lines and the figures are rewritten.
#
#   tools/reproduction/regenerate.sh
set -eu
cd "$(dirname "$0")/../.."
BIN=${BIN:-target/release}
python3 tools/reproduction/paper_maps.py report --into REPRODUCTION.md
python3 tools/reproduction/paper_simulator.py report --bin "$BIN" --into
python3 tools/reproduction/adaptation_parts.py report B --bin "$BIN" \
    --figures docs/reproduction/part-b --into REPRODUCTION.md
python3 tools/reproduction/adaptation_parts.py report C --bin "$BIN" \
    --figures docs/reproduction/part-c --into REPRODUCTION.md
