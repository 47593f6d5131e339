"""Points of a Katana object cloud that float above the object.

Reads the `object_before.ply` clouds that `afford perceive` writes per trial
(table frame, metres) and prints per object the share of each cloud's
points more than 3 cm above the cloud's median height, split into those
over the footprint of the rest of the cloud (within its x-y bounding box
grown by 1 cm: a layer of stereo matches one period of a repeated print
off) and those beside it (towards the arm, which enters the cluster through
the tool at the push start). A check on the segmented clouds, not part of
any test.

    pip install numpy
    afford campaign --sensors realistic --keep-frames --out out/k
    afford perceive --frames out/k/trials --out out/k-ls
    python3 tools/analysis/floating_points.py out/k-ls
"""
import glob
import sys

import numpy as np


def read_ply(path):
    data = open(path, "rb").read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode()
    n = int(next(l for l in header.splitlines() if l.startswith("element vertex")).split()[2])
    props = [l.split() for l in header.splitlines() if l.startswith("property")]
    if "ascii" in header:
        arr = np.loadtxt(data[end:].decode().splitlines()[:n], ndmin=2)
    else:
        arr = np.frombuffer(data[end : end + n * 4 * len(props)], dtype="<f4").reshape(n, len(props))
    return arr[:, :3]


def main():
    root = sys.argv[1]
    clouds = sorted(glob.glob(f"{root}/*/object_before.ply"))
    objects = sorted({p.split("/")[-2].split("-", 1)[1] for p in clouds})
    for obj in objects:
        over, beside = [], []
        for p in sorted(glob.glob(f"{root}/*-{obj}/object_before.ply")):
            pts = read_ply(p)
            z = pts[:, 2]
            high = z > np.median(z) + 0.03
            body = pts[~high]
            lo, hi = body[:, :2].min(axis=0) - 0.01, body[:, :2].max(axis=0) + 0.01
            inside = np.all((pts[:, :2] >= lo) & (pts[:, :2] <= hi), axis=1)
            over.append(np.mean(high & inside))
            beside.append(np.mean(high & ~inside))
        over, beside = np.array(over), np.array(beside)
        print(
            f"{obj:17} {len(over):3} clouds  floating over the object: median {np.median(over):.3f} "
            f"max {over.max():.3f} (> 5 % in {np.sum(over > 0.05)})   beside it: median {np.median(beside):.3f} "
            f"max {beside.max():.3f} (> 5 % in {np.sum(beside > 0.05)})"
        )


if __name__ == "__main__":
    main()
