"""``viscoimpact fit --plot DIR`` and ``--report DIR`` (issue 16, item 4): the files
are written, complete, and the page loads in headless Chromium with every image
(the check of tests/report/test_report_browser.py); a failing command leaves no
page."""

from __future__ import annotations

import html
import json
import sys
from pathlib import Path

import pytest

from viscoimpact import cli

pytest.importorskip("matplotlib")

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "report"))
from test_fit_auto import H0, M, run, write_trace  # noqa: E402
from test_report_browser import _chromium, _console_errors, _dump_dom  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """One run with --plot, --report and --json on two traces of a standard solid
    (50 and 25 mm drops): the outputs and the JSON printed."""
    d = tmp_path_factory.mktemp("fit_outputs")
    files = [d / "h50.csv", d / "h25.csv"]
    write_trace(files[0], "standard-solid", seed=0, h0=0.05)
    write_trace(files[1], "standard-solid", seed=1, h0=0.025)
    argv = ["fit", *files, "--m", M, "--h0", 0.05, 0.025, "--model",
            "standard-solid,kelvin-voigt", "--plot", d / "plots", "--report", d / "report",
            "--json"]
    rc = cli.main([str(a) for a in argv])
    return d, rc


def test_plot_writes_a_figure_per_file_and_the_ranking(made, capsys):
    d, rc = made
    assert rc == 0
    names = sorted(p.name for p in (d / "plots").iterdir())
    assert names == ["fit_h25_csv.png", "fit_h50_csv.png", "ranking.png"]
    for n in names:
        data = (d / "plots" / n).read_bytes()
        assert data[:8] == PNG and len(data) > 10_000
    assert not [p for p in (d / "plots").iterdir() if p.name.endswith(".part")]


def test_report_has_the_ranking_intervals_flags_and_figures(made):
    d, rc = made
    rep = d / "report"
    assert sorted(p.name for p in rep.iterdir()) == ["figures", "index.html", "results.json"]
    assert sorted(p.name for p in (rep / "figures").iterdir()) == [
        "fit_h25_csv.png", "fit_h50_csv.png", "ranking.png"]
    res = json.loads((rep / "results.json").read_text())
    assert res["best"] == "standard-solid" and res["ranking"][0]["model"] == "standard-solid"
    page = html.unescape((rep / "index.html").read_text())
    assert "<h2>Model ranking</h2>" in page and "Akaike weight" in page
    assert "Named: standard-solid" in page
    for k, (lo, hi) in res["intervals"].items():
        assert f"<td>{k}</td>" in page
        assert f"{lo:.6g}" in page and f"{hi:.6g}" in page
    assert "95 % intervals by" in page and res["interval_method"] in page
    # two traces: the linearity verdict of the standard solid across the heights
    assert res["linearity"] is not None and res["linearity_verdict"] in page
    assert res["linearity_verdict"].startswith("consistent")
    for n in ("fit_h25_csv.png", "fit_h50_csv.png", "ranking.png"):
        assert f"figures/{n}" in page


def test_report_loads_in_chromium_with_every_image(made, tmp_path):
    chromium = _chromium()
    d, _ = made
    url = (d / "report" / "index.html").resolve().as_uri()
    attrs, stderr = _dump_dom(chromium, tmp_path, url, "fit")
    assert attrs.get("data-loaded") == "true", attrs
    assert int(attrs["data-images"]) == 3, attrs
    assert json.loads(attrs["data-broken-images"]) == [], attrs
    assert json.loads(attrs["data-errors"]) == [], attrs
    assert attrs.get("data-report-ok") == "true", attrs
    assert _console_errors(stderr) == []


def test_a_failing_fit_writes_no_report(tmp_path, capsys):
    bad = tmp_path / "flat.csv"
    bad.write_text("t,F\n" + "".join(f"{i * 2e-5!r},0.0\n" for i in range(200)))
    rc, out, err = run(capsys, ["fit", bad, "--m", M, "--h0", H0, "--model",
                                "kelvin-voigt,maxwell", "--plot", tmp_path / "p", "--report",
                                tmp_path / "r"])
    assert rc == 2 and err.count("\n") == 1
    assert not (tmp_path / "r" / "index.html").exists()
    assert not (tmp_path / "p").exists() or not any((tmp_path / "p").iterdir())


def test_output_folders_are_checked_before_any_fit(tmp_path, capsys):
    f = tmp_path / "t.csv"
    write_trace(f, "standard-solid", seed=0)
    (tmp_path / "afile").write_text("x")
    rc, out, err = run(capsys, ["fit", f, "--m", M, "--h0", H0, "--plot", tmp_path / "afile"])
    assert rc == 2 and "--plot" in err and "is not a folder" in err
    rc, out, err = run(capsys, ["fit", f, "--m", M, "--h0", H0, "--report",
                                tmp_path / "no" / "such" / "dir"])
    assert rc == 2 and "--report" in err and "does not exist" in err


def test_report_states_the_propagated_v0_uncertainty():
    from viscoimpact.report.fit_report import _v0_html
    src = [{"file": "a.lvm", "v0": 1.0, "v0_sd": 0.01, "route": "free_fall"}]
    html = _v0_html({"v0": src, "v0_propagated": {"sd": {"trace 0": 0.01},
                                                  "share": {"k0": 0.8, "rho": 0.05}}})
    assert "propagated into the intervals" in html and "k0 80 %" in html and "rho 5 %" in html
    assert "propagated" not in _v0_html({"v0": src, "v0_propagated": None})
