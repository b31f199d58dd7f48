#!/bin/bash
# OLD (84d24f6) and NEW (main: compaction beside Ray's shutdown, vectorised sort), in-process and on a private Ray, alternating.
cd /tmp/ab
run() { # code executor tag
  rm -rf /tmp/ab/out-$1-$3
  local t0=$(date +%s.%N)
  local line=$(PYTHONPATH=/tmp/ab/$1 /tmp/venv-plain/bin/python -m mintet.cli.main run /tmp/ab/medium.toml --out /tmp/ab/out-$1-$3 --executor $2 --workers 2 2>&1 | tail -1)
  local t1=$(date +%s.%N)
  printf "%s %-5s %-5s wall %6.1f s  load %s | %s\n" "$3" "$1" "$2" "$(echo "$t1 - $t0" | bc)" "$(cut -d' ' -f1 /proc/loadavg)" "$line"
}
echo "start $(date) load $(cat /proc/loadavg)"
for i in 1 2 3; do run old local L$i; run new2 local L$i; run old ray R$i; run new2 ray R$i; done
echo "end $(date) load $(cat /proc/loadavg)"
