"""The progress line of a suite run: what it prints on a terminal and off one, and that it flushes."""

from __future__ import annotations

import io
from types import SimpleNamespace

from mintet.islands import progress as PG
from mintet.islands.progress import Progress, clock_text


def test_clock_text():
    assert [clock_text(s) for s in (0, 59.9, 61, 3599, 3600, 3725)] == [
        "0:00", "0:59", "1:01", "59:59", "1:00:00", "1:02:05"]


def test_clock_text_minutes_and_hours():
    assert [clock_text(s) for s in (120, 3540, 7199, 7200, 90061)] == ["2:00", "59:00", "1:59:59", "2:00:00", "25:01:01"]


class _Tty(io.StringIO):
    def isatty(self):
        return True


def _ticking(monkeypatch, start=100.0):
    now = [start]
    monkeypatch.setattr(PG, "time", SimpleNamespace(perf_counter=lambda: now[0]))
    return now


def test_progress_lines_off_a_terminal(monkeypatch):
    now = _ticking(monkeypatch)
    out = io.StringIO()
    bar = Progress("tiny", 5, 1, stream=out)
    for t, job, status in ((101, "a", "ok"), (102, "b", "ok"), (103, "c", "failed"), (104, "d", "ok")):
        now[0] = t
        bar.update(job, status, None if status == "ok" else "E: x")
    bar.note("a note")
    bar.close()
    assert out.getvalue().splitlines() == [
        "tiny [####--------------------] 1/5  0:00  1 of 5 already stored",
        "tiny [#########---------------] 2/5  0:01  a",  # the first finished job: printed ...
        # ... "b", a second later, is not (one line per 5 s) ...
        "tiny [###################-----] 4/5  failed 1  0:03  FAILED c: E: x",  # ... failures always ...
        "tiny [########################] 5/5  failed 1  0:04  d",  # ... and the last one
        "a note",
    ]
    now[0] = 200.0
    bar.update("e", "ok")  # five seconds after the last line: printed
    assert out.getvalue().splitlines()[-1].endswith("  e") and bar.done == 6 and bar.failed == 1


def test_progress_on_a_terminal_redraws_one_line(monkeypatch):
    _ticking(monkeypatch)
    out = _Tty()
    bar = Progress("tiny", 3, 1, stream=out)
    assert out.getvalue() == ""  # nothing before the first job on a terminal
    bar.update("a", "failed", "E: x")
    bar.note("RETRY b")
    bar.update("b", "ok")
    bar.close()
    assert out.getvalue() == (
        "\rtiny [################--------] 2/3  failed 1  0:00  a"
        "\nFAILED a: E: x\n"
        "RETRY b\n"
        "\rtiny [########################] 3/3  failed 1  0:00  b"
        "\n")


def test_progress_off_is_silent():
    for bar in (Progress("tiny", 3, 1, enabled=False, stream=_Tty()), Progress("tiny", 0, 0, stream=io.StringIO())):
        bar.update("a", "failed", "E")
        bar.note("x")
        bar.close()
        assert bar.stream.getvalue() == "" and bar.failed == 1


class _Recorder:
    """A stream that remembers what was written but not yet flushed; no isatty at all."""

    def __init__(self):
        self.text, self.pending = "", ""

    def write(self, s):
        self.text += s
        self.pending += s

    def flush(self):
        self.pending = ""


class _TtyRecorder(_Recorder):
    def isatty(self):
        return True


def test_progress_flushes_everything_it_writes(monkeypatch):
    _ticking(monkeypatch)
    for stream in (_Recorder(), _TtyRecorder()):
        bar = Progress("tiny", 3, 1, stream=stream)
        for call in (lambda: bar.update("a", "ok"), lambda: bar.update("b", "failed", "E"), lambda: bar.note("x"),
                     bar.close):
            call()
            assert stream.pending == ""
        assert stream.text


def test_progress_on_a_stream_without_isatty_and_of_one_job(monkeypatch):
    _ticking(monkeypatch)
    s = _Recorder()
    bar = Progress("one", 1, 0, stream=s)
    bar.update("a", "ok")
    assert s.text == "one [########################] 1/1  0:00  a\n"


def test_progress_notes_on_a_terminal_start_their_own_line(monkeypatch):
    _ticking(monkeypatch)
    out = _Tty()
    bar = Progress("tiny", 3, 0, stream=out)
    bar.note("first")  # before any bar: no blank line
    bar.update("a", "ok")
    bar.note("second")  # after the bar: a newline first
    bar.note("third")
    assert out.getvalue() == "first\n\rtiny [########----------------] 1/3  0:00  a\nsecond\nthird\n"


def test_progress_off_a_terminal_prints_every_five_seconds(monkeypatch):
    now = _ticking(monkeypatch, start=3.0)
    out = io.StringIO()
    bar = Progress("tiny", 9, 0, stream=out)
    for t, job in ((3.0, "a"), (7.9, "b"), (8.0, "c"), (12.9, "d"), (13.0, "e")):
        now[0] = t
        bar.update(job, "ok")
    # the first job even 3 s after the clock's zero; then one line per 5 s, 5.0 s included
    assert [x.split()[-1] for x in out.getvalue().splitlines()] == ["a", "c", "e"]

