#!/usr/bin/env python3
"""Could the real trials choose between independent searches? An offline
test on finished `gaitlab learn walk` runs of one robot (different seeds).

For each run and each generation G given, the N best gaits of generation G
by their simulated trial are measured once each on the run's robot, as a
real round of N would be (G = the run's h: its own first real round's
generation; smaller G: the budget split between two searches). Of every
pair of runs, the one whose round looked better (its best trial) is kept,
and its best.toml re-measure is what that choice would have walked. Prints
the mean over the pairs beside one search's mean.

    GAITLAB=target/release/gaitlab python3 basins.py 20,30,60 10 runs/base-heavy-battery-*
"""
import itertools, json, os, re, statistics, sys, tomllib
from headroom import GAITLAB, dimensions, measure


def main(generations, n, runs):
    dims = dimensions()
    rounds, finals = {}, {}
    for run in runs:
        config = tomllib.load(open(os.path.join(run, "config.toml"), "rb"))
        profile = config["real"].removeprefix("reality:")
        summary = open(os.path.join(run, "summary.md")).read()
        finals[run] = float(re.search(r"X\* re-measured\*\*[^|]*\| ([-0-9.]+)", summary).group(1))
        simulated = [json.loads(line) for line in open(os.path.join(run, "journal.jsonl"))
                     if '"role":"simulated"' in line]
        for g in generations:
            top = sorted((e for e in simulated if e["generation"] == g),
                         key=lambda e: (not e["fell"], e["fitness"]), reverse=True)[:n]
            rounds[(run, g)] = max(measure(dims, e["x"], profile, [800_000 + 1000 * g + i])
                                   for i, e in enumerate(top))
    print(f"one search: {statistics.mean(finals.values()):.0f} mm over {len(runs)} runs")
    for g in generations:
        chosen = [finals[a] if rounds[(a, g)] >= rounds[(b, g)] else finals[b]
                  for a, b in itertools.combinations(runs, 2)]
        print(f"the better of two by {n} gaits of generation {g}: {statistics.mean(chosen):.0f} mm")


if __name__ == "__main__":
    main([int(g) for g in sys.argv[1].split(",")], int(sys.argv[2]), sys.argv[3:])
