"""Property-based tests of every loader: broken input is exit 2 with one line, never a traceback.

Each test starts from a valid file (a design, a dataset, a FITS.json, a table
and its metadata, a study), breaks it in ways drawn by hypothesis (a cell or
a JSON leaf replaced by a hostile value, a key deleted, the file cut short,
a line dropped or repeated) and runs the command that reads it. The command
must either succeed with valid output (exit 0) or fail with exit 2, a single
line on stderr and nothing written. Any other exception fails the test.
The runs are derandomised, so CI sees the same cases every time.
"""

from __future__ import annotations

import csv
import json
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from surrogate.cli import main
from surrogate.errors import InputError

SETTINGS = settings(max_examples=50, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow,
                                           HealthCheck.function_scoped_fixture])
# capsys is read (and so emptied) after every command: safe to share between examples

#: Cell values a careless or hostile user puts into a CSV.
HOSTILE_CELLS = st.one_of(
    st.sampled_from(["", "nan", "NaN", "inf", "-inf", "1e300", "-1e300", "-4", "0", "-0",
                     "1e-300", "abc", '"', "'", "True", "None", "*/", "\\", ";", "1,2",
                     "0x10", "1_000", " 3 ", "\t", "ok", "failed", "hold"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10**20, 10**20).map(str),
    st.text(max_size=6),
)

#: JSON values put in place of a leaf of a JSON document.
HOSTILE_JSON = st.one_of(
    st.none(), st.booleans(), st.integers(-10**20, 10**20),
    st.floats(allow_nan=False, allow_infinity=False),
    st.sampled_from([1e300, -1e300, -5.0, 0.0, 50.0, "NaN", "*/ #error x /*", "", "unknown"]),
    st.text(max_size=8), st.lists(st.integers(-3, 3), max_size=3), st.just({}),
)


def _run(argv, capsys):
    rc = main([str(a) for a in argv])
    cap = capsys.readouterr()
    assert rc in (0, 2), (rc, cap.err)
    if rc == 2:
        err = cap.err
        assert err.startswith("surrogate: error: ") and err.count("\n") == 1, err
        assert "Traceback" not in err
    return rc


def _files(d: Path) -> dict[str, bytes]:
    return {str(p.relative_to(d)): p.read_bytes() if p.is_file() else b"<dir>"
            for p in sorted(d.rglob("*"))}


# ------------------------------------------------------------- mutations --

#: Columns that matter most to the loaders: hit them more often than the others.
KEY_COLUMNS = ("ho_m", "vc_m_s", "cav_ns_mm", "tau_nm", "status", "delta_ec_j",
               "pitch_rate_t2_rad_s", "cdwo_s", "dxw_max_m", "dxw_limit_m")
#: Numbers that are absurd for any of them.
ABSURD = st.sampled_from(["1e300", "-1e300", "-4", "1e308", "-0.5", "1e9", "0"])


@st.composite
def csv_mutation(draw, text: str):
    """A CSV text broken in one or two places."""
    lines = text.splitlines()
    header = lines[0].split(",") if lines else []
    key = [j for j, c in enumerate(header) if c in KEY_COLUMNS]
    for _ in range(draw(st.integers(1, 2))):
        kind = draw(st.sampled_from(["cell", "cell", "cell", "cut", "drop", "repeat",
                                     "bytes"]))
        if kind == "cell" and len(lines) > 1:
            i = draw(st.integers(1, len(lines) - 1))
            cells = lines[i].split(",")
            if key and draw(st.booleans()):
                j = draw(st.sampled_from([k for k in key if k < len(cells)] or [0]))
                value = draw(st.one_of(ABSURD, HOSTILE_CELLS))
            else:
                j = draw(st.integers(0, len(cells) - 1))
                value = draw(HOSTILE_CELLS)
            cells[j] = value.replace("\n", " ").replace("\r", " ")
            lines[i] = ",".join(cells)
        elif kind == "cut":
            joined = "\n".join(lines)
            lines = joined[: draw(st.integers(0, len(joined)))].split("\n")
        elif kind == "drop" and lines:
            del lines[draw(st.integers(0, len(lines) - 1))]
        elif kind == "repeat" and lines:
            i = draw(st.integers(0, len(lines) - 1))
            lines.insert(i, lines[i])
        elif kind == "bytes" and lines:
            i = draw(st.integers(0, len(lines) - 1))
            lines[i] += draw(st.text(max_size=5)).replace("\n", "")
    return "\n".join(lines) + draw(st.sampled_from(["\n", ""]))


def _leaves(doc, path=()):
    if isinstance(doc, dict):
        if not doc:
            yield path
        for k, v in doc.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(doc, list):
        if not doc:
            yield path
        for i, v in enumerate(doc):
            yield from _leaves(v, (*path, i))
    else:
        yield path


#: Keys of a FITS.json entry or a table's metadata that matter most.
KEY_LEAVES = ("coefficients", "exponents", "names", "ho_m", "variables", "fallback",
              "method", "tau_source", "fits_sha256", "config", "dxw_limit_m", "design_box",
              "ho_levels_m", "metric")


@st.composite
def json_mutation(draw, doc):
    """A copy of ``doc`` with one or two leaves replaced or deleted."""
    doc = json.loads(json.dumps(doc))
    for _ in range(draw(st.integers(1, 2))):
        paths = list(_leaves(doc))
        key = [p for p in paths if any(k in p for k in KEY_LEAVES)]
        if key and draw(st.integers(0, 3)):
            paths = key
        path = draw(st.sampled_from(paths))
        if not path:
            return draw(HOSTILE_JSON)
        parent = doc
        for k in path[:-1]:
            parent = parent[k]
        if draw(st.booleans()) and isinstance(parent, dict):
            del parent[path[-1]]
        else:
            parent[path[-1]] = draw(HOSTILE_JSON)
    return doc


# ---------------------------------------------------------------- inputs --

@pytest.fixture(scope="module")
def dataset_text():
    from surrogate.surfaces.synthetic import synthetic_dataset

    return synthetic_dataset(seed=0, n_failed=2).to_csv(index=False)


@pytest.fixture(scope="module")
def fits_doc(dataset_text, tmp_path_factory):
    from surrogate.surfaces import FitSet

    d = tmp_path_factory.mktemp("fits")
    (d / "data.csv").write_text(dataset_text)
    df = pd.read_csv(d / "data.csv")
    FitSet.fit_dataset(df, seed=0, select=False).to_json(d / "FITS.json")
    return json.loads((d / "FITS.json").read_text())


@pytest.fixture(scope="module")
def table_files(tmp_path_factory):
    from surrogate.optimise import OptimiseConfig, demo_fits, optimise_table
    from surrogate.optimise.config import GridConfig

    d = tmp_path_factory.mktemp("table")
    cfg = OptimiseConfig(grid=GridConfig(vc_m_s=(3.0, 9.0, 15.0), ho_pct_wr=(25.0, 100.0)))
    optimise_table(demo_fits(), cfg).to_csv(d / "table.csv")
    return (d / "table.csv").read_text(), json.loads((d / "table.meta.json").read_text())


# ----------------------------------------------------------------- tests --

@SETTINGS
@given(data=st.data())
def test_fit_reads_any_dataset_safely(dataset_text, capsys, data):
    text = data.draw(csv_mutation(dataset_text))
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        (d / "data.csv").write_text(text)
        before = _files(d)
        rc = _run(["fit", d / "data.csv", "--out", d / "F.json", "--no-select"], capsys)
        if rc == 0:
            from surrogate.surfaces import FitSet

            fs = FitSet.from_json(d / "F.json")
            assert fs.ho_levels_m.size >= 1 and np.all(fs.ho_levels_m > 0)
            # what was fitted is sane data: every prediction inside the data is moderate
            for m in fs.metrics:
                for h in fs.ho_levels_m:
                    X = np.array([[9.0, 1.6, 0.2][: len(fs.variables(m))]])
                    assert np.all(np.abs(fs.predict(m, h, X)) < 1e7), (m, h)
            n_rows = fs.info["source"]["n_rows"]
            assert n_rows == len(pd.read_csv(d / "data.csv")), "a row was lost"
            with (d / "data.csv").open(newline="") as fh:  # no row was cut short
                rows = [r for r in csv.reader(fh) if r]
            assert all(len(r) == len(rows[0]) for r in rows)
        else:
            assert _files(d) == before


@SETTINGS
@given(data=st.data())
def test_validate_reads_any_fits_safely(dataset_text, fits_doc, capsys, data):
    doc = data.draw(json_mutation(fits_doc))
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        (d / "data.csv").write_text(dataset_text)
        (d / "F.json").write_text(json.dumps(doc))
        before = _files(d)
        rc = _run(["validate", d / "F.json", d / "data.csv", "--out", d / "v.csv"], capsys)
        if rc == 0:
            out = pd.read_csv(d / "v.csv")
            assert len(out) and "rmse" in out.columns
            scored = out[out["n"] > 0]  # no blank cell where there were points
            assert np.all(np.isfinite(scored["rmse"].to_numpy(float)))
        else:
            assert _files(d) == before


@SETTINGS
@given(data=st.data())
def test_library_reads_any_fits_safely(fits_doc, data):
    from surrogate.optimise import load_fits
    from surrogate.optimise.fits import check_fits

    doc = data.draw(json_mutation(fits_doc))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "F.json"
        path.write_text(json.dumps(doc))
        try:
            fits = load_fits(path)
            check_fits(fits)
        except InputError as exc:
            assert "\n" not in str(exc)
            return
        box = dict(fits.design_box)
        for m in fits.metrics:  # what loaded predicts finite numbers inside its design box
            names = fits.variables(m)
            if not all(n in box for n in names):
                continue
            X = np.array([[0.5 * (box[n][0] + box[n][1]) for n in names]])
            for h in fits.ho_levels_m:
                assert np.all(np.isfinite(fits.predict(m, float(h), X)))


@SETTINGS
@given(data=st.data())
def test_export_reads_any_table_safely(table_files, capsys, data):
    text, meta = table_files
    if data.draw(st.booleans()):
        text = data.draw(csv_mutation(text))
    else:
        meta = data.draw(json_mutation(meta))
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        (d / "table.csv").write_text(text)
        (d / "table.meta.json").write_text(json.dumps(meta))
        before = _files(d)
        rc = _run(["export", d / "table.csv", "--out", d / "out", "--format", "csv,json,c,dcm"],
                  capsys)
        if rc == 0:
            doc = json.loads((d / "out" / "crossing_table.json").read_text(),
                             parse_constant=lambda c: pytest.fail(f"{c} in the JSON"))
            cav = np.array(doc["arrays"]["cav_ns_mm"], float)
            assert np.all(np.isfinite(cav)) and np.all(cav >= 0)
            header = (d / "out" / "crossing_table.h").read_text()
            comment = header[: header.index("*/")]
            assert "#" not in comment and "/*" not in comment[2:]
            assert "nan" not in (d / "out" / "crossing_table.dcm").read_text().lower()
        else:
            assert _files(d) == before


TOML_VALUE = st.one_of(
    st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=True),
    st.text(max_size=8), st.lists(st.floats(-1, 20, allow_nan=False), max_size=4),
    st.lists(st.integers(-2, 20), max_size=4), st.just([]),
)
DESIGN_BASE = {"design": {"method": "factorial", "name": "p"},
               "factors": {"ho_wr": [0.25, 0.5], "vc_m_s": [3, 6], "cav_ns_mm": [0.4]}}


