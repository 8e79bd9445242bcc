"""Output files that are either complete or absent.

Every file the command line writes (``simulate --csv/--plot``, ``analyze
--csv``, the files of ``reproduce --out``) goes through this module:

* :func:`check_output_path` validates a path *before* any work is done (not
  empty, no NUL byte, not a folder, its folder exists), so that a mistyped
  path costs nothing and names the option;
* :class:`PendingOutputs` writes each file to a temporary sibling
  (``.NAME.XXXX.part``) and renames all of them into place only when the
  whole command succeeded (:func:`os.replace` is atomic on POSIX and
  Windows).  On any failure the temporaries are removed and no file of
  that name is created or changed: a failing command never leaves a
  half-written or stale file that looks like its result.  An existing
  device or pipe (``/dev/null``, ``/dev/stdout``, a FIFO) is written
  directly instead: renaming onto it would replace the device node.
"""

from __future__ import annotations

import os
import tempfile

__all__ = ["check_output_path", "PendingOutputs", "atomic_open"]


def check_output_path(path, option, *, suffixes=None):
    """Validate an output file path; return it as a string.

    Parameters
    ----------
    path : str or os.PathLike
        The file to be written.
    option : str
        The option that names it (for the error message), e.g. ``"--csv"``.
    suffixes : tuple of str, optional
        Allowed file name endings (lower case, with the dot).

    Raises
    ------
    ValueError
        Empty or blank path, a NUL byte, a path that is a folder, a folder
        that does not exist, or a disallowed suffix.
    """
    text = os.fspath(path)
    if not isinstance(text, str):
        text = os.fsdecode(text)
    if not text.strip():
        raise ValueError(f"{option}: the file name is empty")
    if "\x00" in text:
        raise ValueError(f"{option}: the file name {text!r} contains a NUL byte")
    if text.endswith((os.sep, "/")) or os.path.isdir(text):
        raise ValueError(f"{option}: {text!r} is a folder, not a file name")
    if suffixes is not None and not text.lower().endswith(tuple(suffixes)):
        raise ValueError(f"{option}: the file name must end in {' or '.join(suffixes)}, "
                         f"got {text!r}")
    folder = os.path.dirname(text) or "."
    if not os.path.isdir(folder):
        what = "is not a folder" if os.path.exists(folder) else "does not exist"
        raise ValueError(f"{option}: the folder {folder!r} of {text!r} {what}")
    try:
        name_max = os.pathconf(folder, "PC_NAME_MAX")
    except (AttributeError, ValueError, OSError):
        name_max = 255
    if len(os.fsencode(os.path.basename(text))) > name_max:
        raise ValueError(f"{option}: the file name {os.path.basename(text)[:40]!r}... is "
                         f"longer than the {name_max} bytes this folder allows")
    return text


def _oserror(option, path, exc):
    return ValueError(f"{option}: cannot write {os.fspath(path)!r}: {exc.strerror or exc}")


class PendingOutputs:
    """Files written to temporaries and committed together.

    Use as a context manager::

        with PendingOutputs() as out:
            with out.open("a.csv", "--csv") as fh:
                fh.write(...)
            fig.savefig(out.path("b.png", "--plot"), format="png")
        # both files are in place here, or neither (on an exception)

    ``open``/``path`` raise :class:`ValueError` naming the option when the
    temporary cannot be created; an :class:`OSError` while committing is
    turned into the same kind of error.
    """

    def __init__(self):
        self._pending = []        # (tmp, final, option)

    def path(self, final, option="output"):
        """A temporary path beside ``final`` that is renamed to it on commit."""
        final = os.fspath(final)
        if os.path.islink(final):
            final = os.path.realpath(final)     # write through the link, as open() does
        if _special(final):
            # /dev/null, a named pipe, a terminal: written directly (renaming a
            # temporary onto a device would replace the device node)
            self._pending.append((None, final, option))
            return final
        folder, name = os.path.split(final)
        try:
            fd, tmp = tempfile.mkstemp(prefix=f".{name[:80]}.", suffix=".part",
                                       dir=folder or ".")
        except OSError as exc:
            raise _oserror(option, final, exc) from None
        try:
            os.chmod(tmp, 0o666 & ~_umask())    # the permissions open() would give
        except OSError:
            pass
        os.close(fd)
        self._pending.append((tmp, final, option))
        return tmp

    def open(self, final, option="output", mode="w", **kwargs):
        """Open a temporary for ``final`` (text mode ``"w"`` by default)."""
        tmp = self.path(final, option)
        try:
            return open(tmp, mode, **kwargs)
        except OSError as exc:
            raise _oserror(option, final, exc) from None

    def commit(self):
        """Rename every temporary to its final name (in the order opened).

        All or nothing: if a rename fails, the files already renamed are
        put back as they were (an earlier file of the same name is restored
        from a hard-link backup made just before), the other temporaries are
        removed, and a :class:`ValueError` names the option."""
        pending, self._pending = self._pending, []
        files = [(tmp, final, option) for tmp, final, option in pending if tmp is not None]
        backups = {}                 # final -> hard link of the file it replaces
        done = []
        try:
            for tmp, final, option in files:
                if os.path.isfile(final) and not os.path.islink(final):
                    backups[final] = _backup(final)
                try:
                    os.replace(tmp, final)
                except OSError as exc:
                    raise _oserror(option, final, exc) from None
                done.append(final)
        except BaseException:
            for final in reversed(done):          # undo, newest first
                old = backups.get(final)
                if old is not None:
                    try:
                        os.replace(old, final)
                    except OSError:
                        pass
                else:
                    _unlink(final)
            for tmp, _, _ in files:
                _unlink(tmp)
            raise
        finally:
            for old in backups.values():
                _unlink(old)

    def discard(self):
        """Remove every temporary; the final files are not touched."""
        pending, self._pending = self._pending, []
        for tmp, _, _ in pending:
            if tmp is not None:
                _unlink(tmp)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.commit()
        else:
            self.discard()
        return False


class atomic_open:
    """``with atomic_open(path, option, mode) as fh``: one file written to a
    temporary and renamed into place only if the block succeeds."""

    def __init__(self, path, option="output", mode="w", **kwargs):
        self._out = PendingOutputs()
        self._args = (path, option, mode)
        self._kwargs = kwargs
        self._fh = None

    def __enter__(self):
        path, option, mode = self._args
        self._fh = self._out.open(path, option, mode, **self._kwargs)
        return self._fh

    def __exit__(self, exc_type, exc, tb):
        try:
            self._fh.close()
        except OSError as close_exc:     # e.g. disk full on the final flush
            if exc_type is None:
                self._out.discard()
                raise _oserror(self._args[1], self._args[0], close_exc) from None
        if exc_type is None:
            self._out.commit()
        else:
            self._out.discard()
        return False


def _special(path):
    """Whether ``path`` exists and is not a regular file or folder (a device,
    a pipe, a socket)."""
    import stat
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


_UMASK = None


def _umask():
    global _UMASK
    if _UMASK is None:
        _UMASK = os.umask(0o022)
        os.umask(_UMASK)
    return _UMASK


def _backup(path):
    """A hard link to ``path`` under a temporary name beside it (no data is
    copied), or None where the file system has no hard links."""
    folder, name = os.path.split(path)
    for _ in range(8):
        link = os.path.join(folder, f".{name[:80]}.{os.urandom(4).hex()}.bak")
        try:
            os.link(path, link)
            return link
        except FileExistsError:
            continue
        except OSError:
            return None
    return None


def _unlink(path):
    try:
        os.unlink(path)
    except OSError:
        pass
