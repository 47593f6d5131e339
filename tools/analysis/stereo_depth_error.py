"""How far a realistic depth image is from the ideal one of the same trial.

Compares the pre-push depth of a trial pushed with realistic sensors with
that of the same trial (same scene, object, seed) pushed with ideal
sensors, over the pixels of each instance of the ground-truth mask, and
prints per instance: the share of its pixels with depth in both, the
median absolute error, and the shares off by more than 5 mm and 20 mm and
nearer than the ideal depth by more than 6 mm (the Katana segmentation's
minimum height: such table pixels stand above the table). It reads the
simulator's `truth/` and is a check on the sensor model, not part of any test.

    pip install numpy pillow
    cargo run --release -- push --object book --seed 100 --sensors realistic --no-video --out out/stereo/realistic
    cargo run --release -- push --object book --seed 100 --sensors ideal --no-video --out out/stereo/ideal
    python3 tools/analysis/stereo_depth_error.py out/stereo/realistic out/stereo/ideal

(`crates/sim/README.md`, the Bumblebee's `prefilter` row: the table is
instance 1, the object 4 on the Katana rig.)
"""
import sys

import numpy as np
from PIL import Image


def depth(trial, camera):
    return np.array(Image.open(f"{trial}/sensors/before/{camera}_depth.png")).astype(float)


def main(realistic, ideal, camera="bumblebee"):
    r, i = depth(realistic, camera), depth(ideal, camera)
    labels = np.array(Image.open(f"{ideal}/truth/masks/before_{camera}.png"))
    valid = (r > 0) & (i > 0)  # 16-bit millimetres, 0 = no depth
    err = r - i
    print("instance  pixels  with depth  median |e| (mm)  >5 mm  >20 mm  nearer >6 mm")
    for lab in np.unique(labels):
        inst = labels == lab
        both = valid & inst
        e = err[both]
        if e.size == 0:
            print(f"{lab:>8}  {inst.sum():>6}  {0:>10.3f}")
            continue
        a = np.abs(e)
        print(
            f"{lab:>8}  {inst.sum():>6}  {both.sum() / inst.sum():>10.3f}  {np.median(a):>15.1f}"
            f"  {np.mean(a > 5):>5.3f}  {np.mean(a > 20):>6.3f}  {np.mean(e < -6):>12.3f}"
        )


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    main(*sys.argv[1:])
