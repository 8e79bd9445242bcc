"""``viscoimpact analyze FILE... --rig RIG.toml``: raw lab recordings, one or a batch.

A thin layer over :func:`viscoimpact.lab.batch.analyze_batch` (and, through
it, :func:`viscoimpact.lab.pipeline.analyze_recording`):

* :func:`add_lab_options` adds the options of the rig mode to ``analyze``;
* :func:`run_lab` loads the rig with the command-line overrides
  (:data:`RIG_OVERRIDES`), checks every output path, analyses the files,
  writes ``--csv``, ``--plot`` and ``--report`` and prints the table or the
  JSON.

Exit status: 0; 2 for a bad option or rig value (one line, before any file
is read), and for the failure of a single FILE; with several files a failed
file is reported in its row, the others go on, and the status is 1.
"""

from __future__ import annotations

import argparse
import glob
import json
import os

from ._common import check_not_input, count, json_value, say, write_error
from ._trace import named_arg

__all__ = ["add_lab_options", "run_lab", "refuse_lab_options", "RIG_OVERRIDES", "expand_files"]

#: Command-line options that override the rig: argparse dest -> rig key (dotted).
RIG_OVERRIDES = {
    "m": "mass", "g": "gravity", "h0": "drop.height", "h0_sd": "drop.height_uncertainty",
    "radius": "specimen.radius", "diameter": "specimen.diameter",
    "thickness": "specimen.thickness", "time_unit": "time_unit",
    "force_col": "channels.force.column", "accel_col": "channels.acceleration.column",
    "force_sensitivity": "channels.force.sensitivity",
    "accel_sensitivity": "channels.acceleration.sensitivity",
    "force_polarity": "channels.force.polarity",
    "accel_polarity": "channels.acceleration.polarity",
}

#: Options of the rig mode only: dest -> option.
_LAB_ONLY = {"force_sensitivity": "--force-sensitivity", "accel_sensitivity": "--accel-sensitivity",
             "force_polarity": "--force-polarity", "accel_polarity": "--accel-polarity",
             "v0_sd": "--v0-sd", "h0_sd": "--h0-sd", "bounce": "--bounce", "window": "--window",
             "filter": "--filter", "group": "--group", "plot": "--plot", "report": "--report",
             "plausibility": "--plausibility", "segment": "--segment"}
#: Options of the plain trace only: dest -> (option, what to use with --rig).
_TRACE_ONLY = {"signal_unit": ("--signal-unit", "unit = \"...\" in the rig's [channels.NAME]"),
               "polarity": ("--polarity", "--force-polarity or --accel-polarity"),
               "baseline": ("--baseline", "the rig's [baseline] table")}


def _polarity(text):
    t = str(text).strip().lower()
    if t in ("1", "+1", "-1", "auto"):
        return t if t == "auto" else int(t)
    raise argparse.ArgumentTypeError(f"expected 1, -1 or auto, got {text!r}")


def _text(name):
    def convert(text):
        if not str(text).strip() or "\x00" in str(text):
            raise argparse.ArgumentTypeError(f"{name}: expected a value, got {text!r}")
        return str(text)
    convert.__name__ = name
    return convert


