"""Split a compacted medium folder into 20 parts (as a Ray run of 20 batches leaves it), then time compact()."""
import shutil, sys, time, cProfile, pstats
import pyarrow.compute as pc
from mintet.islands.store import Store, read_runs_table, read_generations_table
src, dst = sys.argv[1], sys.argv[2]
shutil.rmtree(dst, ignore_errors=True); shutil.copytree(src, dst)
store = Store(dst); store.scan()
runs, gens = read_runs_table(dst), read_generations_table(dst)
print("rows", runs.num_rows, gens.num_rows)
for name in list(store.parts): store._delete(name)
store.parts = {}
k = 20; step = runs.num_rows // k
for i in (reversed(range(k)) if "rev" in sys.argv else range(k)):
    r = runs.slice(i * step, step)
    g = gens.filter(pc.is_in(gens.column("job_id"), r.column("job_id")))
    store.commit(r, g)
store.write_index()
store = Store(dst); store.scan()
t = time.perf_counter()
if "p" in sys.argv[3:]:
    cProfile.run("store.compact()", "/tmp/ab/compact.prof")
    pstats.Stats("/tmp/ab/compact.prof").sort_stats("cumulative").print_stats(18)
else:
    print(store.compact()[0], "merged")
print(f"compact {time.perf_counter() - t:.3f} s")
