#!/usr/bin/env python3
"""Retakes the two pictures of the README and docs/live-map-and-replays.md from committed data:
docs/live-map.png, the page `gaitmap-master serve` shows for a finished map (Part B's 1000-seed1,
60,000 evaluations, from reproduction-data/adaptation/maps/), and docs/replay.png, the 3-D replay
of that map's fastest gait. Needs the release binaries and Debian's chromium.

    python3 tools/screenshots.py [--bin target/release] [--map 1000-seed1] [--chromium PATH]

Standard library only.
"""

import argparse
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, ".."))
sys.path.insert(0, os.path.join(HERE, "reproduction"))
import adaptation_parts  # noqa: E402  (a collected map is restored as Part B's restore does)
MAPS = os.path.join(ROOT, "reproduction-data", "adaptation", "maps")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(port, seconds=60):
    deadline = time.time() + seconds
    while time.time() < deadline:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.1)
    sys.exit(f"nothing listens on port {port} after {seconds} s")


def screenshot(chromium, url, out, profile):
    subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu",
                    "--disable-dev-shm-usage", "--hide-scrollbars", "--window-size=1280,860",
                    f"--user-data-dir={profile}", "--virtual-time-budget=4000",
                    f"--screenshot={out}", url],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    print(f"wrote {os.path.relpath(out, ROOT)}")


def run_directory(name, bin, tmp):
    """The committed map as a run directory: its config, log, archive and centroids."""
    source = os.path.join(MAPS, name)
    if not os.path.isdir(source):
        sys.exit(f"no committed map {name} in {MAPS}")
    return adaptation_parts.restore_map(source, os.path.join(tmp, name), bin)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release"))
    ap.add_argument("--map", default="1000-seed1", help="a map of reproduction-data/adaptation/maps")
    ap.add_argument("--chromium", default=shutil.which("chromium") or "/usr/bin/chromium")
    args = ap.parse_args()
    bin = os.path.abspath(args.bin)
    tmp = tempfile.mkdtemp(prefix="gaitmap-screenshots-")
    try:
        archive, centroids = run_directory(args.map, bin, tmp)
        grpc, http = free_port(), free_port()
        # From the scratch directory, so the page names the map as its run directory does.
        rel = lambda p: os.path.relpath(p, tmp)
        server = subprocess.Popen([f"{bin}/gaitmap-master", "serve", rel(archive), "--centroids",
                                   rel(centroids), "--listen", f"127.0.0.1:{grpc}",
                                   "--http", f"127.0.0.1:{http}"], cwd=tmp,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            wait_for(http)
            screenshot(args.chromium, f"http://127.0.0.1:{http}/",
                       os.path.join(ROOT, "docs", "live-map.png"), os.path.join(tmp, "profile-map"))
        finally:
            server.terminate()
            server.wait(timeout=30)
        replay = os.path.join(tmp, "best.html")
        subprocess.run([f"{bin}/gaitmap-adapt", "eval", "--map", rel(archive), "--best",
                        "--replay", replay], cwd=tmp, check=True, stdout=subprocess.DEVNULL)
        screenshot(args.chromium, f"file://{replay}#t=2.5",
                   os.path.join(ROOT, "docs", "replay.png"), os.path.join(tmp, "profile-replay"))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
