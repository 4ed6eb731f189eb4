#!/usr/bin/env python3
"""seedtable: --seeds parsing, the worst seed of every goal, the mean and the count of seeds met."""
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from seedtable import Goal, SeedTable, SeedsError, parse_seeds  # noqa: E402


class ParseSeeds(unittest.TestCase):
    def test_forms(self):
        self.assertEqual(parse_seeds("1..10"), list(range(1, 11)))
        self.assertEqual(parse_seeds("7"), [7])
        self.assertEqual(parse_seeds("1,4, 7"), [1, 4, 7])
        self.assertEqual(parse_seeds("101..103,1"), [101, 102, 103, 1])

    def test_errors_say_what_was_expected(self):
        for bad, words in (("10..1", "ends before it starts"), ("a..b", "expected seeds like"),
                           ("1..3,2", "listed twice"), ("-1", "expected seeds like"), ("", "expected")):
            with self.assertRaises(SeedsError) as cm:
                parse_seeds(bad)
            self.assertIn(words, str(cm.exception), bad)


class Table(unittest.TestCase):
    def table(self):
        t = SeedTable("board", [Goal("fraction_correct", ">=", 0.99), Goal("fraction_excluded", "<=", 0.10),
                                Goal("found", "==", 3)])
        t.add(1, {"fraction_correct": 0.995, "fraction_excluded": 0.05, "found": 3, "note": "a"})
        t.add(2, {"fraction_correct": 0.985, "fraction_excluded": 0.04, "found": 3, "note": "b"})
        t.add(3, {"fraction_correct": 0.999, "fraction_excluded": 0.12, "found": 2, "note": "c"})
        return t

    def test_worst_mean_and_counts(self):
        s = self.table().summary()
        self.assertEqual(s["seeds"], [1, 2, 3])
        self.assertEqual(s["worst"], {"fraction_correct": 0.985, "fraction_excluded": 0.12, "found": 2})
        self.assertEqual(s["worst_seed"], {"fraction_correct": 2, "fraction_excluded": 3, "found": 3})
        self.assertAlmostEqual(s["mean"]["fraction_correct"], (0.995 + 0.985 + 0.999) / 3, places=12)
        self.assertAlmostEqual(s["mean"]["found"], 8 / 3, places=12)
        self.assertNotIn("note", s["mean"])
        self.assertEqual([g["seeds_met"] for g in s["goals"]], [2, 2, 2])
        self.assertEqual(s["seeds_meeting_all_goals"], 1)
        self.assertFalse(s["goals_met_on_worst_seed"])
        # The goal keys at the top level hold the worst values.
        self.assertEqual(s["fraction_correct"], 0.985)
        self.assertIn("NOT met", self.table().text())

    def test_all_met(self):
        t = SeedTable("x", [Goal("err_m", "<=", 0.15)])
        for seed, e in ((1, 0.1), (2, 0.149)):
            t.add(seed, {"err_m": e})
        s = t.summary()
        self.assertTrue(s["goals_met_on_worst_seed"])
        self.assertEqual(s["worst"]["err_m"], 0.149)
        self.assertEqual(s["seeds_meeting_all_goals"], 2)

    def test_missing_key_and_nan(self):
        t = SeedTable("x", [Goal("err_m", "<=", 0.15)])
        with self.assertRaises(KeyError):
            t.add(1, {"other": 1})
        t.add(1, {"err_m": 0.1})
        t.add(2, {"err_m": float("nan")})  # a failed measurement is the worst, never met
        s = t.summary()
        self.assertEqual(s["worst_seed"]["err_m"], 2)
        self.assertFalse(s["goals_met_on_worst_seed"])
        with self.assertRaises(ValueError):
            Goal("k", "~", 1)


if __name__ == "__main__":
    unittest.main()
