"""The demo's pictures for a rescue team (tools/rc demo): shaded top views with temperature colour
and numbered victims, an oblique 3D view of the thermography map, and per victim the thermal
frames that saw it and its 3D cluster from two angles. numpy only (rcimage writes the PNGs)."""
import math

import numpy as np

import rcimage

# Temperature palette (degC -> RGB), piecewise linear: room temperatures in pale cold tones so the
# structure's shading still reads through them, body and machine temperatures in saturated warm ones.
_STOPS = [(12.0, (40, 70, 170)), (18.0, (90, 130, 200)), (22.0, (160, 185, 210)), (26.0, (225, 205, 120)),
          (30.0, (250, 150, 40)), (34.0, (230, 50, 30)), (38.0, (170, 0, 60)), (45.0, (255, 235, 255))]
T_LO, T_HI = _STOPS[0][0], _STOPS[-1][0]
UNSEEN = np.array([150, 150, 150], dtype=np.float64)


def palette(t):
    """(N,) degC -> (N, 3) float RGB in 0..255 (NaN -> UNSEEN)."""
    t = np.asarray(t, dtype=np.float64)
    xs = np.array([s[0] for s in _STOPS])
    out = np.empty(t.shape + (3,))
    for k in range(3):
        out[..., k] = np.interp(np.nan_to_num(t, nan=xs[0]), xs, [s[1][k] for s in _STOPS])
    out[~np.isfinite(t)] = UNSEEN
    return out


def legend_bar(height, width=26):
    """A vertical palette bar T_HI (top) .. T_LO with ticks and labels every 5 degC, RGB uint8."""
    ts = np.linspace(T_HI, T_LO, height)
    bar = np.full((height, width + 44, 3), 24, dtype=np.uint8)
    bar[:, 2:width] = palette(ts)[:, None, :].astype(np.uint8)
    for c in range(15, int(T_HI) + 1, 5):
        y = int(round((T_HI - c) / (T_HI - T_LO) * (height - 1)))
        bar[max(0, y - 1):y + 1, 0:width + 4] = 255
        rcimage.draw_text(bar, width + 8, max(0, y - 5), "%d" % c, scale=2)
    return bar


def label(img, x, y, text, colour=(255, 255, 255), scale=3, box=(0, 0, 0)):
    """Text with a dark box behind it (readable on any background)."""
    w, h = 4 * scale * len(text) + 2 * scale, 7 * scale
    H, W, _ = img.shape
    x, y = int(x), int(y)
    x0, y0, x1, y1 = max(0, x - scale), max(0, y - scale), min(W, x + w), min(H, y + h)
    if x1 > x0 and y1 > y0:
        img[y0:y1, x0:x1] = (0.35 * img[y0:y1, x0:x1] + 0.65 * np.array(box)).astype(np.uint8)
    rcimage.draw_text(img, x, y, text, colour, scale)


def disc(img, cx, cy, r, colour, width=None):
    H, W, _ = img.shape
    yy, xx = np.ogrid[:H, :W]
    d = np.sqrt((xx - cx) ** 2 + (yy - cy) ** 2)
    m = d <= r if width is None else (d >= r - width / 2) & (d <= r + width / 2)
    img[m] = colour


def _fill_max(a, valid, n=1):
    """Grows valid pixels into invalid neighbours (max of the valid ones), n times."""
    a, valid = a.copy(), valid.copy()
    for _ in range(n):
        best = np.where(valid, a, -np.inf)
        grown = best.copy()
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                grown = np.maximum(grown, np.roll(np.roll(best, dy, 0), dx, 1))
        new = ~valid & np.isfinite(grown)
        a[new] = grown[new]
        valid |= new
    return a, valid


