"""Where a campaign's CPU time goes, by caller: folds the stacks of a
`perf record --call-graph dwarf` profile of `afford campaign` into the
parts of a trial (`docs/performance.md`, "Background renders kept whole,
the remap's cells and an inline rounding").

Each sample is put in the first category whose function appears anywhere on
its stack, in this order: the background stills (`capture::background_with`),
the before/after stills (`capture::capture_stills`), perception
(`afford_perception::`), physics (`rapier3d`, `parry3d`); the remaining
samples inside a trial (`capture::run_trial_with`, whose video closure is
inlined into `simulate`) are the video frames, the rest is "other". The
stills and the video are split further by the innermost sensor step on the
stack (block matching, image noise, shadow rays, rendering), perception by
its module. Shares are of all samples.

    CARGO_PROFILE_RELEASE_DEBUG=line-tables-only cargo build --release --target-dir /tmp/tprof
    perf record -F 299 -e cpu-clock --call-graph dwarf,32768 -o /tmp/campaign.perf \
        /tmp/tprof/release/afford campaign --trials-per-object 1 --threads 1 --out /tmp/prof
    perf script -i /tmp/campaign.perf > /tmp/campaign.stacks
    python3 tools/analysis/campaign_profile.py /tmp/campaign.stacks
"""
import collections
import sys

CATEGORIES = [
    ("background", ["capture::background_with"]),
    ("stills", ["capture::capture_stills"]),
    ("perception", ["afford_perception::"]),
    ("physics", ["rapier3d::", "parry3d::"]),
    ("video", ["capture::run_trial_with"]),
]
SENSOR_STEPS = [
    ("block matching", ["stereo::"]),
    ("image noise", ["imaging::apply_noise"]),
    ("IR albedo", ["kinect::ir_albedo"]),
    ("Kinect model", ["kinect::kinect_depth"]),
    ("shadow rays", ["in_shadow"]),
    ("rendering", ["render::"]),
]
PERCEPTION = ["undistort", "graphcut", "segment", "tracking", "features", "cluster", "contact", "effect"]


def first(stack, table):
    for name, marks in table:
        if any(m in stack for m in marks):
            return name
    return None


def main(path):
    samples = [s for s in open(path, encoding="utf-8", errors="replace").read().split("\n\n") if s.strip()]
    top, sub = collections.Counter(), collections.Counter()
    for s in samples:
        stack = " | ".join(s.strip().split("\n")[1:])
        cat = first(stack, CATEGORIES) or "other"
        top[cat] += 1
        if cat in ("background", "stills", "video"):
            sub[(cat, first(stack, SENSOR_STEPS) or "rest")] += 1
        elif cat == "perception":
            mod = next((m for m in PERCEPTION if f"afford_perception::{m}" in stack), "rest")
            sub[(cat, mod)] += 1
    n = len(samples)
    print(f"{n} samples")
    for cat, k in top.most_common():
        print(f"{100 * k / n:5.1f} %  {cat}")
        for (c, step), m in sorted(sub.items(), key=lambda x: -x[1]):
            if c == cat:
                print(f"      {100 * m / n:5.1f} %  {step}")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
