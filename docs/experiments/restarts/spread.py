#!/usr/bin/env python3
"""Did a `gaitlab learn walk` run's search restart, and what did its last
real evaluation measure?

For each run folder given, from its journal.jsonl: the RMS distance from
their mean (in the unit cube) of the generation its first real evaluation
picked from (generation h) and of the first one bred after it (h + 1), the
largest standard deviation along one axis of generation h (the sample
covariance's top eigenvalue, which the restart's trigger reads from CMA-ES's
own distribution), and how many gaits of the last real evaluation were new.
A restart shows as generation h + 1 about as wide as the first generation
(0.22 for walking: a step of 0.05 in each of 19 parameters). One CSV row
per run goes to standard output.

    python3 spread.py runs/learn-walk-*
"""
import csv, json, math, os, sys, tomllib


def rms_spread(xs):
    n = len(xs[0])
    mean = [sum(x[i] for x in xs) / len(xs) for i in range(n)]
    return math.sqrt(sum((x[i] - mean[i]) ** 2 for x in xs for i in range(n)) / len(xs))


def widest_sd(xs):
    """The square root of the sample covariance's largest eigenvalue (power
    iteration: the covariance is symmetric and positive semi-definite)."""
    n = len(xs[0])
    mean = [sum(x[i] for x in xs) / len(xs) for i in range(n)]
    d = [[x[i] - mean[i] for i in range(n)] for x in xs]
    c = [[sum(r[i] * r[j] for r in d) / (len(xs) - 1) for j in range(n)] for i in range(n)]
    v, norm = [1.0] * n, 0.0
    for _ in range(300):
        w = [sum(c[i][j] * v[j] for j in range(n)) for i in range(n)]
        norm = math.sqrt(sum(t * t for t in w))
        v = [t / norm for t in w]
    return math.sqrt(norm)


def main(runs):
    out = csv.writer(sys.stdout)
    out.writerow(["run", "spread_h", "spread_h_plus_1", "widest_sd_h", "new_gaits_last_round"])
    for run in runs:
        config = tomllib.load(open(os.path.join(run, "config.toml"), "rb"))
        h, rounds = config["h"], config["rounds"]
        population = config["population"]
        generations, real = {}, []
        for line in open(os.path.join(run, "journal.jsonl")):
            e = json.loads(line)
            if e["role"] == "simulated":
                generations.setdefault(e["generation"], []).append(e["x"])
            elif e["role"] == "real":
                real.append(e)
        # The learning rounds' iterations; the re-measure of best.toml comes after.
        iterations = sorted({e["iteration"] for e in real})[:rounds]
        last = [tuple(e["x"]) for e in real if e["iteration"] == iterations[-1]]
        before = {tuple(e["x"]) for e in real if e["iteration"] < iterations[-1]}
        picked, bred = generations[h][:population], generations[h + 1][:population]
        out.writerow([
            os.path.basename(os.path.normpath(run)),
            f"{rms_spread(picked):.3f}",
            f"{rms_spread(bred):.3f}",
            f"{widest_sd(picked):.3f}",
            len(set(last) - before),
        ])


if __name__ == "__main__":
    main(sys.argv[1:])
