#!/bin/bash
# `mintet run` on the medium suite, two code versions alternating, each from its own copy of the tree:
#   ray-private-ab.sh OLD_TREE NEW_TREE ROUNDS [local]
# Each round runs OLD then NEW on a private Ray of 2 workers, after an in-process pair when "local" is given.
# The trees: `git archive REV | tar -x -C DIR`, mintet/islands -> ../islands, mintet/cli -> ../cli, and a
# compiled mintet/_core*.so copied in; medium.toml: bench_runner.py's MEDIUM with sets = 1000.
old=$1; new=$2; rounds=$3; with_local=$4
run() { # tree executor tag
  local out=/tmp/ab/out-$(basename "$1")-$3
  rm -rf "$out"
  local t0=$(date +%s.%N)
  local line=$(PYTHONPATH=$1 /tmp/venv-plain/bin/python -m mintet.cli.main run /tmp/ab/medium.toml --out "$out" --executor $2 --workers 2 2>&1 | tail -1)
  local t1=$(date +%s.%N)
  printf "%s %-5s %-5s wall %6.1f s  load %s | %s\n" "$3" "$(basename "$1")" "$2" "$(echo "$t1 - $t0" | bc)" "$(cut -d' ' -f1 /proc/loadavg)" "$line"
}
echo "start $(date) load $(cat /proc/loadavg)"
for i in $(seq 1 "$rounds"); do
  if [ "$with_local" = local ]; then run "$old" local L$i; run "$new" local L$i; fi
  run "$old" ray R$i; run "$new" ray R$i
done
echo "end $(date) load $(cat /proc/loadavg)"
