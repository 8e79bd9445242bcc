"""What every ``viscoimpact`` sub-command shares: values, parser, errors, output.

* :func:`quantity` is the single place where command-line text becomes a
  number in SI units: a plain number is SI, a quantity such as ``"100 g"``
  is converted with pint (imported lazily, only for such values; a wrong
  dimension is a one-line error); :func:`arg` makes it an argparse ``type=``;
* :class:`Parser` is the argparse parser of the command and of every
  sub-command: a usage error is one line on stderr, exit status 2;
* :func:`run` parses the command line and calls the handler of the chosen
  sub-command, ``func(args, stdout) -> exit status``, turning errors into
  exit statuses: a :class:`ValueError` (bad input, from the command line or
  from the library, also :class:`MissingDependency`) or a
  :class:`RuntimeError` (the library's "outside the supported domain")
  prints exactly one line ``viscoimpact: error: <message>`` on stderr and
  exits with status 2; any other exception is a bug: one line, status 1.
  ``--verbose`` (:func:`add_verbose`) adds the traceback.  Ctrl-C, SIGTERM
  and SIGHUP stop a command with the one line ``viscoimpact: interrupted``
  and exit status 128 + the signal number, its temporary files removed;
* :func:`num` formats numbers for the tables, :func:`json_value` makes a
  result JSON-safe (an infinite or NaN value is ``null``);
* output files: :func:`output_file` (argparse ``type=``) and
  :func:`check_not_input` validate an output path before any work is done,
  :func:`write_error` is the one-line error of a failed write.

This module imports nothing of the sub-commands (they import it).
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
import traceback

import numpy as np

from .._files import (Interrupted, check_output_path, critical, exit_status, interrupts,
                      received_signal, signal_handled)

__all__ = ["PROG", "QuantityError", "quantity", "arg", "count", "Parser", "add_verbose",
           "output_file", "check_not_input", "write_error", "num", "json_value",
           "MissingDependency", "run"]

PROG = "viscoimpact"

# ---------------------------------------------------------------------------
# physical values

_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")
_NUMBER_WITH_UNIT = re.compile(r"^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*[^\d\s.eE+-].*$")

#: what each SI unit of the command line measures, and its spelling for pint
_DIMENSIONS = {
    "kg": ("a mass", "kg"),
    "m": ("a length", "m"),
    "m/s": ("a velocity", "m/s"),
    "m/s^2": ("an acceleration", "m/s**2"),
    "N/m": ("a stiffness", "N/m"),
    "N s/m": ("a damping coefficient", "N*s/m"),
    "s": ("a time", "s"),
}

_UREG = None


def _unit_registry():
    """pint's UnitRegistry, created on first use (pint is imported lazily:
    plain numbers never need it)."""
    global _UREG
    if _UREG is None:
        try:
            import pint
        except ImportError:
            return None
        _UREG = pint.UnitRegistry()
    return _UREG


class QuantityError(ValueError):
    """Bad command-line value of parameter ``name``; ``detail`` is the message
    without the parameter name (argparse prefixes ``argument --name:``)."""

    def __init__(self, name, detail):
        super().__init__(f"{name}: {detail}")
        self.name = name
        self.detail = detail


def _with_units(text, name, unit):
    """``text`` such as ``"100 g"`` converted with pint to a float in ``unit``."""
    what, pint_unit = _DIMENSIONS.get(unit, (f"a value in {unit}", unit))
    ureg = _unit_registry()
    if ureg is None:
        raise QuantityError(name, f"unit strings such as {text!r} need pint: pip install "
                                  f"'viscoimpact[units]' (or give a plain number in {unit})")
    try:
        q = ureg.Quantity(text)
    except Exception as exc:  # noqa: BLE001 - pint's parser raises many kinds
        # (PintError, AssertionError, tokenize.TokenError, ZeroDivisionError, ...:
        # found by fuzz/fuzz_inputs.py); all of them mean "not a quantity"
        msg = str(exc).strip().splitlines()[0].rstrip(".") if str(exc).strip() else \
            type(exc).__name__
        raise QuantityError(name, f"expected {what} ({unit}), got {text!r}: {msg}") from None
    if pint_unit in ("-", "", "1"):
        pint_unit = "dimensionless"       # pint does not parse "-" as a unit
    try:
        target = ureg.Quantity(1.0, pint_unit)
    except Exception:  # noqa: BLE001 - an option whose unit pint does not know
        raise QuantityError(name, f"expected a plain number in {unit}, got {text!r}") from None
    if not isinstance(q, ureg.Quantity) or q.dimensionality != target.dimensionality:
        dim = str(q.dimensionality) if isinstance(q, ureg.Quantity) else "dimensionless"
        dim = dim if dim.startswith("[") else f"[{dim}]"
        raise QuantityError(name, f"expected {what} ({unit}), got {text!r} {dim}")
    try:
        value = float(q.to(pint_unit).magnitude)
    except Exception as exc:  # noqa: BLE001 - offset units, complex magnitudes, ...
        raise QuantityError(name, f"cannot convert {text!r} to {unit}: "
                                  f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
                            ) from None
    return value


def quantity(text, name, unit):
    """Convert the command-line text of parameter ``name`` to a float in ``unit``.

    The single entry point for every physical value on the command line.
    ``text`` is either a plain number, taken to be in SI units (``unit``,
    e.g. ``"kg"``), or a number with a unit such as ``"100 g"``,
    ``"25 mm"``, ``"2 MN/m"``, ``"0.35 ms"`` or ``"20 N*s/m"``, converted to
    ``unit`` with pint (imported only then; the ``units`` extra).  Range
    checks (``m > 0`` and so on) are left to the library, which names the
    parameter as well.

    Raises
    ------
    ValueError
        With a message naming ``name`` and ``unit`` if ``text`` is not a
        finite number; :class:`QuantityError` (a ValueError) for a unit of
        the wrong dimension (``m: expected a mass (kg), got '25 mm'
        [length]``), an unknown unit, or a unit string without pint.
    """
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        value = float(text)
    else:
        s = str(text).strip()
        try:
            value = float(s)
        except ValueError:
            if not _NUMBER_WITH_UNIT.match(s):
                raise ValueError(f"{name} must be a number in {unit}, got {text!r}") from None
            value = _with_units(s, name, unit)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number in {unit}, got {text!r}")
    return value


def arg(name, unit, *, named=False):
    """argparse ``type=`` for parameter ``name``: :func:`quantity` with
    argparse's error reporting (``argument --name: <message>``).

    A unit error (:class:`QuantityError`) is reported by its detail, without
    the parameter name that argparse already gives, unless ``named`` (the
    convention of ``analyze`` and ``fit``: ``argument --m: m: expected a
    mass ...``)."""
    def convert(text):
        try:
            return quantity(text, name, unit)
        except QuantityError as exc:
            raise argparse.ArgumentTypeError(str(exc) if named else exc.detail) from None
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    convert.__name__ = f"{name} [{unit}]"
    return convert


def count(name, minimum):
    """argparse ``type=`` for a whole number ``name`` of at least ``minimum``."""
    def convert(text):
        try:
            v = int(str(text).strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got {text!r}") from None
        if v < minimum:
            raise argparse.ArgumentTypeError(f"{name} must be >= {minimum}, got {v}")
        return v
    convert.__name__ = name
    return convert


# ---------------------------------------------------------------------------
# the parser


class Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors are one line on stderr (exit 2).

    It also takes every negative number (``-1e-3`` too, not only ``-1`` and
    ``-0.5`` as argparse does before Python 3.13) as a value, not an option,
    so that ``--m -1e-3`` is reported by the range check of ``m``.
    """

    def __init__(self, *args, **kwargs):
        # no abbreviated options: "--c out" must not silently mean "--csv out"
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message):
        self.exit(2, f"{PROG}: error: {_one_line(message)} (see '{self.prog} --help')\n")