def top_view(xyz, temperature, res=0.02, z_cut=1.9, bounds=None, mode="temperature", classes=None):
    """A top view at `res` m per pixel (x right, y up) of the points below z_cut: floor light, walls
    and tall things dark, hill-shaded from the height so the structure reads; where measured, the
    temperature colour of the warmest measured point of the pixel's column (mode "temperature": a
    warm body under a table shows; walls, seen from the side, colour their outline), or the
    coverage classes (mode "coverage": reachable seen = temperature colour, reachable not seen =
    magenta, out of reach = grey). Returns (image, transform) with transform(x, y) -> (px, py)."""
    xyz = np.asarray(xyz, dtype=np.float64)
    keep = xyz[:, 2] < z_cut
    p, t = xyz[keep], np.asarray(temperature, dtype=np.float64)[keep]
    cls = None if classes is None else np.asarray(classes)[keep]
    if bounds is None:
        mn, mx = p[:, :2].min(axis=0) - 0.4, p[:, :2].max(axis=0) + 0.4
    else:
        mn, mx = np.asarray(bounds[0], float), np.asarray(bounds[1], float)
    W, H = int(np.ceil((mx[0] - mn[0]) / res)) + 1, int(np.ceil((mx[1] - mn[1]) / res)) + 1
    px = ((p[:, 0] - mn[0]) / res).astype(np.int64)
    py = (H - 1 - (p[:, 1] - mn[1]) / res).astype(np.int64)
    ok = (px >= 0) & (px < W) & (py >= 0) & (py < H)
    px, py, p, t = px[ok], py[ok], p[ok], t[ok]
    if cls is not None:
        cls = cls[ok]
    floor = float(np.percentile(p[:, 2], 3))
    idx = py * W + px
    height = np.full(H * W, -np.inf)
    np.maximum.at(height, idx, p[:, 2])
    valid = np.isfinite(height)
    # The temperature of a pixel: the warmest measured point within 0.3 m of its top (a warm body
    # under nothing shows; a table top hides the floor's temperature under it).
    warm = np.full(H * W, -np.inf)
    sel = np.isfinite(t)
    np.maximum.at(warm, idx[sel], t[sel])
    if cls is not None:
        # Coverage: a pixel is "not seen" if any reachable point of it lacks a temperature and none has one.
        cbest = np.zeros(H * W, dtype=np.int8)
        np.maximum.at(cbest, idx[cls == 2], 2)
        np.maximum.at(cbest, idx[cls == 1], 3)  # seen wins over not seen
    height, valid = height.reshape(H, W), valid.reshape(H, W)
    warm = warm.reshape(H, W)
    # Close the map voxel's gaps (3 cm voxels at 2 cm pixels).
    height, filled = _fill_max(height, valid, 1)
    warm, _ = _fill_max(warm, np.isfinite(warm), 1)
    h = np.where(filled, height - floor, 0.0)
    # Base grey by height above the floor; hill shading from the height field.
    base = 222.0 - 150.0 * np.clip(h / 1.5, 0, 1)
    gy, gx = np.gradient(np.where(filled, height, floor), res)
    gx, gy = np.clip(gx, -4, 4), np.clip(gy, -4, 4)
    light = np.array([-1.0, 1.0, 1.2])
    light /= np.linalg.norm(light)
    n = np.stack([-gx, gy, np.ones_like(gx)], axis=-1)  # image y points down: world dH/dy = -gy
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    shade = np.clip(0.55 + 0.6 * (n @ light), 0.35, 1.15)
    grey = np.clip(base * shade, 0, 255)
    img = np.repeat(grey[..., None], 3, axis=2)
    if mode == "temperature":
        m = filled & np.isfinite(warm)
        col = palette(warm[m])
        s = shade[m][:, None]
        img[m] = np.clip(col * (0.55 + 0.45 * s), 0, 255)
    elif mode == "coverage":
        c = cbest.reshape(H, W)
        c, _ = _fill_max(c.astype(np.float64), c > 0, 1)
        seen = filled & (c == 3)
        gap = filled & (c == 2)
        img[seen] = np.clip(palette(np.where(np.isfinite(warm[seen]), warm[seen], 20.0)) *
                            (0.55 + 0.45 * shade[seen][:, None]), 0, 255)
        img[gap] = np.array([255, 0, 220]) * (0.6 + 0.4 * shade[gap][:, None])
    # Tall structure (walls, shelves above 1.2 m) black where no temperature colours it, so the
    # rooms' outlines read; no data (not scanned) hatched, so it is not taken for structure.
    tall = filled & (h > 1.2)
    if mode == "temperature":
        tall &= ~np.isfinite(warm)
    img[tall] = (0, 0, 0)
    yy, xx = np.mgrid[:H, :W]
    hatch = ((xx + yy) % 12) < 2
    img[~filled] = (40, 40, 46)
    img[~filled & hatch] = (62, 62, 70)
    img = img.astype(np.uint8)

    def tf(x, y):
        return (x - mn[0]) / res, H - 1 - (y - mn[1]) / res
    return img, tf


