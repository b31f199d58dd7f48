"""islands.plots and ``mintet plot``: the convergence figure and the paper's Figure 2."""

from __future__ import annotations

from report_rows import gen_rows, row, run_main, store


def test_plot_writes_convergence_and_fig2(tmp_path, capsys):
    rows = [row(10, 0, "ga_rp_random", 2, index=0), row(10, 1, "ga_rp_random", 1, index=1),
            row(10, 0, "islands", 2, index=2)]
    gens = {rows[0]["job_id"]: gen_rows(rows[0], [5, 4, 2]), rows[1]["job_id"]: gen_rows(rows[1], [4, 1]),
            rows[2]["job_id"]: gen_rows(rows[2], [6, 3, 2]) + gen_rows(rows[2], [5, 5], island=1)}
    conv = store(tmp_path / "conv", rows, gens)
    png = tmp_path / "conv.png"
    assert run_main(["plot", str(conv), "-o", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 5000
    assert "convergence" in capsys.readouterr().out
    fig2 = [row(n, s, f"ga_rp_p{p}", (p // 10 + s) % 4, suite="paper-fig2",
                 params={"population": p, "init": "rp", "mutation": "random"})
            for n in (10, 15) for s in range(2) for p in (10, 20, 30)]
    for i, r in enumerate(fig2):
        r["job_index"] = i
    f2 = store(tmp_path / "fig2", fig2)
    png2 = tmp_path / "fig2.png"
    assert run_main(["plot", str(f2), "-o", str(png2)]) == 0
    assert png2.stat().st_size > 5000 and "vs population" in capsys.readouterr().out


def test_convergence_draws_one_line_per_method_islands_as_their_best(tmp_path, monkeypatch):
    from mintet.islands import plots
    from mintet.islands.frames import load_generations, load_runs

    # sphere n = 10: GA on two sets; islands (two islands) on set 0; pulling and an exact optimum on both.
    rows = [row(10, 0, "ga_rp_random", 2), row(10, 1, "ga_rp_random", 1), row(10, 0, "islands", 2),
            row(10, 0, "pulling", 4, 4, 4), row(10, 1, "pulling", 3, 3, 3), row(10, 0, "exact", 2), row(10, 1, "exact", 1)]
    for i, r in enumerate(rows):
        r["job_index"] = i
    gens = {rows[0]["job_id"]: gen_rows(rows[0], [5, 4, 2]), rows[1]["job_id"]: gen_rows(rows[1], [4, 1]),
            rows[2]["job_id"]: gen_rows(rows[2], [6, 3, 2]) + gen_rows(rows[2], [5, 5], island=1)}
    folder = store(tmp_path / "conv", rows, gens)
    saved = []
    monkeypatch.setattr(plots, "save_figure", lambda fig, path: saved.append(fig))
    plots.plot_convergence(load_generations(folder), load_runs(folder), tmp_path / "x.png")
    (ax,) = saved[0].axes[:1]
    lines = {tuple(line.get_ydata()) for line in ax.lines}
    # GA: each set's best so far (set 1 stopped at generation 1, carried on), mean over the two sets;
    # islands: the best over both islands per generation (island 1 carried past its end);
    # pulling (3.5) and the proven optimum (1.5) as horizontal lines.  Nothing else.
    assert lines == {(4.5, 2.5, 1.5), (5.0, 3.0, 2.0), (3.5, 3.5), (1.5, 1.5)}
    assert ax.get_xscale() == "symlog"
    legend = [t.get_text() for t in saved[0].legends[0].get_texts()]
    assert legend == ["ga_rp_random", "islands (best of 2 islands)", "pulling (baseline)", "optimum"]