def _one_line(text):
    return " ".join(str(text).split())


def add_verbose(group):
    """``--verbose`` on a sub-command (or one of its argument groups); the
    top-level parser has its own, so it may come before the command too."""
    group.add_argument("--verbose", action="store_true", default=argparse.SUPPRESS,
                       help="show the traceback of an error")


# ---------------------------------------------------------------------------
# output files


def output_file(option, suffixes=None):
    """argparse ``type=`` for the output file of ``option``: the path checked
    by :func:`viscoimpact._files.check_output_path` while parsing (an
    existing folder, a valid name, one of ``suffixes``)."""
    prefix = f"{option}: "

    def convert(text):
        try:
            return check_output_path(text, option, suffixes=suffixes)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc).removeprefix(prefix)) from None
    convert.__name__ = option
    return convert


def check_not_input(path, option, inputs):
    """Raise a ValueError if the output file ``path`` of ``option`` is one of
    the input files ``inputs`` (the same path or the same file by a link):
    it would be overwritten."""
    for src in inputs:
        try:
            same = os.path.exists(src) and os.path.samefile(path, src)
        except (OSError, ValueError):
            same = False
        if same or os.path.abspath(path) == os.path.abspath(src):
            what = "the input trace" if len(inputs) == 1 else f"the input trace {src!r}"
            raise ValueError(f"{option}: {path!r} is {what}; give another file name "
                             f"(it would be overwritten)")


def write_error(option, path, exc):
    """The one-line ValueError for an :class:`OSError` ``exc`` while writing
    ``path`` (the output of ``option``); raise it ``from None``."""
    return ValueError(f"{option}: cannot write {path!r}: {exc.strerror or exc}")


class MissingDependency(ValueError):
    """An optional dependency is missing (one line, exit status 2)."""

    def __init__(self, exc):
        super().__init__(str(exc))


