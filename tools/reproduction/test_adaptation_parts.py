"""Checks of adaptation_parts.py's own pieces (CI runs them with `python3 -m unittest discover -s
tools/reproduction`): collecting a finished map, Part C's maps still building, and its cluster
command."""

import argparse
import contextlib
import gzip
import io
import json
import os
import tempfile
import unittest

import adaptation_parts
import niches_reached
import report


def write_map(folder, name, niches, budget, log_lines):
    """A saved or collected map: its config.toml and log.dat.gz."""
    d = os.path.join(folder, name)
    os.makedirs(d)
    with open(os.path.join(d, "config.toml"), "w") as f:
        f.write(f'task = "hexapod"\nniches = {niches}\n\n[engine]\nbudget = {budget}\n')
    with gzip.open(os.path.join(d, "log.dat.gz"), "wt") as f:
        f.write("".join(line + "\n" for line in log_lines))


class Binaries(unittest.TestCase):
    def test_a_folder_without_the_binaries_stops_with_their_name(self):
        with tempfile.TemporaryDirectory() as tmp:
            with self.assertRaises(SystemExit) as stop:
                adaptation_parts.require_binaries(tmp)
            self.assertIn(os.path.join(tmp, "gaitmap-master"), str(stop.exception))
            for name in ("gaitmap-master", "gaitmap-experiments"):
                path = os.path.join(tmp, name)
                with open(path, "w") as f:
                    f.write("#!/bin/sh\n")
                os.chmod(path, 0o755)
            adaptation_parts.require_binaries(tmp)


class MapsStillBuilding(unittest.TestCase):
    def test_each_unfinished_map_says_its_evaluations_niches_and_best_gait(self):
        with tempfile.TemporaryDirectory() as store:
            write_map(store, "100-seed1", 100, 200000,
                      ["12 1 0.1 0.1 0.1 0.1 0.1", "52500 45 0.4678 0.41 0.44 0.24 0.46"])
            write_map(store, "200-seed1", 200, 200000, ["24 2 0.2 0.1 0.1 0.1 0.2"])
            lines = adaptation_parts.in_progress_lines(store, finished={"200-seed1"})
        rows = [line for line in lines if line.startswith("| 100") or line.startswith("| 200")]
        # 0.4678 m in 5 s is 0.094 m/s; the finished map is not listed as building.
        self.assertEqual(rows, ["| 100-seed1 | 52,500 of 200,000 | 45 of 100 | 0.094 |"])

    def test_no_map_building_is_no_table(self):
        with tempfile.TemporaryDirectory() as store:
            self.assertEqual(adaptation_parts.in_progress_lines(store, finished=set()), [])


class Starts(unittest.TestCase):
    def test_each_map_that_reached_the_mark_gives_its_founders_and_its_niches_there(self):
        with tempfile.TemporaryDirectory() as tmp:
            collected, starts = os.path.join(tmp, "maps"), os.path.join(tmp, "in-progress")
            # 100 niches: the random phase ends when 2 are filled (more than 1 %).
            write_map(collected, "100-seed1", 100, 200000,
                      ["12 1 0 0 0 0 0", "24 2 0.05 0.01 0 0 0", "9996 30 0.4 0.2 0 0 0",
                       "10008 31 0.45 0.2 0 0 0"])
            write_map(starts, "100-seed2", 100, 10000,
                      ["12 2 0.5 0.3 0 0 0", "10000 50 0.6 0.3 0 0 0"])
            # Also still in in-progress/, but the collected map's log is the one read.
            write_map(starts, "100-seed1", 100, 10000, ["12 9 9 9 0 0 0", "10000 99 9 9 0 0 0"])
            # Not yet at the mark: left out.
            write_map(starts, "200-seed2", 200, 10000, ["12 3 0.1 0.1 0 0 0"])
            logs = adaptation_parts.map_logs([collected, starts])
        lines = adaptation_parts.starts_lines(logs, 10000)
        self.assertEqual(lines[2:4], ["| 100-seed1 | 24 | 2 | 0.010 | 30 | 0.080 |",
                                      "| 100-seed2 | 12 | 2 | 0.100 | 50 | 0.120 |"])
        self.assertEqual(len([l for l in lines if l.startswith("| 200")]), 0)
        self.assertIn("100 niches 40 (sd 14, 2 maps).", lines[-2])

    def test_no_map_at_the_mark_is_no_table(self):
        self.assertEqual(adaptation_parts.starts_lines({"100-seed1": [(12, 2, 0.0, 0.0, 2)]}, 10000), [])