@st.composite
def toml_mutation(draw, base, keys):
    doc = json.loads(json.dumps(base))
    for _ in range(draw(st.integers(1, 3))):
        table = draw(st.sampled_from(sorted(keys)))
        key = draw(st.sampled_from(keys[table]))
        if draw(st.integers(0, 4)) == 0:
            doc.get(table, {}).pop(key, None)
        else:
            doc.setdefault(table, {})[key] = draw(TOML_VALUE)
    return doc


DESIGN_KEYS = {"design": ["method", "name", "n", "seed", "points", "simulator_config", "bogus"],
               "factors": ["ho_wr", "ho_m", "vc_m_s", "cav_ns_mm", "tau_nm", "h0"]}


@SETTINGS
@given(data=st.data())
def test_doe_dry_run_reads_any_design_safely(capsys, data):
    doc = data.draw(toml_mutation(DESIGN_BASE, DESIGN_KEYS))
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        (d / "d.toml").write_text(tomli_w.dumps(doc))
        (d / "p.csv").write_text(data.draw(csv_mutation(
            "ho_m,vc_m_s,cav_ns_mm,tau_nm\n0.02,3,0.4,\n0.03,6,6.4,0.5\n")))
        before = _files(d)
        _run(["doe", d / "d.toml", "--out", d / "o" / "c.csv", "--dry-run"], capsys)
        assert _files(d) == before  # a dry run writes nothing, ever
        _run(["doe", d / "p.csv", "--out", d / "o" / "c.csv", "--dry-run"], capsys)
        assert _files(d) == before


