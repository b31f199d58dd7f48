"""Suites and the method registry: TOML -> validated methods -> jobs with stable ids, seeds and parameters."""

from __future__ import annotations

import textwrap

import pytest

from mintet.errors import InputError
from mintet.islands import methods as M
from mintet.islands.suite import METHOD_KINDS, builtin_suites, expand, load_suite, parse_suite


def test_builtin_suites_expand_with_stable_ids_and_seeds():
    assert {"paper-table", "paper-fig2", "known-optimum", "polytopes", "smoke"} <= set(builtin_suites())
    suite = load_suite("paper-table")
    jobs, notes = expand(suite)
    assert notes == []
    assert len(jobs) == 4 * 10 * 11  # nine heuristic columns, memetic islands and exact
    assert len({j.job_id for j in jobs}) == len(jobs)
    assert jobs[0].job_id == "sphere-n10-s0/rp"
    again = load_suite("paper-table").jobs()
    assert [(j.job_id, j.seed, j.method_seed, j.points_entropy) for j in jobs] == [
        (j.job_id, j.seed, j.method_seed, j.points_entropy) for j in again
    ]
    by = {j.job_id: j for j in jobs}
    for n, pop in ((10, 40), (15, 40), (20, 50), (30, 50)):
        ga = by[f"sphere-n{n}-s3/ga_rp_random"].params
        assert (ga["generations"], ga["population"], ga["crossover_rate"], ga["elitism"], ga["mutation_rate"], ga["flip_rate"]) == (
            20 * n, pop, 0.05, 1, 0.7, 0.5)
        isl = by[f"sphere-n{n}-s3/islands"].params
        assert (isl["generations"], isl["population"]) == (ga["generations"], ga["population"])
        assert [s["init"] for s in isl["islands"]] == ["rp", "op", "pulling"]
        assert by[f"sphere-n{n}-s3/local_search"].params["flips"] == round(0.7 * (pop - 1) * 20 * n)
        assert by[f"sphere-n{n}-s3/rp"].params == {"baseline": "rp", "report": "best", "population": pop}
        mem = by[f"sphere-n{n}-s3/memetic"].params
        assert [s["init"] for s in mem["islands"]] == ["pulling", "rp", "op"] and mem["memetic"]["improve"] == min(300 * n, max(1000, 4 * n * n))
    # A job's seeds depend on its own keys only, not on the rest of the suite.
    small = parse_suite(textwrap.dedent("""
        seed = 2002
        [[instances]]
        kind = "sphere"
        n = [30]
        sets = 4
        [methods.ga_rp_random]
        kind = "ga"
    """))
    j = small.jobs()[3]
    assert j.job_id == "sphere-n30-s3/ga_rp_random"
    assert (j.seed, j.method_seed, j.points_entropy) == (
        by[j.job_id].seed, by[j.job_id].method_seed, by[j.job_id].points_entropy)
    known = {j.job_id: j for j in load_suite("known-optimum").jobs()}
    assert known["bi-umbrella-n22-s0/ga_rp_random"].params["target"] == 1
    assert known["stacked-n100-s2/islands"].params["target"] == 0


def test_suite_errors_and_exact_jobs(tmp_path):
    with pytest.raises(InputError, match="unknown suite 'nope'"):
        load_suite("nope")
    with pytest.raises(InputError, match="unknown key 'popsize'"):
        parse_suite('[[instances]]\nkind="sphere"\nn=[8]\n[methods.g]\nkind="ga"\npopsize=3\n')
    with pytest.raises(InputError, match="unknown generator kind"):
        parse_suite('[[instances]]\nkind="dodecagon"\nn=[8]\n[methods.g]\nkind="ga"\n')
    suite = parse_suite('[[instances]]\nkind="sphere"\nn=[8]\n[methods.x]\nkind="exact"\ntime_limit=5\n[methods.g]\nkind="ga"\n')
    jobs, notes = expand(suite)
    assert [j.method for j in jobs] == ["x", "g"] and notes == []
    assert jobs[0].params == {"time_limit": 5} and jobs[0].method_kind == "exact"
    # A time limit that is no number of seconds fails its jobs with the reason, before anything runs
    # (a string reached a comparison in the solver: a TypeError).
    for bad in ('"soon"', "-1", "nan", "true"):
        suite = parse_suite(f'[[instances]]\nkind="sphere"\nn=[8]\n[methods.x]\nkind="exact"\ntime_limit={bad}\n')
        [job] = suite.jobs()
        assert job.error.startswith("exact: time_limit must be a number of seconds >= 0, got "), job.error
    suite = parse_suite('[[instances]]\nkind="sphere"\nn=[8]\n[methods.x]\nkind="exact"\ntime_limit=inf\n')
    assert suite.jobs()[0].error is None  # no limit, as `mintet exact --time-limit inf`


