"""``viscoimpact reproduce --out DIR``: the paper's figures, their data and an
HTML report, by :func:`viscoimpact.report.reproduce.reproduce` (imported when
the command runs: it needs matplotlib), with a progress bar on stderr only
when it is a terminal.
"""

from __future__ import annotations

import argparse

from ._common import PROG, MissingDependency, add_verbose, say, write_error

__all__ = ["add_parser", "run"]

_REPRODUCE_NOTES = f"""\
example:
  {PROG} reproduce --out report
  (then open report/index.html in a browser; the command prints its path)

writes, into DIR:
  <figure>.png, <figure>.svg  Figs. 3, 4, 6, 7, 10, 11 of the paper and the
                              figures it lacks (gravity asymptotics with the
                              misprinted (06.8), the plastic-impact domain,
                              the standard solid over (Lambda, rho), and
                              Table 1 against the models fitted by
                              viscoimpact.identify.table1_fits())
  <figure>.csv                every plotted series, computed by the library
  errata.csv                  printed vs corrected vs exact value of each
                              corrected formula, at a sample point
  manifest.json, index.html   the report (self-contained apart from images)

Dimensionless throughout (the paper's units). Takes about a minute, most of it
the Table 1 model fits (--skip-table1 leaves them out: a few seconds).
A progress bar is shown on stderr when it is a terminal (tqdm if installed).
Needs matplotlib: pip install 'viscoimpact[plot]'."""


def add_parser(subparsers):
    """Add ``reproduce`` to the sub-commands of ``viscoimpact``."""
    rp = subparsers.add_parser(
        "reproduce", help="regenerate the paper's figures, their data and an HTML report",
        description="Regenerate the figures of Argatov (2013) and the ones it lacks, with a "
                    "CSV of\nevery plotted series, the errata table and an index.html "
                    "report.",
        epilog=_REPRODUCE_NOTES, formatter_class=argparse.RawDescriptionHelpFormatter)
    rp.add_argument("--out", required=True, metavar="DIR",
                    help="output folder (created if needed; files of the same names are "
                         "replaced)")
    rp.add_argument("--format", nargs="+", choices=("png", "svg"), default=["png", "svg"],
                    dest="formats", metavar="FMT",
                    help="image formats per figure: png, svg or both (default: png svg)")
    rp.add_argument("--no-progress", action="store_true",
                    help="no progress bar, even on a terminal")
    rp.add_argument("--skip-table1", action="store_true",
                    help="leave out the figure of Table 1 against fitted models (made when "
                         "viscoimpact.identify provides table1_fits(); its fits take most of "
                         "the run time)")
    add_verbose(rp)
    rp.set_defaults(func=run)
    return rp


def run(args, stdout):
    """``viscoimpact reproduce ...``: write the report, print the path of its
    index.html; return the exit status."""
    from pathlib import Path
    if not args.out.strip():
        raise ValueError("--out: the folder name is empty")
    if "\x00" in args.out:
        raise ValueError(f"--out: the folder name {args.out!r} contains a NUL byte")
    try:
        from ..report.reproduce import reproduce
        res = reproduce(args.out, progress=None if args.no_progress else "auto",
                        formats=tuple(args.formats), table1=not args.skip_table1)
    except ImportError as exc:
        raise MissingDependency(exc) from exc
    except OSError as exc:
        raise write_error("--out", args.out, exc) from None
    except ValueError as exc:
        msg = str(exc)
        raise ValueError("--out" + msg[len("out_dir"):] if msg.startswith("out_dir") else msg) \
            from None
    n_csv = sum(len(f["csv"]) for f in res.figures) + 1
    say(f"{PROG} reproduce: {len(res.figures)} figures, {n_csv} CSV files and the errata "
        f"table in {res.seconds:.1f} s; open the report in a browser:")
    print(Path(args.out) / "index.html", file=stdout)
    return 0
