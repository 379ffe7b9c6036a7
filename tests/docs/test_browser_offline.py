"""report.html and three docs pages in headless Chromium with the network cut off.

Each page must load with no failed request and no request off this machine, no
console error or uncaught exception, every image decoded with a non-zero size
and, where the page has maths, every formula typeset (no raw ``\\(``).
Screenshots go to the test's output folder. Chromium is required, not
optional: CI installs Debian's package (``.ci/run``).

The golden study's report is also read as a reader would: its verdict is the
first section and names the gate's result, every chosen point its Pareto
figure draws is the cell of ``table.csv``, and no raw key or Python repr shows
anywhere in its text, folded parts included.
"""

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from chromium import Browser, chromium_binary

IMAGES = ("Array.from(document.images).map(i => ({src: i.currentSrc.slice(0, 70), "
          "ok: i.complete && i.naturalWidth > 0 && i.naturalHeight > 0}))")
RAW_MATHS = "document.body.innerText.includes('\\\\(') || document.body.innerText.includes('\\\\[')"
TYPESET = "document.querySelectorAll('mjx-container').length"


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    binary = chromium_binary()
    if binary is None:
        pytest.fail("Chromium is not installed: the offline browser test needs it; install "
                    "Debian's package (apt-get install chromium) or set CHROMIUM to its path")
    b = Browser(binary, tmp_path_factory.mktemp("chromium"))
    yield b
    b.close()


def _check_page(browser, path, shot, *, maths: bool):
    browser.open(path)
    browser.screenshot(shot)
    assert browser.failures() == [], path.name
    remote = [u for u in browser.requests() if not u.startswith(("file:", "data:"))]
    assert remote == [], f"{path.name} asked for {remote}"
    images = browser.evaluate(IMAGES)
    assert images, f"{path.name} shows no image"
    assert [i["src"] for i in images if not i["ok"]] == [], path.name
    assert browser.evaluate(RAW_MATHS) is False, f"{path.name} shows raw maths"
    if maths:
        assert browser.evaluate(TYPESET) > 0, f"{path.name}: no formula typeset"
    return images


@pytest.mark.parametrize("page, maths", [("physics", True), ("surfaces", True),
                                         ("optimise", False)])
def test_docs_page_renders_offline(browser, built_docs, tmp_path, page, maths):
    images = _check_page(browser, built_docs / f"{page}.html", tmp_path / f"{page}.png",
                         maths=maths)
    assert all(i["src"].startswith("file:") for i in images)
    assert (tmp_path / f"{page}.png").stat().st_size > 10_000


def test_report_renders_offline_as_one_file(browser, quick_report, tmp_path):
    # one file that can be mailed: copied alone to an empty folder, it still shows everything
    alone = tmp_path / "mailed" / "report.html"
    alone.parent.mkdir()
    alone.write_bytes(quick_report.read_bytes())
    images = _check_page(browser, alone, tmp_path / "report.png", maths=False)
    assert len(images) >= 8
    assert all(i["src"].startswith("data:image/png;base64,") for i in images)
    widths = browser.evaluate("Array.from(document.images).map(i => i.naturalWidth)")
    assert min(widths) > 300


# -- the golden study's report: verdict first, choices as in the table, no raw key ---------
REPO = Path(__file__).resolve().parents[2]
REPRS = (r"\{'", r"'\}", r"\[\{", r"\}\]", r" · ", r"\bNone\b", r"\bnan\b", r"\bNaN\b",
         r"\bTrue\b", r"\bFalse\b", r"array\(", r"np\.float")
FIRST = ("(() => {const s = document.querySelector('section'); return {id: s.id, "
         "h2: document.querySelector('h2').innerText, head: s.querySelector('h2').innerText, "
         "gate: s.querySelector('p.gate').innerText, "
         "checks: s.querySelector('table.gate').innerText}})()")
CHOICES = ("Array.from(document.querySelectorAll('tr.choice')).map(r => ({vc: +r.dataset.vcMS, "
           "ho: +r.dataset.hoM, cav: +r.dataset.cavNsMm, feasible: r.dataset.feasible, "
           "text: r.innerText}))")
TEXT = ("(() => {document.querySelectorAll('details').forEach(d => d.open = true); "
        "return document.body.innerText})()")