def decorate_top(img, tf, res, title, victims=(), truth=(), legend=True, note=None):
    """Adds victims (numbered markers with their temperature), true victims (white rings), a 1 m
    scale bar, the title and the palette; returns the new image."""
    for x, y in truth:
        cx, cy = tf(x, y)
        disc(img, cx, cy, 1.35 / res, (255, 255, 255), width=3)
    for num, x, y, peak in victims:
        cx, cy = tf(x, y)
        rr = 1.15 / res
        disc(img, cx, cy, rr, (0, 0, 0), width=8)
        disc(img, cx, cy, rr, (0, 255, 255), width=4)
        # The number in a tag on the ring (upper right), the peak temperature beside it.
        tx, ty = cx + 0.72 * rr, cy - 0.72 * rr
        disc(img, tx, ty, 22, (0, 0, 0))
        disc(img, tx, ty, 19, (0, 255, 255))
        rcimage.draw_text(img, int(tx - 2 * 4 * len(str(num)) + 2), int(ty - 10), str(num), (0, 0, 0), 4)
        # Beside the tag on the right, or on its left where the right would run off the picture.
        text = "%.1f C" % peak
        lx = tx + 28
        if lx + 4 * 3 * len(text) + 6 > img.shape[1]:
            lx = tx - 28 - 4 * 3 * len(text)
        label(img, lx, ty - 10, text, (0, 255, 255), 3)
    H, W, _ = img.shape
    bar = int(round(1.0 / res))
    img[H - 22:H - 14, 16:16 + bar] = 255
    label(img, 24 + bar, H - 30, "1 M", scale=3)
    top = np.full((44, W, 3), 24, dtype=np.uint8)
    rcimage.draw_text(top, 12, 8, title, scale=4)
    if note:
        rcimage.draw_text(top, 12, 32, note, (190, 190, 190), scale=2)
        top = np.concatenate([top, np.full((4, W, 3), 24, dtype=np.uint8)])
    out = np.concatenate([top, img], axis=0)
    if legend:
        lb = legend_bar(min(out.shape[0] - 150, 600))
        side = np.full((out.shape[0], lb.shape[1] + 16, 3), 24, dtype=np.uint8)
        side[60:60 + lb.shape[0], 8:8 + lb.shape[1]] = lb
        rcimage.draw_text(side, 8, 40, "C", scale=3)
        y = 70 + lb.shape[0]
        side[y:y + 16, 10:34] = UNSEEN.astype(np.uint8)
        rcimage.draw_text(side, 8, y + 22, "NOT", scale=2)
        rcimage.draw_text(side, 8, y + 36, "MEAS.", scale=2)
        out = np.concatenate([out, side], axis=1)
    return out


