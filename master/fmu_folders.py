"""The folders FMUs are extracted to, once per FMU file and process.

Every flight used to unzip each of its FMUs into a new temporary folder and remove it when
the flight ended: about 0.4 s of a campaign job's 1-4 s on this machine's file system (the
removal alone 0.23 s, 69 folders), for the same files every time. A process now extracts a
file once per version (its path, size, modification time and inode) into a folder of its own
temporary root and reuses the folder for later flights; the root goes when the process ends
(at interpreter exit, and at the end of a multiprocessing worker, which skips atexit).

An FMU's instances only read their folder (the library, the resources), so flights in turn
and instances side by side may share one.
"""

from __future__ import annotations

import atexit
import multiprocessing.util
import os
import shutil
import tempfile
from pathlib import Path

from fmpy import extract

_folders: dict[tuple[str, int, int, int], str] = {}
"""(resolved path, size, mtime_ns, inode) of an FMU file -> the folder it is extracted to."""
_root: dict[int, str] = {}
"""This process's temporary root (by pid: a forked child makes its own)."""


def extracted_folder(path: Path) -> str:
    """The folder the FMU file ``path`` is extracted to in this process (extracted now if
    this version of the file is not yet)."""
    root = _process_root()
    resolved = Path(path).resolve()
    st = resolved.stat()
    key = (str(resolved), st.st_size, st.st_mtime_ns, st.st_ino)
    folder = _folders.get(key)
    if folder is None or not os.path.isdir(folder):
        folder = extract(str(resolved), unzipdir=tempfile.mkdtemp(prefix=f"{resolved.stem}-", dir=root))
        _folders[key] = folder
    return folder


def _process_root() -> str:
    """This process's root of extracted FMUs, made (and its removal at exit registered) on
    first use."""
    pid = os.getpid()
    if pid not in _root:
        _folders.clear()           # a forked child: the parent's folders are not its own
        _root[pid] = tempfile.mkdtemp(prefix="ftfc-fmus-")
        atexit.register(remove_folders, pid)
        multiprocessing.util.Finalize(None, remove_folders, args=(pid,), exitpriority=0)
    return _root[pid]


def remove_folders(pid: int | None = None) -> None:
    """Remove this process's extracted FMUs (``pid``: only if this is that process)."""
    if pid is not None and pid != os.getpid():
        return
    root = _root.pop(os.getpid(), None)
    if root is not None:
        _folders.clear()
        shutil.rmtree(root, ignore_errors=True)
