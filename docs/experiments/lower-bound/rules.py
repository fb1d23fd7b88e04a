# rules.py OUT.csv RUN...: X* by other rules over each run's measured gaits,
# every distinct choice re-measured on 5 fresh trials (seeds 4000..4004).
# RUN is a `gaitlab learn walk` folder named like AB-heavy-battery-3 (the
# profile and seed after the first dash); GAITLAB names the binary.
import json, sys, subprocess, statistics as st, os, math, csv
G = os.environ.get('GAITLAB', 'gaitlab')
out = sys.argv[1]
schema = subprocess.run([G, 'params', 'walk'], capture_output=True, text=True).stdout.splitlines()
dims = []
for line in schema:
    p = line.split()
    if len(p) > 5:
        try: dims.append((p[0], float(p[2]), float(p[3])))
        except ValueError: pass
def write(x, path):
    with open(path, 'w') as f:
        f.write('behaviour = "walk"\n')
        for (name, lo, hi), u in zip(dims, x):
            v = lo + min(max(u, 0), 1) * (hi - lo)
            f.write(f'{name} = {min(max(v, lo), hi)!r}\n')
def measure(path, prof):
    fs = []
    for s in range(4000, 4005):
        j = json.loads(subprocess.run([G, 'trial', 'walk', '--params', path, '--profile', prof, '--seed', str(s), '--json'], capture_output=True, text=True).stdout)
        fs.append(j['fitness'])
    return st.mean(fs)
w = csv.writer(open(out, 'w')); w.writerow(['run', 'rule', 'n', 'mean_learn', 'again5'])
for run in sys.argv[2:]:
    name = run.rstrip('/').split('/')[-1]
    prof = '-'.join(name.split('-')[1:-1])
    rs = [json.loads(l) for l in open(f'{run}/journal.jsonl')]
    real = [r for r in rs if r['role'] == 'real']
    last = max(r['iteration'] for r in real)
    xs = tuple(next(r['x'] for r in real if r['iteration'] == last))
    g = {}
    for r in real:
        if r['iteration'] != last: g.setdefault(tuple(r['x']), []).append(r['fitness'])
    # pooled within-gait sd
    ss = sum(sum((v - st.mean(f)) ** 2 for v in f) for f in g.values() if len(f) > 1)
    dof = sum(len(f) - 1 for f in g.values() if len(f) > 1)
    sd = math.sqrt(ss / dof) if dof else 0.0
    rules = {
        'current': xs,
        'mean': max(g, key=lambda x: st.mean(g[x])),
        'lcb1': max(g, key=lambda x: st.mean(g[x]) - sd / math.sqrt(len(g[x]))),
        'lcb2': max(g, key=lambda x: st.mean(g[x]) - 2 * sd / math.sqrt(len(g[x]))),
    }
    cache = {}
    for rule, x in rules.items():
        if x not in cache:
            path = f'/tmp/gexp/rules-gait.toml'; write(x, path); cache[x] = measure(path, prof)
        f = g.get(x, [])
        w.writerow([name, rule, len(f), round(st.mean(f), 1) if f else '', round(cache[x], 1)])
    print(name, {r: round(cache[x]) for r, x in rules.items()}, flush=True)