def render(xyz, colours, eye, target, width, height, fov_deg=50.0, point_m=0.035, up=(0.0, 0.0, 1.0),
           edl=True, background=(24, 24, 24), fit=False, project=None):
    """A perspective picture of coloured points: each point a square of point_m metres at its
    depth, a z-buffer, and eye-dome lighting (darkening where the depth steps away), so shapes
    read without normals. fit: the focal length and centre chosen so that the points fill the
    picture (fov_deg ignored). project: a list that receives the projection function
    (world xyz -> pixel x, y, depth). Returns (H, W, 3) uint8."""
    xyz = np.asarray(xyz, dtype=np.float64)
    eye, target, up = np.asarray(eye, float), np.asarray(target, float), np.asarray(up, float)
    f = target - eye
    f /= np.linalg.norm(f)
    r = np.cross(f, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    rel = xyz - eye
    z = rel @ f
    ok = z > 0.2
    rel, z, col = rel[ok], z[ok], np.asarray(colours)[ok]
    fpx = 0.5 * width / math.tan(math.radians(fov_deg) / 2)
    ccx, ccy = 0.5 * width, 0.5 * height
    if fit and len(z):
        a, b = (rel @ r) / z, (rel @ u) / z
        a0, a1 = np.percentile(a, [0.2, 99.8])
        b0, b1 = np.percentile(b, [0.2, 99.8])
        fpx = 0.94 * min(width / max(a1 - a0, 1e-6), height / max(b1 - b0, 1e-6))
        ccx, ccy = 0.5 * width - fpx * 0.5 * (a0 + a1), 0.5 * height + fpx * 0.5 * (b0 + b1)
    if project is not None:
        def proj(q, fpx=fpx, ccx=ccx, ccy=ccy):
            d = np.asarray(q, float) - eye
            zz = d @ f
            return ccx + fpx * (d @ r) / zz, ccy - fpx * (d @ u) / zz, zz
        project.append(proj)
    px = ccx + fpx * (rel @ r) / z
    py = ccy - fpx * (rel @ u) / z
    size = np.clip(np.ceil(fpx * point_m / z), 1, 9).astype(np.int64)
    inside = (px > -10) & (px < width + 10) & (py > -10) & (py < height + 10)
    px, py, z, col, size = px[inside], py[inside], z[inside], col[inside], size[inside]
    depth = np.full(width * height, np.inf)
    who = np.full(width * height, -1, dtype=np.int64)
    ids = np.arange(len(z))
    x0, y0 = (px - size / 2).astype(np.int64), (py - size / 2).astype(np.int64)
    cand_pix, cand_z, cand_id = [], [], []
    for dy in range(int(size.max()) if len(size) else 0):
        for dx in range(int(size.max())):
            m = (size > dx) & (size > dy)
            qx, qy = x0[m] + dx, y0[m] + dy
            ok = (qx >= 0) & (qx < width) & (qy >= 0) & (qy < height)
            cand_pix.append((qy[ok] * width + qx[ok]))
            cand_z.append(z[m][ok])
            cand_id.append(ids[m][ok])
    if cand_pix:
        pix, zz, idv = np.concatenate(cand_pix), np.concatenate(cand_z), np.concatenate(cand_id)
        order = np.lexsort((zz, pix))
        pix, zz, idv = pix[order], zz[order], idv[order]
        first = np.ones(len(pix), dtype=bool)
        first[1:] = pix[1:] != pix[:-1]
        depth[pix[first]] = zz[first]
        who[pix[first]] = idv[first]
    img = np.empty((width * height, 3))
    img[:] = background
    hit = who >= 0
    img[hit] = col[who[hit]]
    img = img.reshape(height, width, 3)
    if edl:
        d = depth.reshape(height, width)
        ld = np.where(np.isfinite(d), np.log2(np.maximum(d, 1e-3)), np.inf)
        acc = np.zeros_like(ld)
        fin = np.isfinite(ld)
        for k in (1, 2):
            for dy, dx in ((-k, 0), (k, 0), (0, -k), (0, k)):
                nb = np.roll(np.roll(ld, dy, 0), dx, 1)
                diff = np.zeros_like(ld)
                both = fin & np.isfinite(nb)
                diff[both] = ld[both] - nb[both]
                acc += np.maximum(0.0, diff) / k
        shade = np.clip(np.exp(-4.0 * acc), 0.25, 1.0)
        shade = np.where(np.isfinite(ld), shade, 1.0)
        img = img * shade[..., None]
    return np.clip(img, 0, 255).astype(np.uint8)


def point_colours(xyz, temperature, floor=None, span_m=2.0):
    """Temperature colour where measured; elsewhere grey by height over span_m (dark low, light high)."""
    t = np.asarray(temperature, dtype=np.float64)
    z = np.asarray(xyz, dtype=np.float64)[:, 2]
    floor = float(np.percentile(z, 3)) if floor is None else floor
    g = 95 + 130 * np.clip((z - floor) / span_m, 0, 1)
    c = np.repeat(g[:, None], 3, axis=1)
    m = np.isfinite(t)
    c[m] = palette(t[m])
    return c


def oblique_view(xyz, temperature, z_cut=1.9, width=1800, height=1100, victims=(), colours=None, title=None,
                 direction=(-0.45, -0.9)):
    """The whole map from above one side (direction: from the centre towards the eye, in the plane),
    40 deg down, ceiling cut away, temperature-coloured (or
    by `colours`, per point); victims as numbered labels above their positions. Returns the image."""
    xyz = np.asarray(xyz, dtype=np.float64)
    keep = xyz[:, 2] < z_cut
    p, t = xyz[keep], np.asarray(temperature)[keep]
    if colours is not None:
        colours = np.asarray(colours)[keep]
    mn, mx = p.min(axis=0), p.max(axis=0)
    c = 0.5 * (mn + mx)
    c[2] = mn[2]
    span = mx[:2] - mn[:2]
    # From the south-west (-x, -y), far enough that the whole footprint fits a 45 deg field.
    direction = np.array([direction[0], direction[1], 0.0])
    direction /= np.linalg.norm(direction)
    dist = 0.75 * max(span[0], span[1])
    eye = c + direction * dist * math.cos(math.radians(40)) + np.array([0, 0, dist * math.sin(math.radians(40))])
    fov = 2 * math.degrees(math.atan(0.62 * max(span) / dist))
    proj = []
    img = render(p, colours if colours is not None else point_colours(p, t), eye, c, width, height,
                 point_m=0.045, fit=True, project=proj)
    if title:
        label(img, 12, 10, title, scale=3)
    # Victims: their numbers 0.8 m above them, with a leader line.
    for num, x, y, z, peak in victims:
        sx, sy, zz = proj[0]([x, y, z + 0.8])
        if zz <= 0:
            continue
        bx, by, _ = proj[0]([x, y, z])
        for k in range(30):  # a leader line from the label to the victim
            a = k / 29
            xx, yy = int(sx + a * (bx - sx)), int(sy + a * (by - sy))
            if 0 <= xx < width - 1 and 0 <= yy < height - 1:
                img[yy:yy + 2, xx:xx + 2] = (0, 255, 255)
        label(img, sx - 10, sy - 30, "%d  %.1f C" % (num, peak), (0, 255, 255), 4)
    return img


def cluster_views(xyz, temperature, centre, half_extent, size=(520, 420), title=None, toward_xy=None):
    """A victim's neighbourhood (its extent plus 0.4 m, up to 0.3 m above its top) from above and
    from the side at 30 deg (from toward_xy, e.g. where the robot passed, so that the wall it lies
    or sits against is behind it), side by side with a label row. Returns the image."""
    xyz = np.asarray(xyz, dtype=np.float64)
    cx, cy, cz = centre
    hx, hy = half_extent[0] + 0.4, half_extent[1] + 0.4
    m = (np.abs(xyz[:, 0] - cx) < hx) & (np.abs(xyz[:, 1] - cy) < hy) & (xyz[:, 2] < cz + half_extent[2] + 0.3)
    p, t = xyz[m], np.asarray(temperature)[m]
    W, H = size
    if len(p) == 0:
        return np.full((H, 2 * W, 3), 24, dtype=np.uint8)
    col = point_colours(p, t, floor=float(np.percentile(p[:, 2], 3)), span_m=0.7)
    reach = max(hx, hy)
    target = np.array([cx, cy, cz])
    top = render(p, col, target + np.array([0.0, -0.001, 3.0 * reach]), target, W, H, fov_deg=40, point_m=0.04,
                 up=(0.0, 1.0, 0.0))
    d = np.array([-0.5, -0.866])
    if toward_xy is not None and math.hypot(toward_xy[0] - cx, toward_xy[1] - cy) > 1e-3:
        d = np.array([toward_xy[0] - cx, toward_xy[1] - cy])
        d /= np.linalg.norm(d)
    side_eye = target + np.array([2.2 * reach * d[0], 2.2 * reach * d[1], 1.3 * reach])
    side = render(p, col, side_eye, target, W, H, fov_deg=45, point_m=0.04)
    rcimage.draw_text(top, 8, 8, "FROM ABOVE", scale=3)
    rcimage.draw_text(side, 8, 8, "FROM THE ROBOT SIDE (30 DEG)", scale=3)
    pic = np.concatenate([top, np.full((H, 6, 3), 60, dtype=np.uint8), side], axis=1)
    if title:
        head = np.full((30, pic.shape[1], 3), 24, dtype=np.uint8)
        rcimage.draw_text(head, 8, 6, title, (0, 255, 255), scale=3)
        pic = np.concatenate([head, pic], axis=0)
    return pic


def frame_crop(frame, centre_scene, half_extent, pad_px=14, crop_px=300):
    """A kept thermal frame that saw a victim: the box (centre +- half extent, scene frame)
    projected with the frame's true optical pose. Returns (picture, distance_m, peak_c, warm_px)
    with the picture the whole frame (box outlined) beside the padded crop (upscaled to about
    crop_px), both in the palette
    and turned so that the world's up is up (the camera is mounted in portrait); or None when the
    victim is not in front of the camera or its centre not inside the image."""
    T = frame["pose"]
    fx, fy, cx, cy = frame["K"]
    w, h = frame["w"], frame["h"]
    R, o = T[:3, :3], T[:3, 3]
    c = np.asarray(centre_scene, dtype=np.float64)
    corners = np.array([[c[0] + sx * half_extent[0], c[1] + sy * half_extent[1], c[2] + sz * half_extent[2]]
                        for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    q = (corners - o) @ R
    qc = (c - o) @ R
    if (q[:, 2] <= 0.2).any() or qc[2] <= 0.2:
        return None
    uc, vc = fx * qc[0] / qc[2] + cx, fy * qc[1] / qc[2] + cy
    if not (0 <= uc < w and 0 <= vc < h):
        return None
    u, v = fx * q[:, 0] / q[:, 2] + cx, fy * q[:, 1] / q[:, 2] + cy
    u0, u1 = int(max(0, u.min() - pad_px)), int(min(w, u.max() + pad_px))
    v0, v1 = int(max(0, v.min() - pad_px)), int(min(h, v.max() + pad_px))
    if u1 - u0 < 6 or v1 - v0 < 6:
        return None
    t = frame["q"].astype(np.float64).reshape(h, w) / 4.0 + 10.0
    peak = float(np.max(t[v0:v1, u0:u1]))
    warm_px = int((t[v0:v1, u0:u1] >= 28.0).sum())
    full = palette(t)
    box = np.zeros((h, w), dtype=bool)
    box[v0:v1, [u0, u1 - 1]] = True
    box[[v0, v1 - 1], u0:u1] = True
    full[box] = (0, 255, 255)
    crop = palette(t[v0:v1, u0:u1])
    # The world's up in the image (x right, y down): turn the pictures so that it points up.
    up = R.T @ np.array([0.0, 0.0, 1.0])
    if abs(up[0]) > abs(up[1]):
        k = 1 if up[0] > 0 else -1  # up to the right: turn a quarter counter-clockwise
    else:
        k = 0 if up[1] < 0 else 2
    full, crop = np.rot90(full, k), np.rot90(crop, k)
    scale = max(1, int(crop_px // max(crop.shape[0], crop.shape[1])))
    crop = np.repeat(np.repeat(crop, scale, axis=0), scale, axis=1)
    H = max(full.shape[0], crop.shape[0])
    pic = np.full((H, full.shape[1] + 8 + crop.shape[1], 3), 24.0)
    pic[:full.shape[0], :full.shape[1]] = full
    pic[:crop.shape[0], full.shape[1] + 8:] = crop
    return pic.astype(np.uint8), float(np.linalg.norm(c - o)), peak, warm_px