def add_lab_options(p):
    """The rig-mode options of ``analyze``."""
    r = p.add_argument_group("raw recordings (with --rig; the options above then override "
                             "the rig)")
    r.add_argument("--rig", default=None, metavar="RIG.toml",
                   help="the rig file: impactor mass, specimen, channels and sensitivities "
                        "(docs/lab.md); FILE... are then raw recordings (LVM, TDMS, CSV)")
    r.add_argument("--force-sensitivity", type=_text("force sensitivity"), default=None,
                   metavar="S", help="load cell sensitivity, e.g. '0.225 mV/N' (overrides the rig)")
    r.add_argument("--accel-sensitivity", type=_text("acceleration sensitivity"), default=None,
                   metavar="S", help="accelerometer sensitivity, e.g. '1.023 mV/g' (g: standard "
                                     "gravity)")
    r.add_argument("--force-polarity", type=_polarity, default=None, metavar="P",
                   help="1, -1 or auto (overrides the rig)")
    r.add_argument("--accel-polarity", type=_polarity, default=None, metavar="P",
                   help="1, -1 or auto (overrides the rig)")
    r.add_argument("--v0-sd", type=named_arg("v0_sd", "m/s"), default=None, metavar="SD",
                   help="standard uncertainty of --v0 [m/s] (default 0)")
    r.add_argument("--h0-sd", type=named_arg("h0_sd", "m"), default=None, metavar="SD",
                   help="standard uncertainty of --h0 [m] (without it the drop height is "
                        "reported but used only if no other route exists)")
    r.add_argument("--bounce", type=count("bounce", 0), default=None, metavar="N",
                   help="analyse contact N (0: the first impact, the default; 1: the first "
                        "bounce)")
    r.add_argument("--window", type=named_arg("window", "s"), nargs=2, default=None,
                   metavar=("T0", "T1"), help="analyse the record between T0 and T1 [s]")
    r.add_argument("--filter", action="append", default=None, metavar="SPEC",
                   help="CFC1000, CFC600, lowpass:5kHz, none (both channels; force=SPEC or "
                        "acceleration=SPEC for one; repeatable); default the rig's (none)")
    r.add_argument("--segment", default=None, metavar="N",
                   help="LVM: the segment to read (0-based) or 'all' (default all if "
                        "contiguous)")
    r.add_argument("--group", default=None, metavar="KEY",
                   help="group of the summary: height (default: the drop height, from the rig "
                        "or the measured v0, binned), none, re:PATTERN (on the file name), "
                        "meta:KEY (a header tag), or a key/pattern")
    r.add_argument("--plausibility", choices=("raise", "warn"), default="raise",
                   help="an unphysical result is an error (raise, default) or a warning (warn)")


def refuse_lab_options(args):
    """Without ``--rig``: an option of the rig mode is an error naming it."""
    for dest, opt in _LAB_ONLY.items():
        v = getattr(args, dest, None)
        if v is not None and not (dest == "plausibility" and v == "raise"):
            raise ValueError(f"{opt} needs --rig RIG.toml (raw recordings)")
    for dest in ("plot", "report"):
        if getattr(args, dest, None) is not None:
            raise ValueError(f"--{dest} needs --rig RIG.toml (raw recordings)")
    if getattr(args, "no_progress", False):
        raise ValueError("--no-progress needs --rig RIG.toml (raw recordings)")


def expand_files(items):
    """The FILE arguments with globs expanded (a name that exists is kept as it is;
    a pattern that matches nothing is an error)."""
    out = []
    for it in items:
        if any(c in it for c in "*?[") and not os.path.exists(it):
            hits = sorted(glob.glob(it))
            if not hits:
                raise ValueError(f"no file matches {it!r}")
            out += [h for h in hits if os.path.isfile(h)] or hits
        else:
            out.append(it)
    return out


def _check_dir(path, option):
    """An output folder: a valid name, not a file, its parent a folder."""
    text = str(path)
    if not text.strip():
        raise ValueError(f"{option}: the folder name is empty")
    if "\x00" in text:
        raise ValueError(f"{option}: the folder name {text!r} contains a NUL byte")
    if os.path.exists(text) and not os.path.isdir(text):
        raise ValueError(f"{option}: {text!r} exists and is not a folder")
    parent = os.path.dirname(os.path.abspath(text.rstrip("/" + os.sep) or text))
    if not os.path.isdir(parent):
        raise ValueError(f"{option}: the folder {parent!r} of {text!r} does not exist")
    return text


def _load_rig(args):
    from ..lab import load_rig
    over = {}
    for dest, key in RIG_OVERRIDES.items():
        v = getattr(args, dest, None)
        if v is None:
            continue
        if dest in ("force_col", "accel_col"):
            t = str(v).strip()
            v = int(t) if t.isdigit() else t
        over[key.replace(".", "__")] = v
    return load_rig(args.rig, **over)


