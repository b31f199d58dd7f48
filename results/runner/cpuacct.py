"""cpuacct.py CMD...: run CMD, sample every process's CPU seconds from /proc every 0.1 s; print CPU by kind of process, and by thread for the driver and the Ray workers."""
import os, subprocess, sys, time
TICK = os.sysconf("SC_CLK_TCK")
def snap():
    out = {}
    for p in os.listdir("/proc"):
        if not p.isdigit():
            continue
        try:
            with open(f"/proc/{p}/stat") as f:
                st = f.read()
            with open(f"/proc/{p}/cmdline", "rb") as f:
                cmd = f.read().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        fields = st[st.rindex(")") + 2:].split()
        cpu = (int(fields[11]) + int(fields[12])) / TICK
        out[int(p)] = (cpu, cmd, st[st.index("(") + 1:st.rindex(")")])
    return out
def kind(pid, cmd, comm, driver):
    if pid == proc.pid: return "driver (mintet run)"
    if "ray::" in cmd or "default_worker" in cmd: return "ray worker"
    if "raylet" in cmd: return "raylet"
    if "gcs_server" in cmd: return "gcs_server"
    if "ray" in cmd and "python" in cmd and driver not in cmd: return "ray python (monitor, log, ...)"
    if driver in cmd: return "driver (mintet run)"
    return None
base = snap()
t0 = time.monotonic()
proc = subprocess.Popen(sys.argv[1:])
seen = {}
first_worker = None
threads = {}
wthreads = {}
while proc.poll() is None:
    s = snap()
    for pid, (cpu, cmd, comm) in s.items():
        if pid in base and base[pid][1] == cmd:
            cpu -= base[pid][0]
        seen[pid] = (cpu, cmd, comm)
        if first_worker is None and ("ray::" in cmd or "default_worker" in cmd):
            first_worker = time.monotonic() - t0
    wpids = [pid for pid, (_, cmd, _) in s.items() if "ray::" in cmd or "default_worker" in cmd]
    for wp in wpids:
        try:
            for t in os.listdir(f"/proc/{wp}/task"):
                with open(f"/proc/{wp}/task/{t}/stat") as f:
                    st = f.read()
                fields = st[st.rindex(")") + 2:].split()
                wthreads[(wp, t)] = ((int(fields[11]) + int(fields[12])) / TICK, st[st.index("(") + 1:st.rindex(")")])
        except OSError:
            pass
    try:
        for t in os.listdir(f"/proc/{proc.pid}/task"):
            with open(f"/proc/{proc.pid}/task/{t}/stat") as f:
                st = f.read()
            fields = st[st.rindex(")") + 2:].split()
            threads[t] = ((int(fields[11]) + int(fields[12])) / TICK, st[st.index("(") + 1:st.rindex(")")])
    except OSError:
        pass
    time.sleep(0.1)
wall = time.monotonic() - t0
tot = {}
for pid, (cpu, cmd, comm) in seen.items():
    k = kind(pid, cmd, comm, "mintet.cli.main")
    if k is None:
        if cpu > 0.3: k = f"other: {comm}"
        else: continue
    tot[k] = tot.get(k, 0) + cpu
print(f"wall {wall:.2f} s; CPU available {2*wall:.1f} s; first worker process seen at {first_worker}")
for k, v in sorted(tot.items(), key=lambda kv: -kv[1]):
    print(f"  {k:35s} {v:7.2f} s")
print(f"  {'(sum)':35s} {sum(tot.values()):7.2f} s; idle or unaccounted {2*wall - sum(tot.values()):.2f} s")

by = {}
for cpu, name in threads.values():
    by[name] = by.get(name, 0) + cpu
print("  driver threads: " + ", ".join(f"{k} {v:.2f}" for k, v in sorted(by.items(), key=lambda kv: -kv[1]) if v >= 0.05))

wby = {}
for cpu, name in wthreads.values():
    wby[name] = wby.get(name, 0) + cpu
print("  worker threads (all workers): " + ", ".join(f"{k} {v:.2f}" for k, v in sorted(wby.items(), key=lambda kv: -kv[1]) if v >= 0.05))