class ClusterCommand(unittest.TestCase):
    def test_part_c_names_the_maps_a_size_that_would_decide_with_its_own_budget(self):
        with tempfile.TemporaryDirectory() as source:
            maps = os.path.join(source, "maps")
            for name, niches in (("100-seed1", 100), ("200-seed1", 200)):
                write_map(maps, name, niches, 200000, ["1 1 0 0 0 0 0"])
            lines = adaptation_parts.deciding_cost(adaptation_parts.PARTS["C"], source, 7, 7)
        text = "\n".join(lines)
        self.assertIn("12 more maps of 200,000 evaluations", text)
        self.assertNotIn("low end", text)
        self.assertIn("--sizes 100,200 --repeats 7 --launcher slurm", text)
        self.assertIn("-- --budget 200000 --batch-size 12", text)
        self.assertNotIn("begun", text)
        # Maps begun and carried between sittings need only the evaluations they lack: of the
        # 12 (seeds 2 to 7 of both sizes), 100-seed2 has 150,000 and 200-seed3 10,000; a map
        # past the count (seed 9) and a finished one still in the store change nothing.
        with tempfile.TemporaryDirectory() as source, tempfile.TemporaryDirectory() as store:
            maps = os.path.join(source, "maps")
            for name, niches in (("100-seed1", 100), ("200-seed1", 200)):
                write_map(maps, name, niches, 200000, ["1 1 0 0 0 0 0"])
            for name, niches, evaluations in (("100-seed2", 100, 150000), ("200-seed3", 200, 10000),
                                              ("100-seed9", 100, 50000), ("200-seed1", 200, 90000)):
                write_map(store, name, niches, 200000, [f"{evaluations} 1 0 0 0 0 0"])
            text = "\n".join(adaptation_parts.deciding_cost(adaptation_parts.PARTS["C"], source, 7, 3, store))
        self.assertIn("12 more maps of 200,000 evaluations, 2 of them begun", text)
        self.assertIn(f"{12 * 200000 - 150000 - 10000:,} evaluations left", text)
        # At the low end, 3 maps a size: seeds 2 and 3 of both sizes, two of them begun; the
        # cluster command still builds the count the spread seen gives.
        self.assertIn(f"3 maps a size: 4 more, {4 * 200000 - 150000 - 10000:,} evaluations left", text)
        self.assertIn("--repeats 7 --launcher slurm", text)
        self.assertIn("in_progress.py restore-all runs/part-c/maps", text)
        # Part B's maps were built by run.sh, which its own text gives.
        with tempfile.TemporaryDirectory() as source:
            write_map(os.path.join(source, "maps"), "500-seed1", 500, 60000, ["1 1 0 0 0 0 0"])
            lines = adaptation_parts.deciding_cost(adaptation_parts.PARTS["B"], source, 3, 2)
        self.assertNotIn("--launcher slurm", "\n".join(lines))


class Collect(unittest.TestCase):
    def test_a_finished_map_is_kept_gzipped_and_an_unfinished_one_left_out(self):
        with tempfile.TemporaryDirectory() as tmp:
            run = os.path.join(tmp, "exp", "maps", "100-seed1")
            os.makedirs(run)
            files = {"config.toml": "niches = 100\n", "log.dat": "12 1 0.1 0.1 0.1\n",
                     "progress.jsonl": '{"generation": 1}\n', "archive_12.dat": "0.1 0.5\n",
                     "summary.json": json.dumps({"final_archive": "archive_12.dat", "elites": 1,
                                                 "wall_seconds_this_session": 3.0})}
            for name, text in files.items():
                with open(os.path.join(run, name), "w") as f:
                    f.write(text)
            os.makedirs(os.path.join(tmp, "exp", "maps", "200-seed1"))
            into = os.path.join(tmp, "data")
            args = argparse.Namespace(exp=os.path.join(tmp, "exp"), into=into, commit="abc",
                                      cores=2)
            with contextlib.redirect_stdout(io.StringIO()), \
                    contextlib.redirect_stderr(io.StringIO()):
                adaptation_parts.collect(args)
                kept = os.path.join(into, "maps", "100-seed1")
                self.assertEqual(sorted(os.listdir(os.path.join(into, "maps"))), ["100-seed1"])
                self.assertEqual(sorted(os.listdir(kept)), [
                    "archive_12.dat.gz", "config.toml", "log.dat.gz", "map.json",
                    "progress.jsonl.gz", "summary.json"])
                for name in ("log.dat", "progress.jsonl", "archive_12.dat"):
                    with gzip.open(os.path.join(kept, name + ".gz"), "rt") as f:
                        self.assertEqual(f.read(), files[name])
                # Collected again by a later commit, the map keeps the commit that built it.
                args.commit = "later"
                adaptation_parts.collect(args)
            with open(os.path.join(kept, "map.json")) as f:
                self.assertEqual(json.load(f)["commit"], "abc")


class MapWithoutAWalkingGait(unittest.TestCase):
    def test_its_kept_speed_is_none_rather_than_a_division_by_zero(self):
        kept = report.kept_from_intact({"a": 0.0, "b": 0.2})
        self.assertIsNone(kept({"map": "a", "speed_m_per_s": 0.0}))
        self.assertAlmostEqual(kept({"map": "b", "speed_m_per_s": 0.1}), 0.5)
        records = [{"kind": "adapted", "scenario": "S1", "map": m, "speed_m_per_s": 0.1}
                   for m in ("a", "b")]
        self.assertEqual(report.per_map(records, ["S1"], kept), {"b": 0.5})


class NichesReached(unittest.TestCase):
    def test_elites_are_placed_by_their_descriptor_not_their_centroid_columns(self):
        # Two niches on a line; rows of performance, centroid (1) and descriptor (1). The second
        # row's centroid column says 0.0, its descriptor puts it in the niche at 0.9.
        centroids = [[0.1], [0.9]]
        rows = [[1.0, 0.1, 0.2], [2.5, 0.0, 0.8], [0.5, 0.1, 0.05]]
        elites, niches, best = niches_reached.niches_reached(centroids, rows)
        self.assertEqual((elites, niches, best), (3, {0, 1}, 2.5))


if __name__ == "__main__":
    unittest.main()
