"""Output files of the command line: checked before computing, written atomically.

Every ``rodsleeve`` command that writes files

1. checks each output path before it computes (:func:`check_output_file`,
   :func:`check_output_dir`): a file's folder must exist and be writable, the path must not
   be a folder; an output folder must be a folder (or creatable under a writable one);
2. writes each file under a temporary name in the same folder and renames it into place
   only when every output of the command has been written (:class:`OutputSet`), so that a
   failure (an error, Ctrl-C, a full disk) leaves nothing behind: no partial file, no
   half of a pair, no folder the command created, no temporary file. A rename that fails
   part-way through the set rolls back the renames already done (:meth:`OutputSet.commit`).

A bad path is a :class:`ValueError` naming the option, which the command line prints as one
line (exit status 2). Imports nothing heavy.
"""

from __future__ import annotations

import os
import pathlib
import tempfile

__all__ = ["OutputSet", "check_output_dir", "check_output_file"]


def _nearest_existing(path: pathlib.Path) -> pathlib.Path:
    p = path
    while not p.exists():
        if p.parent == p:
            break
        p = p.parent
    return p


def check_output_file(name: str, path, suffixes: tuple | None = None) -> pathlib.Path:
    """``path`` as a :class:`pathlib.Path` if a file can be written there, else a
    ``ValueError`` naming the option ``name``: the folder must exist and be writable, the
    path must not be a folder, and its suffix (case-insensitive) one of ``suffixes`` when
    given (``(".png",)``: matplotlib picks the format from it)."""
    if path is None or str(path).strip() == "":
        raise ValueError(f"{name} = {path!r} is not a file name; allowed: a path to a file")
    p = pathlib.Path(os.path.expanduser(str(path)))
    if "\x00" in str(path):
        raise ValueError(f"{name} = {str(path)!r} contains a NUL byte; allowed: a path to a file")
    if p.is_dir():
        raise ValueError(f"{name} = {str(path)!r} is a folder; allowed: a path to a file")
    if suffixes and p.suffix.lower() not in suffixes:
        raise ValueError(
            f"{name} = {str(path)!r} has suffix {p.suffix!r}; allowed: {', '.join(suffixes)}"
        )
    folder = p.parent if str(p.parent) else pathlib.Path(".")
    if not folder.is_dir():
        why = "is a file" if folder.exists() else "does not exist"
        raise ValueError(
            f"{name} = {str(path)!r}: folder {str(folder)!r} {why}; allowed: a file in an "
            "existing folder"
        )
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ValueError(f"{name} = {str(path)!r}: folder {str(folder)!r} is not writable")
    if p.exists() and not os.access(p, os.W_OK):
        raise ValueError(f"{name} = {str(path)!r} exists and is not writable")
    return p


def check_output_dir(name: str, path) -> pathlib.Path:
    """``path`` as a :class:`pathlib.Path` if it is a writable folder or can be created as
    one (its nearest existing ancestor is a writable folder), else a ``ValueError`` naming
    the option ``name``."""
    if path is None or str(path).strip() == "":
        raise ValueError(f"{name} = {path!r} is not a folder name; allowed: a path to a folder")
    if "\x00" in str(path):
        raise ValueError(f"{name} = {str(path)!r} contains a NUL byte; allowed: a folder")
    p = pathlib.Path(os.path.expanduser(str(path)))
    if p.exists() and not p.is_dir():
        raise ValueError(f"{name} = {str(path)!r} is a file; allowed: a folder")
    base = _nearest_existing(p.absolute())
    if not base.is_dir():
        raise ValueError(
            f"{name} = {str(path)!r}: {str(base)!r} is a file, so the folder cannot be created"
        )
    if not os.access(base, os.W_OK | os.X_OK):
        raise ValueError(f"{name} = {str(path)!r}: {str(base)!r} is not writable")
    return p


