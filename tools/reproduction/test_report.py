"""Checks of report.py's arithmetic that the regenerated report alone would not catch (CI runs
them with `python3 -m unittest discover -s tools/reproduction`)."""

import csv
import math
import tempfile
import unittest
from pathlib import Path

import report


class MapsNeeded(unittest.TestCase):
    def test_matches_the_t_test_counts_of_the_textbooks(self):
        # Two-sided, alpha 0.05, power 0.8: an effect of 1 sd needs 17 a group, of 0.5 sd 64.
        self.assertEqual(report.maps_needed(1.0, 1.0), 17)
        self.assertEqual(report.maps_needed(2.0, 1.0), 64)
        self.assertEqual(report.maps_needed(1.0, -1.0), 17)


class Tables(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.exp = Path(self.dir.name)
        best = {"100-seed1": 0.20, "100-seed2": 0.24, "100-seed3": 0.22,
                "200-seed1": 0.18, "200-seed2": 0.21, "200-seed3": 0.21}
        with (self.exp / "quality.csv").open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["size", "map", "seed", "global_performance", "global_reliability",
                        "precision", "coverage", "qd_score"])
            for name, speed in best.items():
                size, seed = name.split("-seed")
                w.writerow([size, name, seed, speed / 0.5, 0.8, 0.8, 0.8, 10.0])
        self.best = best
        tripod = [{"kind": "tripod", "map": "", "niches": 0, "scenario": "S1",
                   "failed_legs": "1", "speed_m_per_s": 0.15, "trials": 0, "stop": ""}]
        adapted = [{"kind": "adapted", "map": name, "niches": int(name.split("-")[0]),
                    "scenario": "S1", "failed_legs": "1", "speed_m_per_s": speed - 0.05,
                    "trials": 2, "stop": "found"} for name, speed in best.items()]
        self.presets = [("mailer2021", tripod + adapted)]

    def tearDown(self):
        self.dir.cleanup()

    def test_the_deciding_scale_uses_one_value_a_map_and_the_pooled_spread(self):
        lines, most = report.deciding_table(self.exp, self.presets, 100, 200)
        small = [self.best[f"100-seed{s}"] for s in (1, 2, 3)]
        large = [self.best[f"200-seed{s}"] for s in (1, 2, 3)]
        spread = math.sqrt((report.sd(small) ** 2 + report.sd(large) ** 2) / 2)
        paper = report.PAPER_RELATIVE["best speed"] * report.mean(large)
        needed = report.maps_needed(spread, paper)
        row = next(line for line in lines if line.startswith("| best intact gait |"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        self.assertEqual(cells[1], "3")
        self.assertEqual(cells[2], f"{spread:.3f}")
        self.assertEqual(cells[3], f"{report.mean(small) - report.mean(large):+.3f} m/s")
        self.assertEqual(cells[6], str(needed))
        # The adapted speeds here are the best speeds less 0.05: the same spread, so a count of
        # the same order, and the largest of the counts is returned.
        self.assertEqual(most, max(needed, int(lines[3].split("|")[7])))

    def test_one_map_a_size_gives_no_count_rather_than_a_made_up_one(self):
        rows = report.read_quality(self.exp)
        with (self.exp / "quality.csv").open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(r for r in rows if r["seed"] == "1")
        lines, most = report.deciding_table(self.exp, self.presets, 100, 200)
        self.assertEqual(most, 0)
        row = next(line for line in lines if line.startswith("| best intact gait |"))
        self.assertTrue(row.endswith("| - | - |"), row)

    def test_per_map_rows_count_the_cases_faster_than_the_tripod(self):
        lines = report.per_map_table(self.exp, self.presets)
        row = next(line for line in lines if line.startswith("| 200-seed1 |"))
        # 0.18 - 0.05 = 0.13 m/s is slower than the tripod's 0.15; 200-seed2's 0.16 is faster.
        self.assertIn("| 0 of 1 |", row)
        self.assertIn("| 1 of 1 |", next(l for l in lines if l.startswith("| 200-seed2 |")))

    def test_failed_legs_are_named(self):
        self.assertEqual(report.legs_named("1"), "leg 1")
        self.assertEqual(report.legs_named("3,5"), "legs 3 and 5")


if __name__ == "__main__":
    unittest.main()
