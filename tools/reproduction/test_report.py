"""Checks of report.py's arithmetic that the regenerated report alone would not catch (CI runs
them with `python3 -m unittest discover -s tools/reproduction`)."""

import csv
import json
import math
import statistics
import tempfile
import unittest
from pathlib import Path

import paper_maps
import report
import stats


class Statistics(unittest.TestCase):
    @staticmethod
    def t_tail(t, df, steps=20000):
        """Two-sided p of a t statistic by Simpson's rule on the t density, independent of the
        incomplete beta function stats.py uses."""
        c = math.gamma((df + 1) / 2) / (math.sqrt(df * math.pi) * math.gamma(df / 2))
        density = lambda x: c * (1 + x * x / df) ** (-(df + 1) / 2)
        h = abs(t) / steps
        inner = sum((4 if i % 2 else 2) * density(i * h) for i in range(1, steps))
        return 1 - 2 * h / 3 * (density(0) + inner + density(abs(t)))

    def test_welch_by_hand(self):
        # Means 2.5 and 5, variances 5/3 and 5/2: t = -2.5 / sqrt(5/12 + 1/2), df by
        # Welch-Satterthwaite.
        t, df, p = stats.welch([1, 2, 3, 4], [3, 4, 5, 6, 7])
        se2 = [5 / 12, 1 / 2]
        self.assertAlmostEqual(t, -2.5 / math.sqrt(sum(se2)), places=9)
        self.assertAlmostEqual(df, sum(se2) ** 2 / (se2[0] ** 2 / 3 + se2[1] ** 2 / 4), places=9)
        self.assertAlmostEqual(p, self.t_tail(t, df), places=6)

    def test_mann_whitney_is_exact_at_its_floor(self):
        # Three values beyond all six: 2 of the C(9, 3) = 84 equally likely rank sets.
        _, p = stats.mann_whitney([1, 2, 3], [4, 5, 6, 7, 8, 9])
        self.assertAlmostEqual(p, 2 / 84)

    def test_holm_scales_the_smallest_by_the_family_and_keeps_the_order(self):
        self.assertEqual(stats.holm([0.01, 0.04, 0.03]), [0.03, 0.06, 0.06])
        self.assertEqual(stats.holm([0.5, 0.9]), [1.0, 1.0])

    def test_chi2_quantiles_match_their_closed_forms(self):
        # Two degrees of freedom: the distribution function is 1 - exp(-x/2); one: the square
        # of a standard normal variable.
        for p in (0.025, 0.5, 0.975):
            self.assertAlmostEqual(stats.chi2_quantile(p, 2), -2 * math.log(1 - p), places=9)
            z = statistics.NormalDist().inv_cdf((1 + p) / 2)
            self.assertAlmostEqual(stats.chi2_quantile(p, 1), z * z, places=9)

    def test_paired_t_by_hand(self):
        # Mean 2.75, sample variance 35/12 over 4 cases.
        t, df, p = stats.paired_t([1, 2, 3, 5])
        self.assertAlmostEqual(t, 2.75 / math.sqrt(35 / 12 / 4), places=9)
        self.assertEqual(df, 3)
        self.assertAlmostEqual(p, self.t_tail(t, 3), places=6)

    def test_outside_chance_and_the_sign_test(self):
        self.assertAlmostEqual(stats.outside_chance(20), 2 / 21)
        self.assertAlmostEqual(stats.binomial_two_sided(3, 3), 0.25)


class PaperFigures(unittest.TestCase):
    def test_scenario_means_are_weighted_by_their_combinations(self):
        # The paper's 20k S1-S3 means weighted 6:3:6, as gaitmap's per-case means are.
        speed = report.weighted(report.PAPER_SPEED["small"], ["S1", "S2", "S3"])
        self.assertAlmostEqual(speed, (6 * 0.482 + 3 * 0.480 + 6 * 0.425) / 15)
        self.assertEqual(round(speed, 3), 0.459)


