"""Shards of a fuzzing run (``fuzz_inputs.py --jobs J`` / ``--shard I/J``).

``--jobs J`` starts J processes of ``fuzz_inputs.py``, shard 1/J ... J/J,
each with its share of ``--n`` (:func:`shard_inputs`, summing to ``--n``) and
its own seed, ``1000 * SEED + I`` (:func:`shard_seed`; ``SEED`` itself for one
job), so that one run of 1e5 inputs uses every core; their counts are summed
and their problems merged.  ``--shard I/J`` runs one of them alone (the same
inputs as process I of ``--jobs J``): a problem of a shard is reproduced so.
Each shard writes its progress lines on stderr, tagged ``[ENTRY#I/J]``.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile


def shard_seed(seed, i, jobs):
    """The seed of shard ``i`` (1 ... ``jobs``) of a ``--jobs`` run of ``seed``:
    ``seed`` itself for one job, else ``1000 * seed + i``."""
    return seed if jobs == 1 else 1000 * seed + i


def shard_inputs(n, i, jobs):
    """How many of the ``n`` inputs shard ``i`` (1 ... ``jobs``) runs (they sum to ``n``)."""
    return n // jobs + (1 if i <= n % jobs else 0)


def parse_shard(text):
    """argparse ``type=`` of ``--shard I/J``."""
    try:
        i, j = (int(x) for x in text.split("/"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--shard takes I/J, got {text!r}") from None
    if not 1 <= i <= j:
        raise argparse.ArgumentTypeError(f"--shard I/J needs 1 <= I <= J, got {text!r}")
    return i, j


def summarise(n, seed, probs, dt, cpu):
    """The JSON summary of one entry's run (``--json``)."""
    return dict(inputs=n, seed=seed, problems=len(probs), seconds=round(dt, 1),
                cpu_seconds=round(cpu, 1), examples=[[str(p[-1])[:1000], repr(p[0])[:600]]
                                            for p in probs[:10]])


def run_jobs(a, script):
    """``--jobs J``: J processes of ``script`` (fuzz_inputs.py), shard 1/J ...
    J/J, each with its own seed (:func:`shard_seed`) and share of the inputs
    (:func:`shard_inputs`); their counts summed and their problems merged."""
    with tempfile.TemporaryDirectory() as tmp:
        procs = []
        for i in range(1, a.jobs + 1):
            cmd = [sys.executable, script, "--entry", a.entry, "--n",
                   str(a.n), "--seed", str(a.seed), "--shard", f"{i}/{a.jobs}",
                   "--progress", str(a.progress), "--json", os.path.join(tmp, f"{i}.json")]
            procs.append(subprocess.Popen(cmd, stdout=subprocess.DEVNULL))
        try:
            codes = [p.wait() for p in procs]
        except KeyboardInterrupt:
            for p in procs:
                p.send_signal(signal.SIGINT)
            for p in procs:
                p.wait()
            raise
        parts = []
        for i in range(1, a.jobs + 1):
            try:
                with open(os.path.join(tmp, f"{i}.json")) as fh:
                    parts.append(json.load(fh))
            except (OSError, ValueError):
                parts.append(None)
    summary = {}
    failed = [i + 1 for i, (c, part) in enumerate(zip(codes, parts)) if part is None]
    for part in parts:
        for name, v in (part or {}).items():
            m = summary.setdefault(name, dict(inputs=0, seeds=[], problems=0, seconds=0.0,
                                              cpu_seconds=0.0, examples=[]))
            m["inputs"] += v["inputs"]
            m["seeds"].append(v["seed"])
            m["problems"] += v["problems"]
            m["seconds"] = max(m["seconds"], v["seconds"])
            m["cpu_seconds"] += v.get("cpu_seconds") or 0.0
            m["examples"] += v["examples"]
    for name, m in summary.items():
        m["cpu_seconds"] = round(m["cpu_seconds"], 1)
        print(f"{name:9s} {m['inputs']} inputs ({a.jobs} shards, seeds {m['seeds']}) in "
              f"{m['seconds']:.0f} s, {m['cpu_seconds']:.0f} CPU-s: {m['problems']} problems",
              flush=True)
        for ex in m["examples"][:10]:
            print("   ", ex[0][:300], "<-", ex[1][:300])
    if failed:
        print(f"shard(s) {failed} wrote no summary (exit status "
              f"{[codes[i - 1] for i in failed]})", flush=True)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(summary, fh, indent=1)
    return 0 if not failed and all(v["problems"] == 0 for v in summary.values()) else 1
