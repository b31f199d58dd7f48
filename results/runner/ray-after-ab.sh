#!/bin/bash
# `mintet run` with its defaults (a private Ray) on three small workloads, two code versions in turn:
#   ray-after-ab.sh OLD_TREE NEW_TREE ROUNDS [SCRATCH]
# The trees as in ray-private-ab.sh (a copy of the repository with its compiled mintet/_core*.so);
# /tmp/venv-plain: a Python with mintet's dependencies and not mintet itself.  The workloads, made in
# SCRATCH (default /tmp/ray-after) by NEW_TREE:
#   pieces  9 jobs: memetic, pulling and exact on three files (icosahedron STL, OBJ; sphere n = 60 CSV)
#   small   tests/bench/bench_runner.py's small suite, 2000 jobs of ~2 ms
#   medium  a resume of its medium suite with 40 of the 2000 jobs left (~15 ms each)
old=$1; new=$2; rounds=$3; dir=${4:-/tmp/ray-after}
py=/tmp/venv-plain/bin/python
mkdir -p "$dir/pieces"
( cd "$dir" && PYTHONPATH=$new $py - "$new" <<'EOF'
import sys, meshio
sys.path.insert(0, sys.argv[1] + "/tests/bench")
import bench_runner as b
from mintet.points import sphere, write_points
from mintet.problem import prepare
from mintet.solids import solid
P = solid("icosahedron")
for ext in ("stl", "obj"):
    meshio.write(f"pieces/ico.{ext}", meshio.Mesh(P, [("triangle", prepare(P).hull.facets)]))
write_points("pieces/s60.csv", sphere(60, 1))
open("pieces.toml", "w").write('name = "pieces"\n[[instances]]\nfiles = ["pieces/*.stl", "pieces/*.obj", '
                               '"pieces/*.csv"]\n[methods.memetic]\nkind = "memetic"\n[methods.pull]\n'
                               'kind = "baseline"\nbaseline = "pulling"\n[methods.exact]\nkind = "exact"\n'
                               'time_limit = 20\n')
open("small.toml", "w").write(b.SMALL.format(sets=1000))
open("medium.toml", "w").write(b.MEDIUM.format(sets=1000))
EOF
)
if [ ! -d "$dir/medium-partial" ]; then
  ( cd "$dir" && PYTHONPATH=$new $py -m mintet.cli.main run medium.toml --out medium-full --executor local > /dev/null 2>&1 )
  cp -r "$dir/medium-full" "$dir/medium-partial"
  PYTHONPATH=$new $py - "$dir/medium-partial" <<'EOF'
import sys
from mintet.islands.store import Store, read_runs_table
s = Store(sys.argv[1])
ids = read_runs_table(sys.argv[1]).column("job_id").to_pylist()
with s.lock():
    s.scan(ids)
    s.drop(set(ids[-40:]))
EOF
fi
run() { # tree suite tag [resume-from]
  local out=$dir/out-$(basename "$1")-$2
  rm -rf "$out"; [ -n "$4" ] && cp -r "$4" "$out"
  local t0=$(date +%s.%N)
  local line=$(cd "$dir" && PYTHONPATH=$1 $py -m mintet.cli.main run "$2.toml" --out "$out" --workers 2 2>&1 | tail -1)
  local t1=$(date +%s.%N)
  printf "%s %-4s %-7s wall %6.2f s  load %s | %s\n" "$3" "$(basename "$1")" "$2" "$(echo "$t1 - $t0" | bc)" \
    "$(cut -d' ' -f1 /proc/loadavg)" "$(echo "$line" | grep -o '[0-9]* run now.*')"
}
echo "start $(date) load $(cat /proc/loadavg)"
for i in $(seq 1 "$rounds"); do
  for s in pieces small; do run "$old" $s R$i; run "$new" $s R$i; done
  run "$old" medium R$i "$dir/medium-partial"; run "$new" medium R$i "$dir/medium-partial"
done
echo "end $(date) load $(cat /proc/loadavg)"