@pytest.mark.parametrize("data, why", [
    (b"\x93NUMPY\x01\x00", "cannot read suite .*: not a UTF-8 text file"),
    ('name = "x"\n'.encode("utf-16"), "cannot read suite .*: not a UTF-8 text file"),
    (b"a = " + b"[" * 100000 + b"]" * 100000 + b"\n", "is not valid TOML: arrays or tables nested too deeply"),
])
def test_a_suite_file_that_is_not_toml_text_is_one_error_line(tmp_path, data, why):
    """Bytes that are not UTF-8 said 'utf-8' codec can't decode...; arrays nested past Python's recursion
    limit were a RecursionError traceback."""
    path = tmp_path / "s.toml"
    path.write_bytes(data)
    with pytest.raises(InputError, match=why) as got:
        load_suite(str(path))
    assert "\n" not in str(got.value)


def test_a_size_past_what_a_generator_makes_is_refused_when_the_suite_is_parsed():
    """n = 10**10 crashed the run with an Arrow overflow (a job's row holds n as int32) after its job failed."""
    with pytest.raises(InputError, match=r"instances\[0\]: size 10000000000 is more than the 100,000,000 points"):
        parse_suite('[[instances]]\nkind="sphere"\nn=[8, 10000000000]\n[methods.g]\nkind="ga"\n')
    assert parse_suite('[[instances]]\nkind="sphere"\nn=[100000000]\n[methods.g]\nkind="ga"\n').instances


def test_the_registry_is_the_one_place_of_each_kind():
    """Every kind's keys come from its registry entry: the parser accepts exactly them (and max_n)."""
    assert METHOD_KINDS == M.KIND_NAMES == ("ga", "islands", "memetic", "baseline", "local_search", "exact")
    for name, kind in M.KINDS.items():
        assert kind.name == name and kind.doc and callable(kind.resolve) and callable(kind.run)
        for key in sorted(kind.fields):
            with pytest.raises(InputError) as e:  # a known key gets past the key check (its value may not)
                parse_suite(f'[[instances]]\nkind="sphere"\nn=[8]\n[methods.m]\nkind="{name}"\n{key}=1.5\nzzz=1\n')
            assert "unknown key 'zzz'" in str(e.value)
            assert f"allowed: {', '.join(sorted(kind.fields | {'max_n'}))}" in str(e.value)
    assert [k for k, v in M.KINDS.items() if not v.verified] == ["baseline"]
    with pytest.raises(InputError, match="^unknown method kind 'annealing'$"):
        M.method_kind("annealing")
    assert M.method_kind("ga") is M.KINDS["ga"]


def test_nested_tables_are_checked_when_the_suite_is_parsed():
    base = '[[instances]]\nkind="sphere"\nn=[8]\n[methods.m]\n'
    cases = {
        'kind="memetic"\nmemetic=3\n': "memetic must be a table of memetic settings",
        'kind="memetic"\nmemetic={hot=1}\n': "memetic: unknown key 'hot'",
        'kind="islands"\nga=[1]\n': "ga must be a table of GAConfig fields",
        'kind="islands"\nga={popsize=1}\n': "ga: unknown key 'popsize'",
        'kind="islands"\nislands=[]\n': "islands must be a non-empty list of tables",
        'kind="memetic"\nislands=[{init="rp", apex=3}]\n': "an island: unknown key 'apex'",
        'kind="ga"\nmax_n=3\n': "max_n must be >= 4, got 3",
        'kind=["ga"]\n': "unknown kind ['ga']; choose from: ga, islands, memetic, baseline, local_search, exact",
    }
    for body, message in cases.items():
        with pytest.raises(InputError) as e:
            parse_suite(base + body)
        assert message in str(e.value), body


