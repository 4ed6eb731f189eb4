"""Small, dependency-free pictures of point clouds: a top view coloured by height, as PNG."""
import struct
import zlib

import numpy as np


def write_png(path, rgb):
    """rgb: (H, W, 3) uint8."""
    h, w, _ = rgb.shape
    raw = b"".join(b"\x00" + rgb[y].tobytes() for y in range(h))

    def chunk(tag, data):
        c = struct.pack(">I", len(data)) + tag + data
        return c + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw, 6)))
        f.write(chunk(b"IEND", b""))


def turbo(t):
    """A perceptual rainbow (polynomial fit of Google's Turbo), t in [0, 1] -> uint8 RGB."""
    t = np.clip(t, 0, 1)[..., None]
    c = np.array([[0.13572138, 4.61539260, -42.66032258, 132.13108234, -152.94239396, 59.28637943],
                  [0.09140261, 2.19418839, 4.84296658, -14.18503333, 4.27729857, 2.82956604],
                  [0.10667330, 12.64194608, -60.58204836, 110.36276771, -89.90310912, 27.34824973]])
    p = sum(c[:, k] * t ** k for k in range(6))
    return (np.clip(p, 0, 1) * 255).astype(np.uint8)


def top_view(xyz, path, resolution=0.02, value=None, title_bar=True):
    """Top view (x right, y up) of points, each pixel the highest point's colour by height (or by
    `value`), on a dark background; returns (width, height) in pixels."""
    xyz = np.asarray(xyz, dtype=np.float64)
    if len(xyz) == 0:
        raise ValueError("no points to draw")
    v = xyz[:, 2] if value is None else np.asarray(value, dtype=np.float64)
    lo, hi = np.percentile(v, 1), np.percentile(v, 99)
    t = (v - lo) / max(hi - lo, 1e-9)
    mn = xyz[:, :2].min(axis=0) - 0.1
    mx = xyz[:, :2].max(axis=0) + 0.1
    w = int(np.ceil((mx[0] - mn[0]) / resolution)) + 1
    h = int(np.ceil((mx[1] - mn[1]) / resolution)) + 1
    if w * h > 25e6:
        raise ValueError("picture too large: raise the resolution")
    px = ((xyz[:, 0] - mn[0]) / resolution).astype(int)
    py = (h - 1 - (xyz[:, 1] - mn[1]) / resolution).astype(int)
    order = np.argsort(xyz[:, 2])  # higher points drawn last, on top
    img = np.full((h, w, 3), 24, dtype=np.uint8)
    img[py[order], px[order]] = turbo(t[order])
    # A 1 m scale bar in the lower left corner.
    bar = int(round(1.0 / resolution))
    y0 = h - 12
    img[y0:y0 + 4, 10:10 + bar] = 255
    write_png(path, img)
    return w, h


def write_temperature_png(path, t, lo=None, hi=None):
    """A temperature image (degC, NaN = unseen) in false colour with a legend bar on the right."""
    t = np.asarray(t, dtype=np.float64)
    finite = np.isfinite(t)
    if lo is None:
        lo = float(np.percentile(t[finite], 1)) if finite.any() else 0.0
    if hi is None:
        hi = float(np.percentile(t[finite], 99.5)) if finite.any() else 1.0
    img = turbo((np.nan_to_num(t, nan=lo) - lo) / max(hi - lo, 1e-6))
    img[~finite] = 24
    h, w = t.shape
    bar = np.zeros((h, 24, 3), dtype=np.uint8)
    bar[:, 4:20] = turbo(np.linspace(1, 0, h))[:, None, :]
    # Tick marks every 5 degC on the legend.
    for c in np.arange(np.ceil(lo / 5) * 5, hi, 5):
        y = int(round((hi - c) / max(hi - lo, 1e-6) * (h - 1)))
        bar[max(0, y - 1):y + 1, 0:24] = 255
    write_png(path, np.concatenate([img, bar], axis=1))


# A 3x5 pixel font for labels on maps: digits, a few letters and signs.
_FONT = {
    "0": "111101101101111", "1": "010110010010111", "2": "111001111100111", "3": "111001111001111",
    "4": "101101111001001", "5": "111100111001111", "6": "111100111101111", "7": "111001010010010",
    "8": "111101111101111", "9": "111101111001111", ".": "000000000000010", "-": "000000111000000",
    " ": "000000000000000", "V": "101101101101010", "C": "111100100100111", "m": "000111111101101",
    "T": "111010010010010", "R": "110101110101101", "U": "101101101101111", "E": "111100110100111",
    "F": "111100110100100", "P": "111101111100100", "N": "101111111111101", "O": "111101101101111",
    "H": "101101111101101", "L": "100100100100111", "D": "110101101101110", "A": "010101111101101",
    "S": "111100111001111", "G": "111100101101111", "I": "111010010010111", "W": "101101111111101",
    "X": "101101010101101", "Y": "101101010010010", "K": "101101110101101", "M": "101111111101101",
    "B": "110101110101110", "Z": "111001010100111", "J": "001001001101111", "Q": "111101101111001",
    "%": "101001010100101", ":": "000010000010000", "/": "001001010100100", "(": "010100100100010",
    ")": "010001001001010", "+": "000010111010000", "=": "000111000111000", ",": "000000000010010",
}


