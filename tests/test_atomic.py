"""Files written whole or not at all (mintet/atomic.py), with the permissions the umask gives.

Result JSON files and certificates' side files were once written through
tempfile.mkstemp and came out 0600 whatever the umask: unreadable to a group
sharing a results folder.
"""

from __future__ import annotations

import os
import stat
from fractions import Fraction

import pyarrow as pa
import pytest

from mintet import certificate as C
from mintet.atomic import replacing, temp_beside
from mintet.formats import write_points
from mintet.islands.parts import write_atomic
from mintet.islands.store import Store
from mintet.points import sphere
from mintet.results import write_json


@pytest.fixture
def umask():
    def use(mask: int) -> None:
        os.umask(mask)
    old = os.umask(0o022)
    yield use
    os.umask(old)


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


@pytest.mark.parametrize("mask, mode", [(0o022, 0o644), (0o027, 0o640), (0o077, 0o600)])
def test_the_umask_decides_the_permissions(tmp_path, umask, mask, mode):
    umask(mask)
    with replacing(tmp_path / "a.bin") as fh:
        fh.write(b"x")
    with replacing(tmp_path / "b.txt", "w") as fh:
        fh.write("é")
    assert _mode(tmp_path / "a.bin") == mode and _mode(tmp_path / "b.txt") == mode
    assert (tmp_path / "b.txt").read_text(encoding="utf-8") == "é"


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "r.json"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with replacing(target, "w") as fh:
            fh.write("new, half")
            raise RuntimeError("killed")
    assert target.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["r.json"]
    with pytest.raises(FileNotFoundError):
        with replacing(tmp_path / "no" / "r.json", "w"):
            pass
    with pytest.raises(ValueError, match="mode"):
        with replacing(target, "a"):
            pass


def test_before_rename_sees_the_data_written_and_the_target_not_yet_replaced(tmp_path):
    target = tmp_path / "p.parquet"
    seen = []

    def look() -> None:
        temps = [p for p in tmp_path.iterdir() if p.name != "p.parquet"]
        seen.append((target.exists(), [p.read_bytes() for p in temps]))
    with replacing(target, sync=True, before_rename=look) as fh:
        fh.write(b"data")
    assert seen == [(False, [b"data"])] and target.read_bytes() == b"data"
    t = temp_beside(target)
    assert t.parent == tmp_path and t.name.startswith(".p.parquet.") and t.name.endswith(".tmp") and not t.exists()


def test_every_writer_leaves_files_the_umask_decides(tmp_path, umask):
    """What each command writes: a result, points, a certificate's side file, a run folder's part, index and
    manifest -- 0644 under umask 022 (results and side files were 0600)."""
    umask(0o022)
    write_json(tmp_path / "r.json", {"tets": []})
    write_points(str(tmp_path / "p.npy"), sphere(8, 0))
    cert = C.Certificate(1, [(0, 1, 2)], [1], [], Fraction(1), 1)
    C.write_compact(cert, tmp_path / "c.npz")
    (tmp_path / "runs").mkdir()
    write_atomic(pa.table({"x": [1]}), tmp_path / "runs" / "a.parquet")
    store = Store(tmp_path / "folder")
    store.prepare()
    store.write_manifest({"suite": "x"})
    store.write_index()
    written = [tmp_path / "r.json", tmp_path / "p.npy", tmp_path / "c.npz", tmp_path / "runs" / "a.parquet",
               store.manifest_path, store.index_path]
    assert {str(p): oct(_mode(p)) for p in written} == {str(p): oct(0o644) for p in written}