STUDY_BASE = {"study": {"name": "s", "run_dir": "out"}, "doe": {"design": "d.toml"},
              "fit": {"cv_folds": 5}, "export": {"formats": ["c"], "prefix": "crossing"},
              "verify": {"points": 2}, "report": {"trial_cav_ns_mm": [0.4]}}
STUDY_KEYS = {"study": ["name", "run_dir", "description", "bogus"],
              "doe": ["design", "heldout"], "fit": ["cv_folds", "seed", "nonnegative"],
              "export": ["formats", "prefix"], "verify": ["points", "seed"],
              "report": ["trial_ho_wr", "trial_vc_m_s", "trial_cav_ns_mm"],
              "optimise": ["allow_extrapolation"], "simulator": ["bogus"]}


@SETTINGS
@given(data=st.data())
def test_studies_load_completely_or_fail_in_one_line(data):
    from surrogate.pipeline import load_study

    doc = data.draw(toml_mutation(STUDY_BASE, STUDY_KEYS))
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        (d / "d.toml").write_text(tomli_w.dumps(DESIGN_BASE))
        (d / "s.toml").write_text(tomli_w.dumps(doc))
        try:
            study = load_study(d / "s.toml")
        except InputError as exc:
            assert "\n" not in str(exc)
            return
        assert study.study.run_dir.strip() and study.export.formats
        assert study.report.trial_cav_ns_mm


