"""The demo's top-view decoration (tools/py/demo_pictures.py decorate_top): a victim's peak
temperature label stays inside the picture. Near the right edge it goes to the left of the
numbered tag instead of being cut off (it was, on the demo's victim 2 in the north-east room)."""
import os
import sys
import unittest

import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "tools", "py"))
import demo_pictures as dp  # noqa: E402

LABEL_BOX = 0.65 * np.array([0, 0, 0]) + 0.35 * 128  # label()'s dark box over the grey background


def label_columns(img):
    """Columns where label()'s box darkened the uniform grey background (value 44.8 -> 44), above
    the scale bar's own label at the bottom."""
    box = np.all(img[:-40] == np.uint8(LABEL_BOX[0]), axis=2)
    return np.nonzero(box.any(axis=0))[0]


class TopViewLabels(unittest.TestCase):
    def decorate(self, x):
        img = np.full((300, 600, 3), 128, np.uint8)
        return dp.decorate_top(img, lambda px, py: (px, py), 0.02, "T", [(2, x, 150, 33.8)], legend=False)

    def test_label_right_of_the_tag_in_the_open(self):
        out = self.decorate(200.0)
        cols = label_columns(out)
        self.assertGreater(len(cols), 0)
        tag_x = 200.0 + 0.72 * 1.15 / 0.02
        self.assertGreater(cols.min(), tag_x)  # right of the tag's centre

    def test_label_moves_left_near_the_right_edge(self):
        out = self.decorate(560.0)
        cols = label_columns(out)
        self.assertGreater(len(cols), 0)
        tag_x = 560.0 + 0.72 * 1.15 / 0.02
        self.assertLess(cols.max(), tag_x)  # left of the tag, whole
        text_w = 4 * 3 * len("33.8 C") + 2 * 3
        self.assertGreaterEqual(cols.max() - cols.min() + 1, text_w - 3)


if __name__ == "__main__":
    unittest.main()
