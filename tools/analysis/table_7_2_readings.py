"""Compares runs of `afford reproduce table-7.2` under different readings.

Each argument is `NAME=FOLDER`, a name for the reading and the `--out`
folder of its run. Prints, as Markdown, the band counts of every run (within
one thesis s.d., above, below, within or above) and, per learner, the cells
within or above the band. The tables of `docs/results/table-7.2.md` come
from this script.

    python3 tools/analysis/table_7_2_readings.py \
        'authors-code (default)=out/table-7.2' 'phase-time=out/t72-phase-time' ...
"""
import csv
import sys
from collections import Counter, defaultdict


def load(folder):
    with open(f"{folder}/results.csv", newline="") as f:
        return list(csv.DictReader(f))


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    runs = [(a.split("=", 1)[0], load(a.split("=", 1)[1])) for a in sys.argv[1:]]
    print("| reading | within one s.d. | above | below | **within or above** |")
    print("| --- | --- | --- | --- | --- |")
    for name, rows in runs:
        c = Counter(r["band"] for r in rows)
        n = len(rows)
        ok = c["within"] + c["above"]
        print(f"| {name} | {c['within']} | {c['above']} | {c['below']} | **{ok} of {n}** |")
    print()
    learners = list(dict.fromkeys(r["learner"] for r in runs[0][1]))
    print("| learner | " + " | ".join(name for name, _ in runs) + " |")
    print("| --- |" + " --- |" * len(runs))
    for learner in learners:
        cells = []
        for _, rows in runs:
            mine = [r for r in rows if r["learner"] == learner]
            cells.append(f"{sum(r['band'] != 'below' for r in mine)} / {len(mine)}")
        print(f"| {learner} | " + " | ".join(cells) + " |")
    print()
    # Cells below the band in the first run, with every run's mean beside them.
    print("| cell | thesis | " + " | ".join(name for name, _ in runs) + " |")
    print("| --- | --- |" + " --- |" * len(runs))
    index = [defaultdict(dict) for _ in runs]
    for i, (_, rows) in enumerate(runs):
        for r in rows:
            index[i][(r["regime"], r["dataset"], r["learner"])] = r
    for r in runs[0][1]:
        if r["band"] != "below":
            continue
        key = (r["regime"], r["dataset"], r["learner"])
        marks = []
        for i in range(len(runs)):
            o = index[i].get(key)
            if not o:
                marks.append("—")
                continue
            arrow = {"below": "↓", "above": "↑"}.get(o["band"], "")
            marks.append(f"{100 * float(o['mean']):.1f}{arrow}")
        thesis = f"{100 * float(r['thesis_mean']):.0f}±{100 * float(r['thesis_sd']):.0f}"
        print(f"| `{key[0]}` {key[1]} {key[2]} | {thesis} | " + " | ".join(marks) + " |")


if __name__ == "__main__":
    main()