# ------------------------------------------- tables the exports cannot trust --

#: Gaps between neighbouring breakpoints: normal and huge.
GAPS = st.sampled_from([1.0, 3.0, 0.5, 1e9, 3e9, 1e30, 1e39, 1e300])
#: A near-equal neighbour, at every resolution the exports store: a float64 step, k float32
#: steps, a fraction or a few steps of the axis's Q format.
NEAR = st.one_of(st.just(("f64", 1)), st.tuples(st.just("f32"), st.integers(1, 3)),
                 st.tuples(st.just("q"), st.sampled_from([0.5, 0.7, 1.0, 1.5, 2.0, 2.5, 3.0])))
#: Cell values: inside the default limits, tiny, huge, beyond single precision.
VALUES = st.sampled_from([0.0, 0.4, 1.2, 6.4, 1e-300, 1e-40, 1e30, 1e39, 1e300])
#: Numbers put into a table's metadata (limits, fallbacks).
META_NUMBERS = st.sampled_from([0.0, 0.4, 1.2, 6.4, 1e39, 1e300, float("nan"), float("inf"),
                                float("-inf"), -1.0])


def _near(x: float, near, axis: np.ndarray) -> float:
    """A breakpoint just above ``x``: ``near = (kind, k)``."""
    from surrogate.export.cint import _frac_bits

    kind, k = near
    if kind == "f64":
        return float(np.nextafter(x, np.inf))
    if kind == "f32":
        with np.errstate(over="ignore"):
            y = np.float32(x)
        for _ in range(k):
            y = np.nextafter(y, np.float32(np.inf))
        return float(y)
    return x + k * 2.0 ** -_frac_bits(axis)


@st.composite
def hostile_axis(draw, start: float) -> np.ndarray:
    """Increasing positive breakpoints, perhaps huge, perhaps with a near-equal pair."""
    bp = [draw(st.sampled_from([start, 1.0, 1e-300, 15.0]))]
    for _ in range(draw(st.integers(1, 3))):
        bp.append(bp[-1] + max(draw(GAPS), 1e-3 * bp[-1]))  # a gap that shows at any size
    bp = np.array(bp)
    if draw(st.integers(0, 2)):  # a near pair after a breakpoint that is not the last
        i = draw(st.integers(0, bp.size - 2))
        y = _near(float(bp[i]), draw(NEAR), bp)
        if bp[i] < y < bp[i + 1]:
            bp = np.insert(bp, i + 1, y)
    return bp


@st.composite
def hostile_table(draw):
    """A table with near-equal breakpoints, huge values or non-finite metadata."""
    import pandas as pd

    from surrogate.crossing_table import CrossingTable

    vc, ho = draw(hostile_axis(3.0)), draw(hostile_axis(0.02))
    n = vc.size * ho.size
    cav = [draw(VALUES) for _ in range(n)] if draw(st.booleans()) else np.linspace(0.4, 6.4, n)
    tau = [draw(VALUES) for _ in range(n)] if draw(st.booleans()) else np.linspace(0.0, 1.2, n)
    V, H = (a.ravel() for a in np.meshgrid(vc, ho, indexing="ij"))
    frame = pd.DataFrame({"vc_m_s": V, "ho_m": H, "cav_ns_mm": cav, "tau_nm": tau,
                          "feasible": True,
                          "torque_policy": [draw(st.sampled_from(["constant", "hold-speed"]))
                                            for _ in range(n)]})
    meta = {"config": {"damper": {"cav_min_ns_mm": 0.0,
                                  "cav_max_ns_mm": max(1.0, float(np.max(cav)))},
                       "torque": {"motor_limit_nm": max(1.0, float(np.max(tau)))}},
            "fallback": {"cav_ns_mm": 0.4, "tau_nm": 0.0}}
    for _ in range(draw(st.sampled_from([0, 0, 0, 1, 2]))):
        where = draw(st.sampled_from([("config", "damper", "cav_max_ns_mm"),
                                      ("config", "damper", "cav_min_ns_mm"),
                                      ("config", "torque", "motor_limit_nm"),
                                      ("config", "torque", "tau_max_nm"),
                                      ("fallback", "cav_ns_mm"), ("fallback", "tau_nm"),
                                      ("limits", "cav_ns_mm"), ("limits", "tau_nm")]))
        parent = meta
        for k in where[:-1]:
            parent = parent.setdefault(k, {})
        value = draw(META_NUMBERS)
        parent[where[-1]] = [0.0, value] if where[0] == "limits" else value
    return CrossingTable(frame, vc, ho, meta)