class OutputSet:
    """The files of one command, written under temporary names and renamed into place
    together.

    ::

        with OutputSet() as outs:
            np.savetxt(outs.temp(csv_path), table)   # writes <folder>/.<name>.<random><suffix>
            fig.savefig(outs.temp(png_path))
        # here both files exist; on an exception neither does (nor any folder made by folder())

    :meth:`temp` returns the temporary path (same folder and suffix as the final one, so
    that writers that pick a format from the suffix still work); :meth:`folder` creates an
    output folder and remembers to remove it (if still empty) on failure. The renames are
    ``os.replace``: atomic for each file on one file system.
    """

    def __init__(self):
        self._pending: list[tuple[pathlib.Path, pathlib.Path]] = []
        self._made_dirs: list[pathlib.Path] = []
        self._scratch: list[pathlib.Path] = []
        self.committed: list[pathlib.Path] = []

    def folder(self, path) -> pathlib.Path:
        """Create the folder ``path`` (and its parents); return it."""
        p = pathlib.Path(path)
        missing = []
        q = p.absolute()
        while not q.exists():
            missing.append(q)
            q = q.parent
        p.mkdir(parents=True, exist_ok=True)
        self._made_dirs.extend(missing)  # deepest first
        return p

    def temp(self, final) -> pathlib.Path:
        """A temporary path beside ``final`` for its content; renamed at commit."""
        final = pathlib.Path(final)
        fd, name = tempfile.mkstemp(
            prefix=f".{final.stem}.", suffix=final.suffix or ".tmp", dir=final.parent or "."
        )
        os.close(fd)
        tmp = pathlib.Path(name)
        self._pending.append((tmp, final))
        return tmp

    def adopt(self, tmp, final) -> pathlib.Path:
        """Rename the already written file ``tmp`` to ``final`` at commit (remove it on
        discard); returns ``final``."""
        self._pending.append((pathlib.Path(tmp), pathlib.Path(final)))
        return pathlib.Path(final)

    def scratch(self, folder) -> pathlib.Path:
        """A temporary folder to remove (with what is left in it) at commit or discard."""
        self._scratch.append(pathlib.Path(folder))
        return pathlib.Path(folder)

    def _drop_scratch(self):
        import shutil

        for d in self._scratch:
            shutil.rmtree(d, ignore_errors=True)
        self._scratch = []

    def commit(self) -> list[pathlib.Path]:
        """Rename every temporary file into place; return the final paths.

        If a rename fails part-way (a final path that is a folder, a full disk, a permission
        error), the files already renamed are rolled back: a final path that existed before
        gets its previous content again (a hard link, or a copy where links are not
        supported, kept beside it until the set is committed), one that did not is removed.
        The remaining temporary files, the scratch folders and the folders this set created
        (if empty) are removed, and the error is raised. So after a failed commit the output
        paths hold what they held before the command and no temporary file is left; only
        where a roll-back step itself fails (the disk gone) a backup may remain, named
        ``.<name>.<random>.bak`` beside its file, or (no backup could be made of an existing
        file) the new content stays in its place."""
        done: list[tuple[pathlib.Path, pathlib.Path | None, bool]] = []
        try:
            for tmp, final in self._pending:
                os.chmod(tmp, 0o666 & ~_umask())
                existed = os.path.lexists(final)
                backup = _backup(final)
                try:
                    os.replace(tmp, final)
                except BaseException:
                    if backup is not None:
                        _quiet_unlink(backup)
                    raise
                done.append((final, backup, existed))
        except BaseException:
            for final, backup, existed in reversed(done):
                try:
                    if backup is not None:
                        os.replace(backup, final)
                    elif not existed:
                        final.unlink()
                except OSError:
                    pass
            self.discard()
            raise
        for final, backup, _ in done:
            if backup is not None:
                _quiet_unlink(backup)
            self.committed.append(final)
        self._pending = []
        self._made_dirs = []
        self._drop_scratch()
        return self.committed

    def discard(self) -> None:
        """Remove every temporary file and every folder this set created (if empty)."""
        for tmp, _ in self._pending:
            try:
                tmp.unlink()
            except FileNotFoundError:
                pass
        self._pending = []
        self._drop_scratch()
        for d in self._made_dirs:
            try:
                d.rmdir()
            except OSError:
                pass
        self._made_dirs = []

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            try:
                self.commit()
            finally:
                # whatever a failed commit left (it cleans up itself; this is the backstop)
                if self._pending or self._scratch:
                    self.discard()
        else:
            self.discard()
        return False


def _quiet_unlink(path: pathlib.Path) -> None:
    try:
        path.unlink()
    except OSError:
        pass


def _backup(final: pathlib.Path) -> pathlib.Path | None:
    """A backup of the existing file ``final`` beside it (a hard link, else a copy), so that a
    failed :meth:`OutputSet.commit` can put it back; None if ``final`` is not a file."""
    link = final.is_symlink()
    if not (link or final.is_file()):
        return None
    fd, name = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".bak",
                                dir=final.parent or ".")
    os.close(fd)
    bak = pathlib.Path(name)
    try:
        bak.unlink()
        if link:  # the link itself, not its target, is what the rename replaces
            os.symlink(os.readlink(final), bak)
        else:
            os.link(final, bak)
    except OSError:
        import shutil

        try:
            shutil.copy2(final, bak)
        except OSError:
            _quiet_unlink(bak)
            return None
    return bak


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
