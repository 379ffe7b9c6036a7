"""The fit part of ``report.html``: surfaces per height, model selection, coefficients."""

from __future__ import annotations

import functools
import html
import json
from pathlib import Path

from surrogate.report._labels import human, human_value
from surrogate.report._markup import figure, file_figure, fmt, table


def coefficient_tables(fits_path: Path) -> str:
    """One table of coefficients with 95 % intervals per fit of ``fits.json``."""
    if not fits_path.is_file():
        return ""
    data = json.loads(fits_path.read_text())
    entries = data.get("entries", data.get("fits", []))
    out = []
    for e in entries:
        names = e.get("names", [])
        coefs = e.get("coefficients", [])
        lo, hi = e.get("ci95_low", [None] * len(coefs)), e.get("ci95_high", [None] * len(coefs))
        nan = float("nan")
        stats = ", ".join(f"{label} = {fmt(e.get(key, nan))}" for label, key in (
            ("R²", "rsquare"), ("adj. R²", "adjrsquare"), ("RMSE", "rmse"),
            ("CV RMSE", "cv_rmse"), ("LOO RMSE", "loo_rmse")))
        metric = html.escape(human(str(e.get("metric"))))
        head = (f"{metric} at hO = {1e3 * e.get('ho_m', nan):.2f} mm"
                f" — {html.escape(str(e.get('model')))}, n = {e.get('n')}, {stats}")
        rows = [[html.escape(str(n)), fmt(c, 6), fmt(a, 4), fmt(b, 4)]
                for n, c, a, b in zip(names, coefs, lo, hi, strict=False)]
        out.append(f"<h4>{head}</h4>" + table(["coefficient", "value", "95 % low",
                                               "95 % high"], rows))
    return "\n".join(out)


def selection_table(fits_path: Path) -> str:
    """The model-selection rows of ``fits.json`` as a table."""
    if not fits_path.is_file():
        return ""
    data = json.loads(fits_path.read_text())
    sel = data.get("selection") or data.get("model_selection")
    if not sel:
        return ""
    if isinstance(sel, dict):
        sel = sel.get("rows", [])
    if not sel:
        return ""
    header = list(sel[0].keys())

    def cell(k, v):
        if k == "metric":
            return html.escape(human(str(v)))
        if isinstance(v, bool) or v is None:
            return html.escape(human_value(v)) if v is not None else fmt(v)
        return fmt(v)

    return table([human(k) for k in header], [[cell(k, r.get(k)) for k in header]
                                              for r in sel], left=2)


def outcome_table(fits_path: Path) -> str:
    """The crossing and tip-over classifiers of ``fits.json`` with their scores."""
    if not fits_path.is_file():
        return ""
    rows = json.loads(fits_path.read_text()).get("outcomes") or []
    if not rows:
        return ""
    body = [[html.escape(human_value(r.get("outcome"))), html.escape(human_value(r.get("policy"))),
             fmt(1e3 * r.get("ho_m", float("nan"))), html.escape(str(r.get("kind"))),
             fmt(r.get("n")), fmt(r.get("n_positive")), fmt(r.get("cv_log_loss")),
             fmt(r.get("cv_brier"))] for r in rows]
    return ("<p>Calibrated logistic classifiers (Platt scaling); log-loss and Brier score "
            "out of fold (stratified k-fold). A constant model: one class (nearly) "
            "everywhere at that height.</p>"
            + table(["outcome", "policy", "hO (mm)", "model", "n", "positives",
                     "CV log-loss", "CV Brier"], body, left=4))


def between_heights_table(fits_path: Path) -> str:
    """The leave-one-height-out errors of ``fits.json``."""
    if not fits_path.is_file():
        return ""
    info = json.loads(fits_path.read_text()).get("info", {}).get("between_heights", {})
    rows = info.get("loho") or []
    if not rows:
        return ""
    body = [[html.escape(human(str(r.get("metric")))), fmt(1e3 * r.get("ho_m", float("nan"))),
             fmt(r.get("rmse")), fmt(r.get("fit_rmse")), fmt(r.get("n"))] for r in rows]
    return (f"<p>Scheme: {html.escape(str(info.get('scheme')))}. Each inner height is left out, "
            "predicted from its neighbours and compared with its trials.</p>"
            + table(["metric", "hO left out (mm)", "RMSE between heights",
                     "RMSE of its own fit", "n"], body, left=1))


@functools.lru_cache(maxsize=4)
def _loaded(path: str, mtime_ns: int, size: int):
    from surrogate.optimise import load_fits

    return load_fits(path)


def read_fits(path: Path):
    """The fits of ``path``, loaded once per report (a FITS.json with decision models
    refits them on load, seconds each); the report only reads them."""
    st = Path(path).stat()
    return _loaded(str(path), st.st_mtime_ns, st.st_size)


def surface_figures(ctx) -> str:
    """Per-height fits of every metric from ``fits.json`` and the dataset, parity, residuals."""

    from surrogate._plotting import png
    from surrogate.doe import read_dataset
    from surrogate.sim import SimConfig
    from surrogate.surfaces.plots import surfaces_by_height

    fits, data = ctx.path("fit", "fits.json"), ctx.path("doe", "dataset.csv")
    if not (fits.is_file() and data.is_file()):
        return ""
    fs = read_fits(fits)
    df = read_dataset(data)
    wr = SimConfig.from_dict(ctx.study.simulator).vehicle.wheel_radius_m
    parts = []
    for metric in fs.metrics:
        name = human(metric)
        fig = surfaces_by_height(fs, df, metric, wheel_radius_m=wr)
        parts.append(figure(
            png(fig), f"{name} against speed, one panel per obstacle height",
            f"{name}: the fit of each height against speed at three dampings (lines), its "
            "95 % prediction band for a new trial (shade) and the trials (dots; open: the "
            "vehicle did not cross).",
            "A curve stops where the nearest trial of its height did not cross, so nothing "
            "is drawn where the fit has no crossing to describe. Read how the dampings "
            "separate at each height and how wide the band is: a table cell under a wide "
            "band rests on a weak prediction."))
    figs = ctx.path("fit", "figures")
    parts.append(file_figure(
        figs / "parity.png", "predicted against observed for every metric",
        "Predicted against observed, every trial of the dataset (colour: height).",
        "Points on the dashed diagonal are fitted exactly; a height whose points fan out "
        "is fitted worse than the others."))
    parts.append(file_figure(
        figs / "residuals.png", "residual against predicted for every metric",
        "Residuals (observed − predicted) against the prediction.",
        "A trend or a funnel instead of a band around zero means the model form misses "
        "something at that height."))
    return "\n".join(parts)
