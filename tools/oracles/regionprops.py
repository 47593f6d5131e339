#!/usr/bin/env python3
"""Oracle for afford-perception's 2-D shape features O^a (thesis Sec. 6.2.1.2).

Writes simple fixture masks (rectangles, discs, ellipses, an L-shape, a ring,
degenerate single-pixel and single-row masks) as binary PNGs to
crates/perception/fixtures/masks/, then computes scikit-image `regionprops`
for every PNG in that folder -- including the rendered object masks written by
`cargo run -p afford-perception --example fixture_masks` -- and writes them to
crates/perception/fixtures/regionprops.json. All foreground pixels of a mask
are one region (label 1).

Usage (from the workspace root):
    pip install scikit-image numpy
    cargo run -p afford-perception --example fixture_masks
    python3 tools/oracles/regionprops.py
"""
import json
import os
import sys

import numpy as np
import skimage
from skimage import io, measure

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
FIX = os.path.join(ROOT, "crates", "perception", "fixtures")
MASKS = os.path.join(FIX, "masks")


def synthetic():
    h, w = 120, 160
    rr, cc = np.mgrid[0:h, 0:w]
    shapes = {}
    m = np.zeros((h, w), bool)
    m[20:60, 30:110] = True
    shapes["rect"] = m
    m = np.zeros((h, w), bool)
    m[50:53, 10:150] = True
    shapes["thin_rect"] = m
    shapes["disc"] = (rr - 60.3) ** 2 + (cc - 80.7) ** 2 <= 35.0**2
    shapes["small_disc"] = (rr - 10) ** 2 + (cc - 10) ** 2 <= 4.5**2
    t = np.deg2rad(30.0)
    x, y = cc - 80.0, rr - 60.0
    u, v = x * np.cos(t) + y * np.sin(t), -x * np.sin(t) + y * np.cos(t)
    shapes["ellipse_rot30"] = (u / 55.0) ** 2 + (v / 22.0) ** 2 <= 1.0
    shapes["ellipse_axis"] = ((cc - 80.0) / 20.0) ** 2 + ((rr - 60.0) / 45.0) ** 2 <= 1.0
    m = np.zeros((h, w), bool)
    m[10:100, 20:45] = True
    m[75:100, 20:120] = True
    shapes["l_shape"] = m
    d2 = (rr - 60) ** 2 + (cc - 80) ** 2
    shapes["ring"] = (d2 <= 40**2) & (d2 >= 25**2)
    m = np.zeros((h, w), bool)
    m[5, 7] = True
    shapes["pixel"] = m
    m = np.zeros((h, w), bool)
    m[30, 20:70] = True
    shapes["row"] = m
    # A region touching the image border.
    m = np.zeros((h, w), bool)
    m[0:30, 0:40] = True
    m[0:10, 40:90] = True
    shapes["border_corner"] = m
    return shapes


def main():
    os.makedirs(MASKS, exist_ok=True)
    for name, m in synthetic().items():
        io.imsave(os.path.join(MASKS, f"{name}.png"), (m * 255).astype(np.uint8), check_contrast=False)
    out = {"skimage_version": skimage.__version__, "masks": {}}
    for f in sorted(os.listdir(MASKS)):
        if not f.endswith(".png"):
            continue
        img = io.imread(os.path.join(MASKS, f))
        if img.ndim == 3:
            img = img[..., 0]
        label = (img > 0).astype(np.int32)
        props = measure.regionprops(label)
        if len(props) != 1:
            print(f"{f}: {len(props)} regions, skipped", file=sys.stderr)
            continue
        p = props[0]
        out["masks"][f] = {
            "area": float(p.area),
            "convex_area": float(p.area_convex),
            "eccentricity": float(p.eccentricity),
            "equivalent_diameter": float(p.equivalent_diameter_area),
            "extent": float(p.extent),
            "filled_area": float(p.area_filled),
            "major_axis_length": float(p.axis_major_length),
            "minor_axis_length": float(p.axis_minor_length),
            "perimeter": float(p.perimeter),
        }
    with open(os.path.join(FIX, "regionprops.json"), "w") as fh:
        json.dump(out, fh, indent=1, sort_keys=True)
        fh.write("\n")
    print(f"{len(out['masks'])} masks -> {os.path.join(FIX, 'regionprops.json')}")


if __name__ == "__main__":
    main()