def draw_text(img, x, y, text, colour=(255, 255, 255), scale=2):
    """Writes text (upper case, digits, . , - % : / ( ) + =) with its top left corner at (x, y)."""
    h, w, _ = img.shape
    for k, ch in enumerate(str(text).upper()):
        glyph = _FONT.get(ch, _FONT[" "])
        for i, bit in enumerate(glyph):
            if bit != "1":
                continue
            gx, gy = x + (4 * k + i % 3) * scale, y + (i // 3) * scale
            if 0 <= gx and gx + scale <= w and 0 <= gy and gy + scale <= h:
                img[gy:gy + scale, gx:gx + scale] = colour


def draw_ring(img, cx, cy, radius, colour=(255, 0, 255), width=2):
    h, w, _ = img.shape
    yy, xx = np.ogrid[:h, :w]
    d = np.sqrt((xx - cx) ** 2 + (yy - cy) ** 2)
    img[(d >= radius - width / 2) & (d <= radius + width / 2)] = colour


class TopView:
    """A top view (x right, y up) of world points at `resolution` m per pixel, the highest point of
    each pixel on top, coloured by any per-point RGB; marks (rings with labels) at world positions.
    The frame is fixed by `bounds` ((xmin, ymin), (xmax, ymax)) or by the points."""

    def __init__(self, xyz, resolution=0.02, bounds=None, margin=0.3):
        self.xyz = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
        if len(self.xyz) == 0:
            raise ValueError("no points to draw")
        self.res = float(resolution)
        if bounds is None:
            mn, mx = self.xyz[:, :2].min(axis=0) - margin, self.xyz[:, :2].max(axis=0) + margin
        else:
            mn, mx = np.asarray(bounds[0], float), np.asarray(bounds[1], float)
        self.mn = mn
        self.w = int(np.ceil((mx[0] - mn[0]) / self.res)) + 1
        self.h = int(np.ceil((mx[1] - mn[1]) / self.res)) + 1
        if self.w * self.h > 25e6:
            raise ValueError("picture too large: raise the resolution")

    def pixel(self, x, y):
        return (x - self.mn[0]) / self.res, self.h - 1 - (y - self.mn[1]) / self.res

    def render(self, colours, legend=None, emphasis=None):
        """colours: (N, 3) uint8 per point. emphasis: optional (N,) bool; those points are drawn last
        and 3 x 3 pixels large (e.g. the hot points of a binarised map, so they stand out).
        Returns the (H, W, 3) image."""
        px, py = self.pixel(self.xyz[:, 0], self.xyz[:, 1])
        px, py = px.astype(int), py.astype(int)
        ok = (px >= 0) & (px < self.w) & (py >= 0) & (py < self.h)
        order = np.argsort(self.xyz[:, 2])
        order = order[ok[order]]
        img = np.full((self.h, self.w, 3), 24, dtype=np.uint8)
        colours = np.asarray(colours, dtype=np.uint8)
        img[py[order], px[order]] = colours[order]
        if emphasis is not None:
            sel = order[np.asarray(emphasis, dtype=bool)[order]]
            for dy in (-1, 0, 1):
                for dx in (-1, 0, 1):
                    qx, qy = px[sel] + dx, py[sel] + dy
                    m = (qx >= 0) & (qx < self.w) & (qy >= 0) & (qy < self.h)
                    img[qy[m], qx[m]] = colours[sel[m]]
        bar = int(round(1.0 / self.res))  # 1 m scale bar, lower left
        img[self.h - 14:self.h - 10, 10:10 + bar] = 255
        draw_text(img, 14 + bar, self.h - 18, "1 M")
        if legend:
            draw_text(img, 10, 8, legend)
        return img

    def mark(self, img, x, y, label, radius_m=0.6, colour=(255, 0, 255)):
        cx, cy = self.pixel(x, y)
        draw_ring(img, cx, cy, radius_m / self.res, colour)
        draw_text(img, int(cx + radius_m / self.res + 4), int(cy - 5), label, colour)


def colour_by(value, lo=None, hi=None, invalid=(70, 70, 70)):
    """Turbo colours for a value per point (NaN -> `invalid`), between percentiles 1 and 99 unless
    lo/hi are given. Returns ((N, 3) uint8, lo, hi)."""
    v = np.asarray(value, dtype=np.float64)
    finite = np.isfinite(v)
    if lo is None:
        lo = float(np.percentile(v[finite], 1)) if finite.any() else 0.0
    if hi is None:
        hi = float(np.percentile(v[finite], 99)) if finite.any() else 1.0
    c = turbo((np.nan_to_num(v, nan=lo) - lo) / max(hi - lo, 1e-9))
    c[~finite] = invalid
    return c, lo, hi
