#!/usr/bin/env python3
"""Alternated criterion pairs of two benchmark binaries (before / after).

Runs OLD then NEW in turn ROUNDS times with the same criterion filter and
prints each benchmark's point estimates and the after/before ratio per
pair, so the ratio holds when the machine's speed drifts between runs.

Build the two binaries first, e.g. for afford-sim's `sim` bench:

    git checkout OLD && cargo bench -p afford-sim --bench sim --no-run   # prints the binary's path
    cp target/release/deps/sim-<hash> /tmp/sim-old
    git checkout NEW && cargo bench -p afford-sim --bench sim --no-run
    cp target/release/deps/sim-<hash> /tmp/sim-new
    cd crates/sim && python3 ../../tools/analysis/criterion_pairs.py \\
        /tmp/sim-old /tmp/sim-new 'kinect parts/model|over the static layer' 4

(run from the bench's crate directory, where its scenes resolve).
"""
import re
import statistics
import subprocess
import sys
from collections import defaultdict

UNITS = {"ns": 1e-6, "µs": 1e-3, "us": 1e-3, "ms": 1.0, "s": 1e3}


def run(binary, pattern):
    out = subprocess.run(
        [binary, "--bench", "--noplot", "--warm-up-time", "1", "--measurement-time", "3", pattern],
        capture_output=True, text=True, check=True,
    ).stdout
    times, name = {}, None
    for line in out.splitlines():
        m = re.match(r"^(\S.*?)\s*$", line)
        if m and not line.startswith(" ") and "time:" not in line and not line.startswith(("Benchmarking", "Found", "Gnuplot", "  ")):
            name = m.group(1)
        t = re.search(r"time:\s+\[\S+ \S+ (\S+) (\S+)", line)
        if t and name and name not in times:
            times[name] = float(t.group(1)) * UNITS[t.group(2)]
    return times


def main():
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    old, new, pattern, rounds = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
    got = defaultdict(lambda: {"old": [], "new": []})
    for _ in range(rounds):
        for label, binary in (("old", old), ("new", new)):
            for name, ms in run(binary, pattern).items():
                got[name][label].append(ms)
    for name, v in got.items():
        ratios = [b / a for a, b in zip(v["old"], v["new"])]
        print(name)
        print("  before (ms):", ", ".join(f"{x:.2f}" for x in v["old"]))
        print("  after  (ms):", ", ".join(f"{x:.2f}" for x in v["new"]))
        print("  after / before:", ", ".join(f"{r:.3f}" for r in ratios),
              f"(median {statistics.median(ratios):.3f})")


if __name__ == "__main__":
    main()
