#!/usr/bin/env python3
"""What a `gaitlab learn walk` run chose against what it could have chosen.

For each run folder given (made with `--real reality:P --out DIR`, the
profile P read from its config.toml), every gait the run measured for real
is measured again on K fresh trials of the same stand-in robot (default 5);
the best of them by that mean (an oracle's choice among the gaits the
learner already had) is then measured on 10 more trials it was not chosen
by. It also reports how many new gaits the last real evaluation measured and
the spread of the final simulated population around its mean (RMS distance
in the unit cube). One CSV row per run goes to standard output.

    GAITLAB=target/release/gaitlab python3 headroom.py runs/learn-walk-*

The trial seeds (900000 + 1000 * gait + k and 950000 + k) are far from the
learner's, so these trials are fresh.
"""
import csv, json, math, os, re, statistics, subprocess, sys, tomllib

GAITLAB = os.environ.get("GAITLAB", "gaitlab")
K = int(os.environ.get("K", "5"))


def dimensions():
    out = subprocess.run([GAITLAB, "params", "walk"], capture_output=True, text=True, check=True)
    dims = []
    for line in out.stdout.splitlines()[3:]:
        fields = line.split()
        if len(fields) >= 6:
            dims.append((fields[0], float(fields[2]), float(fields[3])))
    return dims


def measure(dims, x, profile, seeds):
    """The mean fitness of the unit-cube point x over one trial per seed."""
    path = f"/tmp/headroom-{os.getpid()}.toml"
    with open(path, "w") as f:
        f.write('behaviour = "walk"\n')
        for (name, lo, hi), u in zip(dims, x):
            f.write(f"{name} = {min(hi, max(lo, lo + u * (hi - lo)))!r}\n")
    values = []
    for seed in seeds:
        out = subprocess.run(
            [GAITLAB, "trial", "walk", "--params", path, "--profile", profile,
             "--seed", str(seed), "--json"],
            capture_output=True, text=True, check=True)
        values.append(json.loads(out.stdout)["fitness"])
    os.remove(path)
    return statistics.mean(values)


def main(runs):
    dims = dimensions()
    rows = []
    for run in runs:
        config = tomllib.load(open(os.path.join(run, "config.toml"), "rb"))
        profile = config["real"].removeprefix("reality:")
        summary = open(os.path.join(run, "summary.md")).read()
        journal = [json.loads(line) for line in open(os.path.join(run, "journal.jsonl"))]
        real = [e for e in journal if e["role"] == "real"]
        rounds = sorted({e["iteration"] for e in real})[:-1]  # the last: the re-measure
        seen, new = {}, []
        for iteration in rounds:
            fresh = 0
            for e in (e for e in real if e["iteration"] == iteration):
                key = tuple(e["x"])
                fresh += key not in seen
                seen.setdefault(key, []).append(e["fitness"])
            new.append(fresh)
        last = max(e["generation"] for e in journal if e["role"] == "simulated")
        xs = [e["x"] for e in journal if e["role"] == "simulated" and e["generation"] == last]
        mean = [sum(c) / len(xs) for c in zip(*xs)]
        spread = math.sqrt(sum(sum((a - m) ** 2 for a, m in zip(x, mean)) for x in xs) / len(xs))
        scored = [(measure(dims, x, profile, [900_000 + 1000 * i + k for k in range(K)]), x)
                  for i, x in enumerate(seen)]
        best = max(scored)[1]
        again = measure(dims, best, profile, [950_000 + k for k in range(10)])
        remeasured = re.search(r"X\* re-measured\*\*[^|]*\| ([-0-9.]+) ± ([0-9.]+)", summary)
        rows.append({
            "real": profile, "seed": config["seed"],
            "best_remeasured_mean_mm": remeasured.group(1),
            "gaits_measured": len(seen), "last_round_new_gaits": new[-1],
            "most_trials_of_one_gait": max(len(v) for v in seen.values()),
            "final_population_spread": round(spread, 3),
            "oracle_choice_remeasured_mm": round(again, 1),
        })
    writer = csv.DictWriter(sys.stdout, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)


if __name__ == "__main__":
    main(sys.argv[1:])