@pytest.fixture(scope="module")
def golden_run(tmp_path_factory):
    """The run directory of ``tests/pipeline/golden/study.toml``, run in a scratch copy."""
    root = tmp_path_factory.mktemp("golden_report")
    shutil.copytree(REPO / "studies", root / "studies")
    shutil.copy(REPO / "tests" / "pipeline" / "golden" / "study.toml",
                root / "studies" / "golden.toml")
    proc = subprocess.run([sys.executable, "-m", "surrogate", "run", "studies/golden.toml",
                           "--quiet"], cwd=root, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return root / "runs" / "golden"


def _raw_keys(run: Path) -> set[str]:
    """Every column and key the stages wrote that has an underscore in it."""
    keys = set()
    for f in ("optimise/table.csv", "verify/verify.csv", "doe/dataset.csv"):
        keys |= set(pd.read_csv(run / f, nrows=1).columns)

    def walk(o):
        if isinstance(o, dict):
            for k, v in o.items():
                keys.add(k)
                walk(v)
        elif isinstance(o, list):
            for v in o:
                walk(v)

    walk(json.loads((run / "verify" / "verify.summary.json").read_text()))
    walk(json.loads((run / "fit" / "fits.json").read_text()).get("info", {}))
    for e in json.loads((run / "fit" / "fits.json").read_text()).get("entries", []):
        keys.add(str(e.get("metric")))
    return {k for k in keys if "_" in k}


def _gate_word(summary: dict) -> str:
    from surrogate.verify.landing import NO_WORSE_LO_MIN, NO_WORSE_MIN

    if summary.get("landing") is not None:
        return "pass" if summary["landing"]["pass"] else "FAIL"
    nw = summary["no_worse"]
    return "pass" if nw["fraction"] >= NO_WORSE_MIN and nw["lo"] >= NO_WORSE_LO_MIN else "FAIL"


def test_report_leads_with_the_verdict_and_agrees_with_the_table(browser, golden_run, tmp_path):
    page = golden_run / "report.html"
    _check_page(browser, page, tmp_path / "golden.png", maths=False)
    summary = json.loads((golden_run / "verify" / "verify.summary.json").read_text())
    word = _gate_word(summary)
    # the verdict is the first section, its heading the page's first, and it names the gate
    first = browser.evaluate(FIRST)
    assert first["id"] == "verdict"
    assert first["h2"] == first["head"] == f"Verdict: {word}"
    assert first["gate"].startswith(f"Gate: {word}")
    nw = summary["no_worse"]
    assert f"{100 * nw['fraction']:.1f} % [{100 * nw['lo']:.1f}, {100 * nw['hi']:.1f}]" \
        in first["checks"]
    # the contents link every section, in order
    ids = browser.evaluate("Array.from(document.querySelectorAll('section')).map(s => s.id)")
    links = browser.evaluate("Array.from(document.querySelectorAll('nav#contents a'))"
                             ".map(a => a.getAttribute('href'))")
    assert links == [f"#{i}" for i in ids] and len(ids) >= 6
    # the coefficient tables are folded at the end
    folded = browser.evaluate("Array.from(document.querySelectorAll('section'))"
                              ".filter(s => s.querySelector('details')).map(s => s.id)")
    assert "coefficients" in folded and ids.index("coefficients") > ids.index("trends")
    # every chosen point the Pareto figure draws is its table cell
    frame = pd.read_csv(golden_run / "optimise" / "table.csv")
    choices = browser.evaluate(CHOICES)
    assert len(choices) >= 2
    for c in choices:
        row = frame[np.isclose(frame["vc_m_s"], c["vc"]) & np.isclose(frame["ho_m"], c["ho"])]
        assert len(row) == 1, c
        row = row.iloc[0]
        assert np.isclose(row["cav_ns_mm"], c["cav"]), c
        assert c["feasible"] == str(bool(row["feasible"])).lower(), c
        assert ("chosen" in c["text"]) is bool(row["feasible"]), c
        assert "no feasible" not in c["text"]
    # no raw key, no Python repr anywhere in the text, folded parts included
    text = browser.evaluate(TEXT)
    raw = sorted(k for k in _raw_keys(golden_run)
                 if re.search(rf"(?<![\w.]){re.escape(k)}(?!\w)", text))
    assert raw == []
    reprs = [p for p in REPRS if re.search(p, text)]
    assert reprs == []