def run_lab(args, stdout):
    """``analyze FILE... --rig RIG.toml``; return the exit status."""
    from ..lab.batch import analyze_batch
    for dest, (opt, instead) in _TRACE_ONLY.items():
        if getattr(args, dest, None) is not None:
            raise ValueError(f"{opt} does not apply with --rig: use {instead}")
    if args.time_col is not None:
        raise ValueError("--time-col does not apply with --rig: the reader finds the time "
                         "(an LVM X column or X0 + i*Delta_X, a column named Time)")
    files = expand_files(args.file)
    if args.csv is not None:
        from .._files import check_output_path
        check_output_path(args.csv, "--csv")
        check_not_input(args.csv, "--csv", files)
    for opt in ("plot", "report"):
        if getattr(args, opt) is not None:
            _check_dir(getattr(args, opt), f"--{opt}")
            check_not_input(getattr(args, opt), f"--{opt}", files)
    rig = _load_rig(args)
    reader = {}
    if args.segment is not None:
        s = args.segment.strip()
        reader["segment"] = int(s) if s.isdigit() else s
    options = dict(v0=args.v0, v0_sd=args.v0_sd, bounce=args.bounce,
                   window=None if args.window is None else tuple(args.window),
                   filters=args.filter, threshold=args.threshold, release=args.release,
                   sigma_ref=args.sigma_ref, smooth=args.smooth,
                   plausibility=args.plausibility, reader=reader or None)
    if args.v0_sd is not None and args.v0 is None:
        raise ValueError("--v0-sd needs --v0")
    if args.h0_sd is not None and args.h0 is None and rig.drop.height is None:
        raise ValueError("--h0-sd needs --h0 (or a [drop] height in the rig)")
    _check_options(rig, options)
    progress = False if args.no_progress else "auto"
    batch = analyze_batch(files, rig, group=args.group, progress=progress, **options)
    single = len(files) == 1
    if single and batch.failed:
        raise ValueError(batch.failed[0].error)
    _write_outputs(args, batch)
    verbose = getattr(args, "verbose", False)
    if args.json:
        obj = batch.results[0].to_dict() if single else batch.to_dict()
        if single:
            obj["group"] = batch.groups[0]
        print(json.dumps(json_value(obj), indent=2, allow_nan=False), file=stdout)
    elif single:
        print(batch.results[0].describe(verbose=verbose), file=stdout)
    else:
        if verbose:
            for r in batch.ok:
                print(r.describe(verbose=True) + "\n", file=stdout)
        print(str(batch), file=stdout)
    for opt, what in (("csv", "table of tests"), ("plot", "figures"), ("report", "report")):
        if getattr(args, opt) is not None and not args.json:
            print(f"{what} written to {getattr(args, opt)}", file=stdout)
    if batch.failed:
        say(f"viscoimpact: {len(batch.failed)} of {len(files)} recordings failed (see their "
            f"rows); exit status 1")
        return 1
    return 0


def _check_options(rig, options):
    """The options the pipeline would refuse on every file: checked once, before
    any file is read (a one-line error, exit status 2)."""
    from ..lab.pipeline import parse_filters
    if options["filters"] is not None:
        parse_filters(options["filters"], tuple(rig.channels))
    w = options["window"]
    if w is not None and not w[0] < w[1]:
        raise ValueError(f"--window: T0 must be before T1, got {w[0]!r} {w[1]!r} s")
    if options["bounce"] is not None and options["window"] is not None:
        raise ValueError("give --bounce or --window, not both")
    from .._validate import as_param
    as_param(options["threshold"], "threshold", unit="noise sd")
    as_param(options["release"], "release", unit="noise sd")
    if options["release"] > options["threshold"]:
        raise ValueError(f"release must be <= threshold ({options['threshold']!r}), got "
                         f"{options['release']!r}")
    as_param(options["sigma_ref"], "sigma_ref", unit="Pa")
    if options["v0"] is not None:
        as_param(options["v0"], "v0", unit="m/s")
        if options["v0_sd"] is not None:
            as_param(options["v0_sd"], "v0_sd", allow_zero=True, unit="m/s")
            if not options["v0_sd"] < options["v0"]:
                raise ValueError(f"v0_sd must be smaller than v0 = {options['v0']!r} m/s, got "
                                 f"{options['v0_sd']!r} m/s")


def _write_outputs(args, batch):
    if args.csv is not None:
        try:
            batch.to_csv(args.csv, "--csv")
        except OSError as exc:
            raise write_error("--csv", args.csv, exc) from None
    if args.plot is not None:
        from ..report.lab_plots import plot_batch
        plot_batch(batch, args.plot, option="--plot")
    if args.report is not None:
        from ..report.lab_report import write_report
        write_report(batch, args.report, option="--report")
