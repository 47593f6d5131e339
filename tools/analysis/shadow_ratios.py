"""How dark a Katana object's cast shadow and its own faces are against the
Bumblebee's background frame (`crates/perception/README.md`, "A fourth try
at the Katana book").

The graph cut's background-difference term (`graphcut::graph_cut_with_background`)
scores a pixel by its residual against the background frame. This prints,
for a realistic Katana trial, the brightness ratio I / (g·B) of the
pre-push intensity image I to the background image B (g: the median ratio
over the table pixels, as the term fits its gain): the 5th, 50th and 95th
percentiles over the object's pixels, over the object's darker half (its
pixels below the object's median ratio), and over the table pixels within
25 px of the object's bounding box that are darker than 0.7 (its cast
shadow). It reads the simulator's `truth/` masks (id 1 table, 4 object)
and is a check on perception, not part of any test.

    pip install numpy pillow
    cargo run --release -- push --scene scenes/katana.toml --object book --seed 1 --sensors realistic --out out/shadow/book
    cargo run --release -- push --scene scenes/katana.toml --object drink_carton --seed 1 --sensors realistic --out out/shadow/drink_carton
    python3 tools/analysis/shadow_ratios.py out/shadow/book out/shadow/drink_carton
"""
import sys

import numpy as np
from PIL import Image

TABLE, OBJECT = 1, 4


def percentiles(x):
    return " ".join(f"{v:.2f}" for v in np.percentile(x, [5, 50, 95]))


def main(trials):
    for trial in trials:
        image = np.asarray(Image.open(f"{trial}/sensors/before/bumblebee_intensity.png"), float)
        background = np.asarray(Image.open(f"{trial}/sensors/background/bumblebee_intensity.png"), float)
        ids = np.asarray(Image.open(f"{trial}/truth/masks/before_bumblebee.png"))
        ratio = image / np.maximum(background, 1.0)
        ratio /= np.median(ratio[ids == TABLE])
        obj = ratio[ids == OBJECT]
        ys, xs = np.nonzero(ids == OBJECT)
        near = np.zeros(ids.shape, bool)
        near[max(ys.min() - 25, 0) : ys.max() + 25, max(xs.min() - 25, 0) : xs.max() + 25] = True
        table = ratio[(ids == TABLE) & near]
        shadow = table[table < 0.7]
        print(f"{trial}: ratio to the background, 5th / 50th / 95th percentile")
        print(f"  object             {percentiles(obj)}")
        print(f"  object darker half {percentiles(obj[obj < np.median(obj)])}")
        print(f"  cast shadow        {percentiles(shadow)} ({shadow.size} px, {shadow.size / table.size:.1%} of the table nearby)")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
