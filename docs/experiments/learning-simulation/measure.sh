#!/bin/bash
# measure.sh PARAMS PROFILE N : mean ± sd, falls of N fresh trials (seeds 1000..)
p=$1; prof=$2; n=${3:-10}
for s in $(seq 1000 $((1000+n-1))); do gaitlab trial walk --params $p --profile $prof --seed $s --json; echo; done | python3 -c '
import sys,json,statistics as st
rs=[json.loads(l) for l in sys.stdin if l.strip()]
f=[r["fitness"] for r in rs]; falls=sum(1 for r in rs if r["fell"])
print(f"{sys.argv[1]}: {st.mean(f):.1f} ± {st.stdev(f):.1f} ({len(f)} trials, {falls} falls)")' $prof
