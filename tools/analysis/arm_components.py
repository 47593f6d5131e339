"""How the arm's pixels link into regions in a KUKA trial's pre-push depth.

Segmentation (`crates/perception/src/segment.rs`, step 3a) links pixel-grid
neighbours closer than `link_distance` (2 cm) in 3-D and drops the regions
that reach the image border as the arm. This prints, for the arm's pixels
of the ground-truth instance mask (id 3) that have depth, the components
of that linking with the 8-neighbours and with a 2-pixel neighbourhood —
their sizes, their image rows, and whether they reach the border — and,
given `afford perceive`'s output for the trial, how many pixels of its
pre-push mask fall on each instance. Lens distortion is ignored (the
pipeline undistorts first), so the links are approximate. It reads the
simulator's `truth/` and is a check on perception, not part of any test.

    pip install numpy pillow scipy
    cargo run --release -- push --scene scenes/kuka.toml --object cookie_packet --pose flat_perpendicular \\
        --seed 104 --sensors realistic --video-size 320x240 --out out/arm/cpv104
    cargo run --release -- perceive --frames out/arm/cpv104 --out out/arm/cpv104-p
    python3 tools/analysis/arm_components.py out/arm/cpv104 out/arm/cpv104-p/cpv104

(`crates/perception/README.md`, the five-test-seed table: seed 104 against
seed 103. Instance ids: 0 nothing, 1 table, 2 rail, 3 arm, 4 object.)
"""
import json
import sys

import numpy as np
from PIL import Image
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

ARM = 3
LINK = 0.02  # SegmentParams::link_distance (m)
BORDER = 2  # SegmentParams::border_margin (pixels)


def components(points, sel, radius):
    """Components of the pixels `sel`, linking pixels within `radius` (L∞)
    whose points are closer than LINK."""
    h, w = sel.shape
    ys, xs = np.nonzero(sel)
    idx = -np.ones((h, w), int)
    idx[ys, xs] = np.arange(len(ys))
    rows, cols = [], []
    for dv in range(radius + 1):
        for du in range(-radius, radius + 1):
            if dv == 0 and du <= 0:
                continue
            y2, x2 = ys + dv, xs + du
            ok = (y2 < h) & (x2 >= 0) & (x2 < w)
            y1, x1, y2, x2 = ys[ok], xs[ok], y2[ok], x2[ok]
            ok = sel[y2, x2]
            y1, x1, y2, x2 = y1[ok], x1[ok], y2[ok], x2[ok]
            near = np.linalg.norm(points[y1, x1] - points[y2, x2], axis=-1) < LINK
            rows += list(idx[y1, x1][near])
            cols += list(idx[y2, x2][near])
    n = len(ys)
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    out = []
    for label in np.argsort(-np.bincount(labels)):
        yy, xx = ys[labels == label], xs[labels == label]
        border = yy.min() < BORDER or xx.min() < BORDER or yy.max() >= h - BORDER or xx.max() >= w - BORDER
        out.append((len(yy), int(yy.min()), int(yy.max()), bool(border)))
    return out


def main(trial, perceived=None, camera="kinect"):
    cam = json.load(open(f"{trial}/sensors/cameras/{camera}.json"))
    k = cam["intrinsics"]
    ids = np.array(Image.open(f"{trial}/truth/masks/before_{camera}.png"))
    depth = np.array(Image.open(f"{trial}/sensors/before/{camera}_depth.png")).astype(float) / 1000.0
    v, u = np.mgrid[0 : depth.shape[0], 0 : depth.shape[1]]
    points = np.stack([(u - k["cx"]) / k["fx"] * depth, (v - k["cy"]) / k["fy"] * depth, depth], -1)
    arm = (ids == ARM) & (depth > 0)
    print(f"arm pixels with depth: {arm.sum()} of {(ids == ARM).sum()}")
    for radius in (1, 2):
        print(f"components, {radius}-pixel neighbourhood (pixels, first row, last row, at the border):")
        for c in components(points, arm, radius)[:4]:
            print("   ", c)
    if perceived:
        mask = np.array(Image.open(f"{perceived}/mask_before.png")) > 0
        counts = {int(i): int((mask & (ids == i)).sum()) for i in np.unique(ids)}
        print(f"pre-push mask pixels per instance id: {counts}")


if __name__ == "__main__":
    main(*sys.argv[1:])