def _check_export(fmt: str, table, d: Path) -> None:
    """The files of ``fmt`` in ``d`` are what their format promises for ``table``."""
    import re

    from scipy.io import loadmat

    from surrogate.export import int_layout, lookup_int, lookup_policy

    texts = {p.name: p.read_text() for p in d.iterdir() if p.suffix not in (".mat", ".fmu")}
    for name, text in texts.items():
        if name.endswith(".c"):  # every array initialiser holds finite literals only
            for block in re.findall(r"= \{(.*?)\};", text, flags=re.S):
                block = block.replace("INT32_C", "")
                assert re.fullmatch(r"[\s\d.eE+\-fu,{}()]*", block), (name, block[:80])
        if name.endswith(".h"):
            for value in re.findall(r"#define \w+ (\S+)", text):
                if value[0].isdigit() or value[0] == "-":
                    assert np.isfinite(float(value.rstrip("fu"))), (name, value)
        if name.endswith((".dcm", ".a2l", ".csv")):
            assert not re.search(r"\b(nan|inf|infinity)\b", text.lower()), name
        if name.endswith(".json"):
            json.loads(text, parse_constant=lambda c, n=name: pytest.fail(f"{c} in {n}"))
    if fmt == "mat":
        for key, value in loadmat(next(d.glob("*.mat"))).items():
            if isinstance(value, np.ndarray) and value.dtype.kind == "f":
                assert np.all(np.isfinite(value)), key
    if fmt in ("c", "mat"):  # every breakpoint lies in its own policy cell, in single
        codes = np.arange(table.vc_m_s.size * table.ho_m.size).reshape(-1, table.ho_m.size)
        V, H = np.meshgrid(table.vc_m_s, table.ho_m, indexing="ij")
        assert np.array_equal(lookup_policy(codes, table.vc_m_s, table.ho_m, V, H, -1), codes)
    if fmt == "cint":  # Q-format axes fit int32, interleave with the midpoints, bound finite
        L = int_layout(table)
        for bp, mid in ((L.vc_bp_q, L.vc_mid_q), (L.ho_bp_q, L.ho_mid_q)):
            inter = np.empty(bp.size + mid.size, dtype=np.int64)
            inter[0::2], inter[1::2] = bp, mid
            assert np.all(np.diff(inter) > 0) and np.all(np.abs(bp) < 2**30)
        assert 0 <= L.cav_bound_ns_mm < np.inf and 0 <= L.tau_bound_nm < np.inf
        V, H = np.meshgrid(L.vc_bp_q, L.ho_bp_q, indexing="ij")
        assert np.array_equal(lookup_int(L.cav.q, L.vc_bp_q, L.ho_bp_q, V, H), L.cav.q)


@SETTINGS
@given(table=hostile_table())
def test_every_export_writes_a_correct_file_or_refuses_in_one_line(table):
    from surrogate.export import FORMATS, export_table

    with tempfile.TemporaryDirectory() as tmp:
        for fmt in FORMATS:
            d = Path(tmp) / fmt
            try:
                export_table(table, d, [fmt])
            except InputError as exc:
                assert "\n" not in str(exc), str(exc)
                assert not d.exists()
                continue
            _check_export(fmt, table, d)


@SETTINGS
@given(table=hostile_table())
def test_export_command_reads_any_hostile_table_safely(table, capsys):
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        table.to_csv(d / "t.csv")  # non-finite metadata is written as NaN / Infinity
        before = _files(d)
        for fmt in ("c", "cint", "a2l"):
            if _run(["export", d / "t.csv", "--out", d / fmt, "--format", fmt], capsys) == 2:
                assert _files(d) == before
            else:
                before = _files(d)
