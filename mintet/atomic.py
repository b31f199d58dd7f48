"""Files that appear whole or not at all: written beside the target, then renamed over it.

Every file mintet writes (points, results, figures, certificates' side
files, a run folder's parts, index and manifest) goes through
:func:`replacing`; meshes, which meshio opens by name, are written aside and
renamed the same way.  The temporary file is dot-named in the target's own
folder, so the rename is atomic (one file system); it is created with mode
0o666 so that the umask decides the permissions, as for ``open()``
(``tempfile.mkstemp`` would leave 0600, unreadable to the rest of a group
sharing results); anything that fails before the rename removes it.

>>> import tempfile, os
>>> d = tempfile.mkdtemp()
>>> with replacing(os.path.join(d, "r.json"), "w") as fh:
...     _ = fh.write("{}\\n")
>>> os.listdir(d)
['r.json']
"""

from __future__ import annotations

import os
import secrets
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Callable, Iterator

__all__ = ["temp_beside", "replacing"]


def temp_beside(path: str | os.PathLike) -> Path:
    """A fresh path ``.NAME.XXXXXXXXXXXX.tmp`` in ``path``'s folder (nothing is created).

    Dot-named and ending in .tmp, it is never taken for a part (``*.parquet``)
    and a run folder's clean-up knows it.
    """
    path = Path(path)
    return path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")


@contextmanager
def replacing(path: str | os.PathLike, mode: str = "wb", sync: bool = False,
              before_rename: Callable[[], None] | None = None) -> Iterator[IO]:
    """An open temporary file that becomes ``path`` when the block ends without an exception.

    ``mode``: "wb" or "w" (UTF-8).  ``sync``: fsync the data before the
    rename (the rename is durable once the folder is synced too).
    ``before_rename``: called once the data is written, just before the
    rename (the run folder's tests stop a writer there).  OSError from
    creating the file (a missing folder, say) propagates; the caller words it.
    """
    if mode not in ("wb", "w"):
        raise ValueError(f"replacing: mode must be 'wb' or 'w', got {mode!r}")
    path = Path(path)
    tmp = temp_beside(path)
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, mode, **({} if mode == "wb" else {"encoding": "utf-8"})) as fh:
            yield fh
            fh.flush()
            if sync:
                os.fsync(fh.fileno())
        if before_rename is not None:
            before_rename()
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
