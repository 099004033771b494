"""Output files written atomically: the complete file or none, never a half-written one.

Every file the package writes for a user (a design file, a simulation's CSV, a repaired system, the
audit's reports, the figures) is written to a temporary file in the target's own folder, flushed to
disk, and renamed over the target (``os.replace``, atomic within one file system). A run that fails,
is interrupted (Ctrl-C, SIGTERM) or loses its stdout meanwhile leaves the old file (or none) and no
temporary file; a reader never sees a partial one. The checks made before any work, a real trial
write beside the target, are :func:`paper_repro.input_files.output_path` and ``output_folder``.

The written file gets the permissions a plain ``open(path, "w")`` would give it: those of the file
it replaces, else 0o666 less the umask (a temporary file is created 0o600).

>>> import tempfile, pathlib
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> write_text(folder / "a.txt", "complete\\n")
>>> sorted(p.name for p in folder.iterdir())
['a.txt']
"""

from __future__ import annotations

import contextlib
import os
import shutil
import stat
import tempfile
from pathlib import Path
from typing import Iterator

from .errors import ModelError

__all__ = ["atomic_path", "write_text", "staging_folder", "discard_pending"]

#: The temporary files and folders of the writes in progress (what :func:`discard_pending` removes).
_PENDING: set[Path] = set()


def _mode_for(target: Path) -> int:
    """The permission bits ``open(target, "w")`` would leave: the existing file's, else 0o666 & ~umask."""
    try:
        return stat.S_IMODE(target.stat().st_mode)
    except OSError:
        return 0o666 & ~_umask()


def _umask() -> int:
    """The process's umask, read without changing it where the system shows it (Linux: setting and
    restoring it would change it for every thread meanwhile); else set and restored."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    umask = os.umask(0)
    os.umask(umask)
    return umask


@contextlib.contextmanager
def atomic_path(path: str | Path, *, name: str = "output", copy: bool = False) -> Iterator[Path]:
    """A temporary path beside ``path`` for a writer that takes a path (``np.savetxt``, a renderer);
    flushed to disk and renamed over ``path`` (with the permissions ``open(path, "w")`` would give)
    when the block ends normally, removed when it raises (anything, Ctrl-C too).

    Parameters
    ----------
    path : str or Path
        The target file.
    name : str, optional
        What the file is (``"--json"``, ``"design file"``), for the messages (default ``"output"``).
    copy : bool, optional
        Start the temporary file as a copy of ``path``, for a writer that edits a file in place (the
        README's findings list; default False: an empty file).

    Yields
    ------
    Path
        The temporary file (``.NAME.*.tmp`` in the target's folder) to write.

    Raises
    ------
    ModelError
        Naming ``name`` and the path: no file can be created beside it, or an OSError of the copy,
        the block's writing, the flush or the rename (the temporary file is then removed).
    """
    target = Path(path)
    try:
        fd, tmp_name = tempfile.mkstemp(dir=target.parent if str(target.parent) else ".",
                                        prefix=f".{target.name}.", suffix=".tmp")
    except OSError as exc:
        raise ModelError(f"{name} {target}: cannot write beside it: {exc.strerror or exc}") from None
    os.close(fd)
    tmp = Path(tmp_name)
    _PENDING.add(tmp)
    try:
        if copy:
            shutil.copyfile(target, tmp)
        yield tmp
        with open(tmp, "rb+") as f:  # on disk before the rename: a crash leaves the old file, not an empty one
            os.fsync(f.fileno())
        os.chmod(tmp, _mode_for(target))
        os.replace(tmp, target)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise ModelError(f"cannot write {name} {target}: {exc.strerror or exc}") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    finally:
        _PENDING.discard(tmp)


def write_text(path: str | Path, text: str, *, name: str = "output") -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically (:func:`atomic_path`).

    Parameters
    ----------
    path : str or Path
        The target file.
    text : str
        The whole content.
    name : str, optional
        What the file is, for the messages (default ``"output"``).

    Raises
    ------
    ModelError
        As :func:`atomic_path`: the file cannot be written (the old one, if any, is kept).
    """
    with atomic_path(path, name=name) as tmp:
        tmp.write_text(text, encoding="utf-8")


@contextlib.contextmanager
def staging_folder(folder: str | Path, *, name: str = "output folder") -> Iterator[Path]:
    """A temporary folder inside ``folder`` for a writer of many files (the figures); when the block
    ends normally each file in it is moved to the same place under ``folder`` (``os.replace``: each one
    atomic), and the temporary folder is removed either way. A run that fails or is interrupted
    before the moves leaves ``folder`` as it was.

    Parameters
    ----------
    folder : str or Path
        The target folder; it must exist.
    name : str, optional
        What the folder is (``"--outdir"``), for the messages (default ``"output folder"``).

    Yields
    ------
    Path
        The temporary folder (``.staging-*`` inside ``folder``) to write the files in, subfolders
        allowed.

    Raises
    ------
    ModelError
        Naming ``name`` and the folder: no folder can be created in it, or an OSError of the block's
        writing or of the moves.
    """
    folder = Path(folder)
    try:
        staged = Path(tempfile.mkdtemp(dir=folder, prefix=".staging-"))
    except OSError as exc:
        raise ModelError(f"{name} {folder}: cannot write in it: {exc.strerror or exc}") from None
    _PENDING.add(staged)
    try:
        yield staged
        for f in sorted(staged.rglob("*")):
            if f.is_file():
                target = folder / f.relative_to(staged)
                target.parent.mkdir(parents=True, exist_ok=True)
                os.replace(f, target)
    except OSError as exc:
        raise ModelError(f"cannot write {name} {folder}: {exc.strerror or exc}") from None
    finally:
        shutil.rmtree(staged, ignore_errors=True)
        _PENDING.discard(staged)


def discard_pending() -> None:
    """Remove the temporary files and folders of the writes in progress: for a process about to end
    without unwinding (the CLI's interrupt watchdog, :mod:`paper_repro.cli._interrupt`)."""
    for path in list(_PENDING):
        if path.is_dir():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)