def test_values_are_checked_per_job_and_a_bad_one_fails_only_its_jobs():
    suite = parse_suite(textwrap.dedent("""
        [[instances]]
        kind = "sphere"
        n = [8, 12]
        [methods.small]
        kind = "local_search"
        flips = 10
        kick = 0
        [methods.ok]
        kind = "baseline"
        baseline = "op"
        [methods.typo]
        kind = "ga"
        population = "many"
        [methods.big]
        kind = "ga"
        max_n = 10
    """))
    jobs = suite.jobs()
    assert [j.job_id for j in jobs] == ["sphere-n8-s0/small", "sphere-n8-s0/ok", "sphere-n8-s0/typo",
                                        "sphere-n8-s0/big", "sphere-n12-s0/small", "sphere-n12-s0/ok",
                                        "sphere-n12-s0/typo"]
    by = {j.job_id: j for j in jobs}
    assert by["sphere-n8-s0/small"].error == "local_search: kick must be >= 1, got 0"
    assert by["sphere-n8-s0/small"].params == {"flips": 10, "kick": 0}  # the raw parameters, as given
    assert by["sphere-n8-s0/typo"].error.startswith("bad parameter: ")
    assert by["sphere-n8-s0/ok"].error is None and by["sphere-n8-s0/ok"].params == {
        "baseline": "op", "report": "best", "population": 40}


def test_file_instances_are_named_by_their_path_relative_to_the_suite(tmp_path, monkeypatch):
    from mintet.points import generate, write_points

    (tmp_path / "s" / "p" / "deep").mkdir(parents=True)
    for name, n in (("p/a.off", 6), ("p/b.csv", 7), ("p/deep/c.off", 8)):
        write_points(tmp_path / "s" / name, generate("sphere", n, n))
    toml = tmp_path / "s" / "files.toml"
    body = '[methods.m]\nkind="baseline"\nbaseline="pulling"\n'
    toml.write_text('[[instances]]\nfiles = ["p/*.off", "p/**/c.off", "p/b.csv"]\noptimum = 3\n' + body)
    monkeypatch.chdir(tmp_path)  # relative to the suite file, not to the working folder
    jobs = load_suite(str(toml)).jobs()
    assert [(j.job_id, j.kind, j.n, j.set, j.optimum) for j in jobs] == [
        ("p/a.off/m", "file", 6, 0, 3), ("p/deep/c.off/m", "file", 8, 1, 3), ("p/b.csv/m", "file", 7, 2, 3)]
    assert jobs[0].points.shape == (6, 3) and len(jobs[0].digest) == 64 and jobs[0].error is None
    # Seeds from the instance id and the method, as for generated sets.
    again = load_suite(str(toml)).jobs()
    assert [(j.seed, j.method_seed) for j in again] == [(j.seed, j.method_seed) for j in jobs]
    # A missing named file is a failed job; a glob matching nothing, or files with a generator, is an error.
    toml.write_text('[[instances]]\nfiles = "p/none.off"\n' + body)
    (job,) = load_suite(str(toml)).jobs()
    assert job.n == 0 and job.error.startswith("cannot read ") and "p/none.off" in job.error
    cases = {'files = "p/*.stl"': "files 'p/*.stl' matches no file (relative to",
             'files = "p/a.off"\nkind = "sphere"': "files = ... names its point sets itself; drop 'kind'",
             'files = []': "files must be a path, a glob or a list of them",
             'files = 3': "files must be a path, a glob or a list of them"}
    for spec, message in cases.items():
        toml.write_text(f"[[instances]]\n{spec}\n" + body)
        with pytest.raises(InputError) as e:
            load_suite(str(toml))
        assert message in str(e.value), spec
    toml.write_text('[[instances]]\nfiles = "p/a.off"\n[[instances]]\nfiles = "p/*.off"\n' + body)
    with pytest.raises(InputError, match="instance p/a.off appears twice"):
        load_suite(str(toml)).jobs()