class PaperLogsWithoutTheFailureElite(unittest.TestCase):
    def test_the_failure_elite_leaves_the_count_and_the_mean(self):
        # Three elites, one of them the failure elite at -1: the others walked 0.4 and 0.1.
        filled, top, mean = paper_maps.without_failure_elite(3, 0.4, (0.4 + 0.1 - 1.0) / 3, -1.0)
        self.assertEqual((filled, top), (2, 0.4))
        self.assertAlmostEqual(mean, 0.25)

    def test_the_failure_elite_alone_is_no_figure_and_may_hide_a_lower_max(self):
        self.assertEqual(paper_maps.without_failure_elite(1, -1.0, -1.0, -1.0), (0, None, None))
        # A failure elite at 0 above walkers that went backwards hides their max.
        filled, top, mean = paper_maps.without_failure_elite(3, 0.0, -0.1, 0.0)
        self.assertEqual((filled, top), (2, None))
        self.assertAlmostEqual(mean, -0.15)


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
        lines, most, fewest = report.deciding_table(self.exp, self.presets, 100, 200)
        small = [self.best[f"100-seed{s}"] for s in (1, 2, 3)]
        large = [self.best[f"200-seed{s}"] for s in (1, 2, 3)]
        # Equal sizes: the pooled sd is the root of the mean variance.
        spread = math.sqrt((report.sd(small) ** 2 + report.sd(large) ** 2) / 2)
        self.assertAlmostEqual(report.pooled_sd([small, large])[0], spread, places=12)
        paper = report.PAPER_RELATIVE["best speed"] * report.mean(large)
        needed = report.maps_needed(spread, paper)
        row = next(line for line in lines if line.startswith("| best intact gait |"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        self.assertEqual(cells[1], "3")
        self.assertEqual(cells[2], f"{spread:.3f}")
        self.assertEqual(cells[3], f"{report.mean(small) - report.mean(large):+.3f} m/s")
        self.assertEqual(cells[6], str(needed))
        # Two maps less one a size: 4 degrees of freedom for the low end of the spread.
        low = report.maps_needed(report.sd_low_end(spread, 4), paper)
        self.assertEqual(cells[7], str(low))
        self.assertLess(low, needed)
        self.assertLessEqual(fewest, most)
        # The adapted speeds here are the best speeds less 0.05: the same spread, so a count of
        # the same order, and the largest of the counts is returned.
        self.assertEqual(most, max(needed, int(lines[3].split("|")[7])))

    def test_one_map_a_size_gives_no_count_rather_than_a_made_up_one(self):
        rows = report.read_quality(self.exp)
        with (self.exp / "quality.csv").open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(r for r in rows if r["seed"] == "1")
        lines, most, fewest = report.deciding_table(self.exp, self.presets, 100, 200)
        self.assertEqual((most, fewest), (0, 0))
        row = next(line for line in lines if line.startswith("| best intact gait |"))
        self.assertTrue(row.endswith("| - | - | - |"), row)

    def test_a_size_with_one_map_leaves_the_spread_to_the_other(self):
        rows = report.read_quality(self.exp)
        with (self.exp / "quality.csv").open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(r for r in rows if r["seed"] == "1" or r["map"] == "100-seed2")
        lines, most, fewest = report.deciding_table(self.exp, self.presets, 100, 200)
        small = [self.best[f"100-seed{s}"] for s in (1, 2)]
        row = next(line for line in lines if line.startswith("| best intact gait |"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        self.assertEqual(cells[1], "2 (100), 1 (200)")
        self.assertEqual(cells[2], f"{report.sd(small):.3f}")
        paper = report.PAPER_RELATIVE["best speed"] * self.best["200-seed1"]
        self.assertEqual(cells[6], str(report.maps_needed(report.sd(small), paper)))
        self.assertEqual(cells[7], str(report.maps_needed(report.sd_low_end(report.sd(small), 1), paper)))
        self.assertGreater(most, 0)
        self.assertGreater(fewest, 0)

    def test_pooling_weights_each_size_by_its_maps_less_one(self):
        a, b = [1.0, 2.0, 3.0], [5.0, 7.0]
        expected = math.sqrt((2 * report.sd(a) ** 2 + 1 * report.sd(b) ** 2) / 3)
        self.assertAlmostEqual(report.pooled_sd([a, b])[0], expected, places=12)
        self.assertEqual(report.pooled_sd([a, b])[1], 3)
        spread, freedom = report.pooled_sd([[1.0], [2.0]])
        self.assertTrue(math.isnan(spread))
        self.assertEqual(freedom, 0)

    def test_the_low_end_of_a_spread_from_two_maps_is_under_half_of_it(self):
        # One degree of freedom: the 97.5 % point of chi-square is 5.0239 (the normal 98.75 %
        # point, 2.2414, squared), so the low end is the sd over its root, 0.446 of it; with
        # six it is 0.644 of it.
        self.assertAlmostEqual(report.sd_low_end(1.0, 1), 1 / 2.241403, places=5)
        self.assertAlmostEqual(report.sd_low_end(2.0, 6), 2.0 * math.sqrt(6 / 14.449375), places=5)

    def test_per_map_rows_count_the_cases_faster_than_the_tripod(self):
        lines = report.per_map_table(self.exp, self.presets)
        row = next(line for line in lines if line.startswith("| 200-seed1 |"))
        # 0.18 - 0.05 = 0.13 m/s is slower than the tripod's 0.15; 200-seed2's 0.16 is faster.
        self.assertIn("| 0 of 1 |", row)
        self.assertIn("| 1 of 1 |", next(l for l in lines if l.startswith("| 200-seed2 |")))

    def test_the_tripod_comparison_pairs_each_case_with_its_own_tripod(self):
        tripod = [{"kind": "tripod", "map": "", "niches": 0, "scenario": "S1", "failed_legs": legs,
                   "speed_m_per_s": speed, "trials": 0, "stop": ""}
                  for legs, speed in (("1", 0.10), ("2", -0.05))]
        adapted = [{"kind": "adapted", "map": f"100-seed{s}", "niches": 100, "scenario": "S1",
                    "failed_legs": legs, "speed_m_per_s": speed, "trials": 1, "stop": "found"}
                   for s, legs, speed in ((1, "1", 0.30), (2, "1", 0.20), (1, "2", 0.12), (2, "2", 0.08))]
        # Leg 1: the maps' mean 0.25 less 0.10; leg 2: 0.10 less the tripod clipped at 0.
        differences = report.paired_by_case(tripod + adapted, 100)
        self.assertEqual(len(differences), 2)
        self.assertAlmostEqual(differences[0], 0.15)
        self.assertAlmostEqual(differences[1], 0.10)

    def test_one_family_corrects_every_test_together(self):
        family = report.Family()
        for key, p in (("a", 0.01), ("b", 0.04), ("c", 0.03)):
            family.add(key, p)
        self.assertEqual(len(family), 3)
        self.assertEqual(family.p("b"), 0.04)
        self.assertAlmostEqual(family.holm("a"), 0.03)
        self.assertAlmostEqual(family.holm("b"), 0.06)

    def test_the_regime_counts_offspring_a_niche_after_the_random_phase(self):
        # Each 100-niche map: the random phase ends at the first line with more than 1 niche.
        for name in self.best:
            size = int(name.split("-")[0])
            (self.exp / "maps" / name).mkdir(parents=True)
            with (self.exp / "maps" / name / "log.dat").open("w") as f:
                f.write(f"1000 1 0.1 0.1\n2000 {size // 100 + 1} 0.1 0.1\n10000 {size // 2} 0.2 0.1\n")
        tripod = [{"kind": "tripod", "map": "", "niches": 0, "scenario": "S0", "failed_legs": "",
                   "speed_m_per_s": 0.21, "trials": 0, "stop": ""}]
        rows = report.read_quality(self.exp)
        lines = report.regime_table(self.exp, rows, [("mailer2021", tripod)], 100, 200)
        row = next(line for line in lines if line.startswith("| here, 3 maps | 100 |"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        # Every map's phase ends at the same count: one figure, not "2,000-2,000".
        self.assertEqual(cells[3], "2,000")
        self.assertEqual(cells[4], "20 %")
        self.assertEqual(cells[5], "80")
        # Best intact gaits 0.18, 0.21, 0.21 at 200 niches: one below the tripod's 0.21.
        self.assertIn("200 niches 1 of 3", lines[-2])

    def test_a_size_with_no_finished_map_yet_is_shown_as_such_and_tested_by_nothing(self):
        rows = [r for r in report.read_quality(self.exp) if r["size"] == "100"]
        with (self.exp / "quality.csv").open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        for r in rows:
            (self.exp / "maps" / r["map"]).mkdir(parents=True)
            (self.exp / "maps" / r["map"] / "log.dat").write_text("1000 2 0.1 0.1\n10000 50 0.2 0.1\n")
        # Two damage cases, each with its tripod walk: the 100-niche maps are faster in both.
        records = [{"kind": "tripod", "map": "", "niches": 0, "scenario": "S1",
                    "failed_legs": legs, "speed_m_per_s": speed, "trials": 0, "stop": ""}
                   for legs, speed in (("1", 0.10), ("2", 0.05))]
        records += [{"kind": "adapted", "map": r["map"], "niches": 100, "scenario": "S1",
                     "failed_legs": legs, "speed_m_per_s": speed + 0.01 * int(r["seed"]),
                     "trials": 2, "stop": "found"}
                    for r in rows for legs, speed in (("1", 0.15), ("2", 0.12))]
        (self.exp / "adaptation").mkdir()
        with (self.exp / "adaptation" / "records.jsonl").open("w") as f:
            f.writelines(json.dumps(r) + "\n" for r in records)
        self.assertEqual(report.two_sizes(self.exp, (100, 200)), [100, 200])
        lines, _ = report.claim_tables(self.exp, 100, 200)
        text = "\n".join(lines)
        self.assertIn("| here, no map finished yet | 200 | - | - | - | - | - |", text)
        self.assertIn("| 200 niches | - | 0 of 0 | - (-) | - | - |", text)
        self.assertIn("the adapted gait is faster than the tripod under the same damage: "
                      "100 niches 6 of 6.", text)
        # Only the paired test of the 100-niche maps against the tripod can be run: a size
        # comparison needs maps of both sizes.
        self.assertIn("Holm's correction over the 1 tests", text)
        self.assertIn("| coverage | 0.800 | - | - (-) |", text)
        # A size the experiment does not have is an error, not a silent third column.
        with self.assertRaises(SystemExit):
            report.two_sizes(self.exp, (200, 500))

    def test_a_range_of_one_value_is_written_once(self):
        self.assertEqual(report.span([4692], "{:,}".format), "4,692")
        self.assertEqual(report.span([4692, 6936], "{:,}".format), "4,692-6,936")
        # Values that differ but read the same at the digits shown are one figure.
        self.assertEqual(report.span([2.3, 2.4], "{:.0f}".format), "2")
        self.assertEqual(report.spread_cell([0.094]), "0.094")
        self.assertEqual(report.spread_cell([0.05, 0.1]), "0.075 (0.050-0.100)")
        self.assertEqual(report.spread_cell([]), "-")

    def test_failed_legs_are_named(self):
        self.assertEqual(report.legs_named("1"), "leg 1")
        self.assertEqual(report.legs_named("3,5"), "legs 3 and 5")


if __name__ == "__main__":
    unittest.main()
