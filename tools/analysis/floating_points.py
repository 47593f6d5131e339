"""Points of a Katana object cloud that float above the object.

Reads the `object_before.ply` clouds that `afford perceive` writes per trial
(table frame, metres) and prints per object the share of each cloud's
points more than 3 cm above the cloud's median height, split into those
over the footprint of the rest of the cloud (within its x-y bounding box
grown by 1 cm: a layer of stereo matches one period of a repeated print
off) and those beside it (towards the arm, which enters the cluster through
the tool at the push start). A check on the segmented clouds, not part of
any test.

With the campaign's trial folders as a second argument it also projects the
floating points into the Bumblebee image and counts the simulator's true
instance at their pixels (`truth/masks/before_bumblebee.png`: 1 table,
3 arm, 4 object; ground truth, read here to diagnose only) and, for those
on the arm, whether the background frame has any depth within 2 px (the
static-scene step removes a point only where it has).

    pip install numpy pillow
    afford campaign --sensors realistic --keep-frames --out out/k
    afford perceive --frames out/k/trials --out out/k-ls
    python3 tools/analysis/floating_points.py out/k-ls out/k/trials
"""
import glob
import json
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


def truth_at(cloud_path, trials, pts):
    """True instance ids at the pixels of `pts` and, for arm pixels, whether
    the background depth has a value within 2 px."""
    from PIL import Image

    name = cloud_path.split("/")[-2]
    cam = json.load(open(f"{trials}/{name}/sensors/cameras/bumblebee.json"))
    w2c, k = np.array(cam["world_to_camera"]), cam["intrinsics"]
    ids = np.array(Image.open(f"{trials}/{name}/truth/masks/before_bumblebee.png"))
    bg = np.array(Image.open(f"{trials}/{name}/sensors/background/bumblebee_depth.png"))
    pc = pts @ w2c[:3, :3].T + w2c[:3, 3]
    u = np.clip(np.round(k["fx"] * pc[:, 0] / pc[:, 2] + k["cx"]).astype(int), 0, ids.shape[1] - 1)
    v = np.clip(np.round(k["fy"] * pc[:, 1] / pc[:, 2] + k["cy"]).astype(int), 0, ids.shape[0] - 1)
    arm_without_bg = sum(
        1 for uu, vv in zip(u, v) if ids[vv, uu] == 3 and not (bg[max(vv - 2, 0) : vv + 3, max(uu - 2, 0) : uu + 3] > 0).any()
    )
    return ids[v, u], arm_without_bg


def main():
    root = sys.argv[1]
    trials = sys.argv[2] if len(sys.argv) > 2 else None
    clouds = sorted(glob.glob(f"{root}/*/object_before.ply"))
    objects = sorted({p.split("/")[-2].split("-", 1)[1] for p in clouds})
    for obj in objects:
        over, beside = [], []
        counts, arm_without_bg = {1: 0, 3: 0, 4: 0}, 0
        for p in sorted(glob.glob(f"{root}/*-{obj}/object_before.ply")):
            pts = read_ply(p)
            z = pts[:, 2]
            high = z > np.median(z) + 0.03
            if trials and high.any():
                ids, n = truth_at(p, trials, pts[high])
                arm_without_bg += n
                for i in ids:
                    counts[int(i)] = counts.get(int(i), 0) + 1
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
        if trials and sum(counts.values()):
            print(
                f"{'':17} floating points on the true table / arm / object: {counts.get(1, 0)} / {counts.get(3, 0)} / "
                f"{counts.get(4, 0)}; arm points without background depth within 2 px: {arm_without_bg}"
            )


if __name__ == "__main__":
    main()
