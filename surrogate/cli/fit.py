"""``surrogate fit DATA.csv --out FITS.json``: response surfaces per obstacle height."""

from __future__ import annotations

import argparse
import math

from surrogate.errors import InputError

NAME = "fit"
HELP = (
    "Fit the response surfaces of every metric at every obstacle height of a dataset "
    "(paper models, CV model selection) and write FITS.json."
)
ORDER = 30

def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the options of ``surrogate fit`` (defaults: :class:`FitOptions`)."""
    from surrogate.cli._args import declared, declared_default, declared_help
    from surrogate.stages.fit import FitOptions
    from surrogate.surfaces.dataset import DEFAULT_MODELS

    def option(name: str) -> dict:
        return {"default": declared_default(FitOptions, name),
                "help": declared_help(FitOptions, name)}

    parser.add_argument("data", help="dataset CSV, one row per trial")
    parser.add_argument("--out", required=True, metavar="FITS.json",
                        help="output file (portable JSON)")
    parser.add_argument("--seed", type=int, **option("seed"))
    parser.add_argument("--cv-folds", type=int, **option("cv_folds"))
    parser.add_argument(
        "--model", action="append", default=[], metavar="METRIC=MODEL",
        help="override a model, e.g. dxw_max_m=poly22 or cdwo_s=cv (best CV); defaults: "
             + ", ".join(f"{k}={v}" for k, v in DEFAULT_MODELS.items()),
    )
    parser.add_argument("--nonnegative", action="append", metavar="METRIC",
                        choices=declared(FitOptions, "nonnegative").metadata["choices"],
                        default=None, help=declared_help(FitOptions, "nonnegative")
                        + "; repeatable, one QP fit per surface")
    parser.add_argument("--robust", choices=declared(FitOptions, "robust").metadata["choices"],
                        **option("robust"))
    parser.add_argument("--normalize", action=argparse.BooleanOptionalAction,
                        **option("normalize"))
    parser.add_argument("--select", action=argparse.BooleanOptionalAction,
                        **option("select"))
    parser.add_argument("--gp", action=argparse.BooleanOptionalAction, **option("gp"))
    parser.add_argument("--decision", action=argparse.BooleanOptionalAction,
                        **option("decision"))
    parser.add_argument("--figures", metavar="DIR",
                        help="write surface, parity and residual figures (PNG) to DIR")
    parser.add_argument("--coefficients", action="store_true",
                        help="also print every coefficient with its 95%% bounds")


def _parse_models(items) -> dict:
    models = {}
    for item in items:
        metric, sep, model = item.partition("=")
        if not sep or not metric or not model:
            raise InputError(f"--model must be METRIC=MODEL (e.g. cdwo_s=poly22), got {item!r}")
        models[metric.strip()] = model.strip()
    return models


def _fmt(value, spec: str) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    return format(value, spec)


def format_table(df, columns) -> str:
    """Fixed-width text table; ``columns`` is a list of (column, header, format)."""
    cells = [[header for _, header, _ in columns]]
    for _, row in df.iterrows():
        cells.append([_fmt(row[col], spec) for col, _, spec in columns])
    widths = [max(len(r[k]) for r in cells) for k in range(len(columns))]
    lines = []
    for i, r in enumerate(cells):
        lines.append("  ".join(c.ljust(w) if k == 0 else c.rjust(w)
                               for k, (c, w) in enumerate(zip(r, widths, strict=True))))
        if i == 0:
            lines.append("  ".join("-" * w for w in widths))
    return "\n".join(lines)


def _mm(df):
    df = df.copy()
    df["ho_mm"] = 1000.0 * df["ho_m"]
    return df


def print_report(fs, out: str) -> None:
    """Print the fit, selection and between-heights tables."""
    src = fs.info.get("source", {})
    excluded = src.get("excluded", {})
    print(f"Fitted {src.get('n_ok', '?')} of {src.get('n_rows', '?')} trials at "
          f"{fs.ho_levels_m.size} heights; excluded {src.get('n_excluded', 0)}"
          + (" (" + ", ".join(f"{k} {v}" for k, v in excluded.items()) + ")" if excluded else ""))
    print()
    print(format_table(_mm(fs.table()), [
        ("metric", "metric", "s"), ("ho_mm", "hO mm", ".2f"), ("model", "model", "s"),
        ("n", "n", "d"), ("n_excluded", "excl", "d"), ("rsquare", "rsquare", ".5f"),
        ("adjrsquare", "adjrsquare", ".5f"), ("rmse", "rmse", ".4g"),
        ("cv_rmse", "cv_rmse", ".4g"), ("loo_rmse", "loo_rmse", ".4g"), ("q2", "Q2", ".4f"),
        ("dfe", "dfe", "d"), ("sse", "sse", ".4g"),
    ]))
    sel = fs.selection_table()
    if len(sel):
        print()
        print("Model selection (k-fold CV RMSE; candidates poly11..poly33, for the tau model "
              "poly111..poly331; paper: the paper's form, poly321 for the tau model):")
        print(format_table(_mm(sel), [
            ("metric", "metric", "s"), ("ho_mm", "hO mm", ".2f"), ("model", "fitted", "s"),
            ("best", "best", "s"), ("best_cv_rmse", "best cv_rmse", ".4g"),
            ("reference", "paper", "s"), ("reference_cv_rmse", "paper cv_rmse", ".4g"),
            ("reference_is_best", "paper best", ""),
        ]))
    loho = fs.between_heights_table()
    if len(loho):
        print()
        print("Between heights (linear in hO): leave-one-height-out RMSE:")
        print(format_table(_mm(loho), [
            ("metric", "metric", "s"), ("ho_mm", "hO mm", ".2f"), ("n", "n", "d"),
            ("rmse", "interp rmse", ".4g"), ("fit_rmse", "fit rmse", ".4g"),
        ]))
    oc = fs.outcome_table()
    if len(oc):
        print()
        print("Outcome classifiers (calibrated logistic; out-of-fold log-loss and Brier):")
        print(format_table(_mm(oc), [
            ("outcome", "outcome", "s"), ("policy", "policy", "s"), ("ho_mm", "hO mm", ".2f"),
            ("kind", "model", "s"), ("n", "n", "d"), ("n_positive", "pos", "d"),
            ("cv_log_loss", "log-loss", ".4g"), ("cv_brier", "Brier", ".4g"),
        ]))
    print()
    print(f"Wrote {out} (sha256 {fs.digest()})")


def run(args: argparse.Namespace) -> int:
    """Fit, write FITS.json (and figures), print the tables."""
    from surrogate.stages import FitOptions, fit_dataset

    options = FitOptions(seed=args.seed, cv_folds=args.cv_folds,
                         models=_parse_models(args.model), robust=args.robust,
                         normalize=args.normalize, select=args.select, gp=args.gp,
                         decision=args.decision,
                         **({"nonnegative": tuple(args.nonnegative)} if args.nonnegative
                            else {}))
    from surrogate.pipeline._activity import activity

    with activity("fit", enabled=False if args.quiet else None):
        fs = fit_dataset(args.data, options, out=args.out, figures=args.figures)
    if args.coefficients:
        print(format_table(_mm(fs.coefficient_table()), [
            ("metric", "metric", "s"), ("ho_mm", "hO mm", ".2f"), ("name", "name", "s"),
            ("coefficient", "value", ".6g"), ("ci95_low", "95% low", ".6g"),
            ("ci95_high", "95% high", ".6g"),
        ]))
        print()
    print_report(fs, args.out)
    if args.figures:
        from surrogate.surfaces.plots import figure_paths

        for path in figure_paths(fs, args.figures):
            print(f"Wrote {path}")
    return 0
