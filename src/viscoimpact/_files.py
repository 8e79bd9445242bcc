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
* :class:`interrupts` (a context manager and decorator) makes SIGTERM and
  SIGHUP raise :class:`Interrupted` (a :class:`KeyboardInterrupt`) in the
  main thread, as Ctrl-C (SIGINT) does, so that the ``finally``/``except``
  clean-up of every temporary runs on a termination signal too; the
  handlers are restored afterwards.  See :class:`interrupts` for the rules.
"""

from __future__ import annotations

import os
import signal
import sys
import tempfile
import threading

__all__ = ["check_output_path", "PendingOutputs", "atomic_open", "interrupts", "Interrupted",
           "critical", "track_temporary", "received_signal", "exit_status"]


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
    _check_link(text, option)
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


def _check_link(path, option):
    """A ValueError for a symbolic link that cannot be written through (a loop:
    open() fails with ELOOP, and renaming onto it would replace the link)."""
    if os.path.islink(path):
        try:
            os.stat(path)
        except OSError as exc:
            import errno
            if exc.errno == errno.ELOOP:
                raise ValueError(f"{option}: {path!r} is a symbolic link that leads to itself "
                                 f"({exc.strerror})") from None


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
        self._readers = []        # write ends of FIFOs, held open until the end

    def path(self, final, option="output"):
        """A temporary path beside ``final`` that is renamed to it on commit."""
        final = os.fspath(final)
        if os.path.islink(final):
            _check_link(final, option)
            final = os.path.realpath(final)     # write through the link, as open() does
        if _special(final):
            # /dev/null, a named pipe, a terminal: written directly (renaming a
            # temporary onto a device would replace the device node)
            if _is_fifo(final):
                self._readers.append(_wait_for_reader(final, option))
            self._pending.append((None, final, option))
            return final
        folder, name = os.path.split(final)
        with critical():          # a signal cannot come between creating and recording
            try:
                fd, tmp = tempfile.mkstemp(prefix=f".{name[:80]}.", suffix=".part",
                                           dir=folder or ".")
            except OSError as exc:
                raise _oserror(option, final, exc) from None
            self._pending.append((tmp, final, option))
            track_temporary(tmp)
            try:
                os.chmod(tmp, 0o666 & ~_umask())    # the permissions open() would give
            except OSError:
                pass
            os.close(fd)
        return tmp

    def open(self, final, option="output", mode="w", **kwargs):
        """Open a temporary for ``final`` (text mode ``"w"`` by default)."""
        tmp = self.path(final, option)
        try:
            return open(tmp, mode, **kwargs)
        except OSError as exc:
            raise _oserror(option, final, exc) from None
        except BaseException:           # interrupted: no temporary without its file object
            if tmp != final:
                self._pending = [p for p in self._pending if p[0] != tmp]
                with critical():
                    _unlink(tmp)
                    _forget(tmp)
            raise

    def _release(self):
        readers, self._readers = self._readers, []
        for fd in readers:
            try:
                os.close(fd)
            except OSError:
                pass

    def commit(self):
        """Rename every temporary to its final name (in the order opened).

        All or nothing: if a rename fails, the files already renamed are
        put back as they were (an earlier file of the same name is restored
        from a hard-link backup made just before), the other temporaries are
        removed, and a :class:`ValueError` names the option."""
        with critical():         # a signal while renaming waits until all are in place
            try:
                self._commit()
            finally:
                self._release()

    def _commit(self):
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
                _forget(tmp)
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
                _forget(tmp)
            raise
        finally:
            for old in backups.values():
                _unlink(old)

    def discard(self):
        """Remove every temporary; the final files are not touched."""
        with critical():
            self._release()
            pending, self._pending = self._pending, []
            for tmp, _, _ in pending:
                if tmp is not None:
                    _unlink(tmp)
                    _forget(tmp)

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
        try:
            self._fh = self._out.open(path, option, mode, **self._kwargs)
        except BaseException:           # (__exit__ is not called when __enter__ fails)
            self._out.discard()
            raise
        return self._fh

    def __exit__(self, exc_type, exc, tb):
        with critical():
            try:
                self._fh.close()
            except OSError as close_exc:     # e.g. disk full on the final flush
                if exc_type is None:
                    self._out.discard()
                    raise _oserror(self._args[1], self._args[0], close_exc) from None
            except BaseException:
                self._out.discard()
                raise
            if exc_type is None:
                self._out.commit()
            else:
                self._out.discard()
        return False


#: how long an output FIFO may wait for its reader [s]
FIFO_WAIT = 10.0


def _is_fifo(path):
    import stat
    try:
        return stat.S_ISFIFO(os.stat(path).st_mode)
    except (OSError, ValueError):
        return False


def _wait_for_reader(path, option, wait=None):
    """A write end of the FIFO ``path``, opened once a reader has opened it
    (at most :data:`FIFO_WAIT` seconds; a FIFO without a reader would block
    ``open()`` forever).  Held open while the command writes, so that the
    reader sees the end of the data only when the command is done."""
    import time
    wait = FIFO_WAIT if wait is None else wait
    flags = os.O_WRONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    t0 = time.monotonic()
    while True:
        try:
            return os.open(path, flags)
        except OSError as exc:
            import errno
            if exc.errno != errno.ENXIO:            # ENXIO: no reader yet
                raise _oserror(option, path, exc) from None
        if time.monotonic() - t0 >= wait:
            raise ValueError(f"{option}: {path!r} is a FIFO (named pipe) that no process "
                             f"reads: waited {wait:g} s for a reader")
        time.sleep(0.01)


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


# ---------------------------------------------------------------------------
# termination signals


class Interrupted(KeyboardInterrupt):
    """A termination signal (SIGINT, SIGTERM, SIGHUP) received inside
    :class:`interrupts`, raised in the main thread as Ctrl-C raises
    :class:`KeyboardInterrupt`; ``signum`` is the signal."""

    def __init__(self, signum):
        self.signum = int(signum)
        try:
            name = signal.Signals(self.signum).name
        except ValueError:
            name = f"signal {self.signum}"
        super().__init__(f"interrupted by {name}")


def exit_status(exc):
    """The exit status of a process stopped by ``exc`` (a KeyboardInterrupt):
    128 + the signal number (130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP)."""
    return 128 + getattr(exc, "signum", int(signal.SIGINT))


class _State:
    depth = 0             # nested interrupts() blocks
    saved = {}            # signum -> the handler the outermost block replaced
    critical = 0          # nested critical() sections
    pending = None        # a signal received in a critical section
    raised = None         # the signal already raised (later ones are not)
    resend = False        # ``raised`` was lost in a finaliser: it is sent again
    temporaries = set()   # files to remove if the outermost block fails
    hook = None           # the sys.unraisablehook the outermost block replaced


def _in_hook(frame):
    """Whether ``frame`` runs inside :func:`_unraisable` (an exception raised
    there is printed by Python as 'Exception ignored in sys.unraisablehook')."""
    code = _unraisable.__code__
    while frame is not None:
        if frame.f_code is code:
            return True
        frame = frame.f_back
    return False


def _handler(signum, frame):
    if _State.raised is not None and not _State.resend:
        return                      # already stopping: the clean-up is not interrupted
    if _State.critical:
        if _State.pending is None:
            _State.pending = signum   # raised when the critical section ends
        return
    if _State.resend and _in_hook(frame):
        return                      # the resending thread sends it once more
    _State.raised, _State.resend = signum, False
    raise Interrupted(signum)


def _signals():
    """(signum, the handler that may be replaced) of SIGINT, SIGTERM, SIGHUP."""
    out = []
    for name in ("SIGINT", "SIGTERM", "SIGHUP"):
        signum = getattr(signal, name, None)
        if signum is not None:
            out.append((signum, signal.default_int_handler if name == "SIGINT"
                        else signal.SIG_DFL))
    return out


def _install():
    saved = {}
    if threading.current_thread() is not threading.main_thread():
        return saved                # only the main thread may set handlers
    for signum, default in _signals():
        try:
            old = signal.getsignal(signum)
            # only the default action is replaced: a handler of the caller's, or
            # an ignored signal (nohup, a background job) stays as it is
            if old is default:
                signal.signal(signum, _handler)
                saved[signum] = old
        except (OSError, ValueError, RuntimeError):
            pass
    return saved


_RESEND_LOCK = threading.Lock()


def _resend(signum):
    # from another thread, until the handler has raised it in the main thread's
    # ordinary code (a signal landing in the hook itself is dropped by the
    # handler; one landing in another finaliser brings the hook back) or the
    # block has ended (its __exit__ raises it then)
    import time
    time.sleep(0.001)
    for _ in range(2000):
        # (under the lock: the block cannot restore the default action between
        # the test and the signal, which would then kill the process)
        with _RESEND_LOCK:
            if not (_State.resend and _State.depth):
                return
            try:
                os.kill(os.getpid(), signum)
            except OSError:
                return
        time.sleep(0.005)


def _unraisable(unraisable):
    """sys.unraisablehook inside the block: an :class:`Interrupted` raised in a
    finaliser (a ``__del__``, a weak-reference callback, importlib's module-lock
    callback) can only be printed and dropped by Python, and the command would
    go on; it is sent again instead (fuzz ``signals`` entry).  Once the
    interrupt has been raised, any other exception of a finaliser is its
    consequence and is not printed; before it, it is printed as usual."""
    exc = unraisable.exc_value
    if (isinstance(exc, Interrupted) and _State.depth and _State.raised == exc.signum
            and _State.hook is not None):
        # ``raised`` stays set, so that a signal that lands in this hook (the
        # thread's start waits on a lock) is not raised here, where Python
        # would print it as 'Exception ignored in sys.unraisablehook' (fuzz
        # ``signals`` seed 154: 14 inputs)
        if not _State.resend:
            _State.resend = True
            threading.Thread(target=_resend, args=(exc.signum,), daemon=True).start()
        return
    if _State.depth and _State.raised is not None and _State.hook is not None:
        # a finaliser failing while the interrupt unwinds the command, on a
        # structure it left half-updated (matplotlib's callback registry: a
        # KeyError in ``CallbackRegistry._remove_proxy``, fuzz ``signals`` seed
        # 164, 3 inputs): a consequence of the interrupt, not printed
        return
    (_State.hook or sys.__unraisablehook__)(unraisable)


def _restore(saved):
    for signum, old in saved.items():
        try:
            signal.signal(signum, old)
        except (OSError, ValueError, RuntimeError):
            pass


class interrupts:
    """SIGTERM and SIGHUP raise :class:`Interrupted` in the main thread, as
    SIGINT (Ctrl-C) raises :class:`KeyboardInterrupt`, while the block runs.

    Use as ``with interrupts():`` or as a decorator.  By default a
    termination signal kills the process at once, so that no ``finally``
    clause runs and the temporaries of :class:`PendingOutputs` (and
    ``sweep(out=DIR)``'s ``.npy.part``) stay behind; inside the block it
    unwinds the stack like Ctrl-C instead.  The rules:

    * only a signal whose handler is the default is taken over (a handler of
      the caller's, or a signal ignored by ``nohup``, stays as it is), only
      in the main thread (elsewhere the block changes nothing), and the
      handlers are restored when the outermost block ends (blocks nest);
    * a signal inside :func:`critical` (creating, renaming or removing the
      temporaries) is raised when the section ends;
    * once one signal has been raised, further ones are ignored until the
      outermost block ends, so that the clean-up it triggers runs to the end;
    * when the outermost block ends with an exception, every temporary still
      recorded by :func:`track_temporary` is removed (the last resort for a
      signal that lands between two statements of a clean-up); a signal held
      back by a critical section is raised after the handlers are restored.
    """

    def __enter__(self):
        if _State.depth == 0:
            _State.pending = _State.raised = None
            _State.resend = False
            _State.temporaries = set()
            _State.saved = _install()
            if _State.saved:
                _State.hook, sys.unraisablehook = sys.unraisablehook, _unraisable
        _State.depth += 1
        return self

    def __exit__(self, exc_type, exc, tb):
        _State.critical += 1        # the clean-up below is not interrupted
        try:
            _State.depth -= 1
            if _State.depth:
                return False
            if exc_type is not None or _State.raised is not None:   # failed, or interrupted
                for path in list(_State.temporaries):                # (and the signal caught)
                    _unlink(path)
            _State.temporaries = set()
            with _RESEND_LOCK:
                lost, _State.resend = _State.resend, False
            _restore(_State.saved)
            _State.saved = {}
            if _State.hook is not None:
                sys.unraisablehook, _State.hook = _State.hook, None
            pending = _State.pending if _State.raised is None else None
            if lost:                  # lost in a finaliser, not raised again yet
                pending = _State.raised
            _State.pending = _State.raised = None
        finally:
            _State.critical -= 1
        if pending is not None:
            raise Interrupted(pending)
        return False

    def __call__(self, func):
        import functools

        @functools.wraps(func)
        def wrapper(*args, **kwargs):
            with interrupts():
                return func(*args, **kwargs)
        return wrapper


class critical:
    """``with critical():`` -- a section that a signal taken over by
    :class:`interrupts` does not interrupt: the signal is raised when the
    section ends (sections nest).  For the few statements that create,
    rename or remove a temporary and record it."""

    def __enter__(self):
        _State.critical += 1
        return self

    def __exit__(self, exc_type, exc, tb):
        _State.critical -= 1
        if not _State.critical and _State.pending is not None and \
                (_State.raised is None or _State.resend) and _State.depth:
            signum, _State.pending = _State.pending, None
            _State.raised, _State.resend = signum, False
            raise Interrupted(signum)
        return False


def received_signal():
    """The signal already raised as :class:`Interrupted` in the current
    :class:`interrupts` block, or None.  A library may turn the exception into
    another one (pybind11 reports an interrupt during an argument conversion
    as ``TypeError: incompatible function arguments``): an error after this is
    a consequence of the interrupt."""
    return _State.raised


def signal_handled():
    """The signal raised in the current :class:`interrupts` block is being
    handled by ordinary code (the CLI prints its line): one that was lost in
    a finaliser is not sent again, and one held back by a critical section is
    dropped.  Without this, the resent signal landed in the critical section
    of that line and was raised at its end: the line was printed twice (fuzz
    ``signals`` seed 164, input 13641 of shard 1)."""
    with _RESEND_LOCK:
        if _State.depth and _State.raised is not None:
            _State.resend = False
            _State.pending = None


def track_temporary(path):
    """Record the temporary file ``path``: it is removed if the outermost
    :class:`interrupts` block ends with an exception (no-op outside one)."""
    if _State.depth:
        _State.temporaries.add(os.fspath(path))


def _forget(path):
    _State.temporaries.discard(os.fspath(path))


def _after_fork_in_child():
    """A forked child (a worker process of a pool) starts outside any block:
    its signals have their usual effect again (a pool terminates its workers
    with SIGTERM)."""
    if _State.saved:
        _restore(_State.saved)
    _State.depth = _State.critical = 0
    _State.saved, _State.temporaries = {}, set()
    _State.pending = _State.raised = None
    _State.resend = False


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_after_fork_in_child)