# ---------------------------------------------------------------------------
# numbers in tables and JSON


def num(x, digits=4):
    """``x`` to ``digits`` significant digits; exponent form outside
    [1e-3, 1e5) so that stiffnesses line up (``3e+06``, ``3e+05``)."""
    x = float(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if x != 0 and not 1e-3 <= abs(x) < 1e5:
        mant, exp = f"{x:.{digits - 1}e}".split("e")
        if "." in mant:
            mant = mant.rstrip("0").rstrip(".")
        return f"{mant}e{exp}"
    return f"{x:.{digits}g}"


def json_value(v):
    """``v`` (nested dicts, lists, numpy scalars) as plain JSON values: an
    infinite or NaN number becomes ``None`` (JSON has neither)."""
    if isinstance(v, dict):
        return {str(k): json_value(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [json_value(x) for x in v]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        v = float(v)
        return None if math.isinf(v) or math.isnan(v) else v
    return v


# ---------------------------------------------------------------------------
# running a command


def _error(message):
    say(f"{PROG}: error: {_one_line(message)}")


def say(line, stream=None):
    """Write one status ``line`` (default: to stderr) whole: in one write, in
    a critical section, flushed.  ``print`` writes the text and its newline
    apart, and a signal between them joined the line to ``viscoimpact:
    interrupted`` (fuzz ``signals`` seed 156: ``wrote h.csv (...)viscoimpact:
    interrupted``)."""
    stream = sys.stderr if stream is None else stream
    with critical():
        stream.write(f"{line}\n")
        stream.flush()


def run(build_parser, argv=None):
    """Parse ``argv`` (default ``sys.argv[1:]``) with the parser that
    ``build_parser()`` returns and run the chosen command; return the exit
    status (0 success, 2 invalid input, 1 internal error, 128 + the signal
    number when interrupted: 130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP).

    The command runs inside :class:`viscoimpact._files.interrupts`: SIGTERM
    and SIGHUP unwind it as Ctrl-C does, so that its temporaries are removed;
    an interrupted command prints exactly ``viscoimpact: interrupted`` on
    stderr (``--verbose`` adds the traceback)."""
    verbose = "--verbose" in (sys.argv[1:] if argv is None else argv)
    said = None                                # the status of the line printed
    try:
        with interrupts():
            try:
                code = _run(build_parser, argv)
            except KeyboardInterrupt as exc:   # Ctrl-C, or SIGTERM/SIGHUP (Interrupted);
                said = _interrupted(exc, verbose)   # (a second signal is ignored here)
                return said
            if received_signal() is not None:  # caught on the way, but it was received
                said = _interrupted(Interrupted(received_signal()), verbose)
                return said
            _flush_stdout()                    # before the handlers are restored
            return code
    except KeyboardInterrupt as exc:           # one held back to the end of the block,
        if said is not None:                   # or a second Ctrl-C once the handlers are
            return said                        # restored (fuzz signals: a second line)
        return _interrupted(exc, verbose)


def _flush_stdout():
    """Flush the printed result while a signal still unwinds the command: once
    ``interrupts()`` has restored the handlers, SIGTERM kills the process, and
    a result still in the buffer of a piped or redirected stdout was lost with
    the files already in place (fuzz signals, seed 152002, input 501)."""
    try:
        sys.stdout.flush()
    except (OSError, ValueError):             # closed, or a closed pipe (| head)
        pass


def _interrupted(exc, verbose):
    signal_handled()          # a signal lost in a finaliser: not sent once more
    try:
        with critical():
            if verbose:
                traceback.print_exception(exc)
            say(f"{PROG}: interrupted")
    except (OSError, ValueError):              # stderr closed as well
        pass
    return exit_status(exc)


def _run(build_parser, argv):
    import warnings
    warnings.simplefilter("ignore", RuntimeWarning)  # numpy's, on stderr, are not for users
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:          # --help, --version, usage errors
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    verbose = getattr(args, "verbose", False)
    try:
        return args.func(args, sys.stdout)
    except Exception as exc:  # noqa: BLE001 - an error that an interrupt turned into
        if received_signal() is not None:      # another (see _files.received_signal)
            raise Interrupted(received_signal()) from exc
        return _failed(exc, verbose)


def _failed(exc, verbose):
    """The exit status of the error ``exc`` of a command, its message printed:
    2 for bad input (ValueError; RuntimeError, the library's "outside the
    supported domain"), 0 for a closed pipe (e.g. piped into ``head``), 1 for
    anything else (a bug: said so in one line)."""
    if isinstance(exc, BrokenPipeError):
        return 0
    if verbose:
        traceback.print_exception(exc)
    if isinstance(exc, (ValueError, RuntimeError)):
        _error(exc)
        return 2
    _error(f"internal error: {type(exc).__name__}: {exc} (please report it; "
           f"--verbose shows the traceback)")
    return 1
