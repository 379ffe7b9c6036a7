"""``surrogate optimise``: optimal c_AV and τ tables from fitted surrogates, or one cell.

With one speed and one height (``--vc 12 --ho 0.8wr``) the command studies
that cell (:func:`surrogate.optimise.cell.cell_study`): it prints the
optimum, the binding constraints and the objective ranges, and writes the
cell's exact Pareto front as CSV and figure.
"""

from __future__ import annotations

import math

from surrogate.errors import InputError

NAME = "optimise"
HELP = ("Optimise c_AV and tau over vc x hO from fitted surrogates and write the table (CSV); "
        "with one --vc and one --ho, study that cell and write its Pareto front.")
ORDER = 40


def _floats(text: str, what: str, n: int | None = None) -> tuple[float, ...]:
    try:
        vals = tuple(float(x) for x in text.replace(";", ",").split(",") if x.strip())
    except ValueError:
        raise InputError(f"{what} must be comma-separated numbers, got {text!r}") from None
    if n is not None and len(vals) != n:
        raise InputError(f"{what} needs {n} comma-separated numbers, got {text!r}")
    return vals


def _range_or_list(text: str, what: str) -> tuple[float, ...]:
    """``START:STOP:STEP`` (inclusive) or a comma-separated list."""
    if ":" in text:
        parts = _floats(text.replace(":", ","), what, 3)
        start, stop, step = parts
        if step <= 0:
            raise InputError(f"{what} step must be positive, got {step:g}")
        n = int(round((stop - start) / step)) + 1
        if n < 2 or n > 100000:
            raise InputError(f"{what} {text!r} gives {n} breakpoints; use START:STOP:STEP "
                             "with STOP > START")
        return tuple(start + i * step for i in range(n))
    return _floats(text, what)


def _listed(values) -> str:
    """Breakpoints as ``START:STOP:STEP`` when evenly spaced, else comma-separated.

    Examples
    --------
    >>> _listed((3.0, 3.5, 4.0)), _listed((0.0, 1.0, 3.0)), _listed((0.0, 0.0, 0.0))
    ('3:4:0.5', '0,1,3', '0,0,0')
    """
    steps = {round(b - a, 9) for a, b in zip(values[:-1], values[1:], strict=True)}
    if len(values) > 2 and len(steps) == 1 and min(steps) > 0:
        return f"{values[0]:g}:{values[-1]:g}:{steps.pop():g}"
    return ",".join(f"{v:g}" for v in values)


def add_arguments(parser) -> None:
    from surrogate.optimise.config import METHODS, OptimiseConfig

    d = OptimiseConfig()
    parser.add_argument("fits", metavar="FITS.json", help="fits written by 'surrogate fit'")
    parser.add_argument("--out", metavar="TABLE.csv",
                        help="table to write (a TABLE.meta.json with provenance is written "
                        "next to it); for one cell, its Pareto front (default "
                        "front_vc<VC>_ho<HO>.csv, a .png beside it)")
    parser.add_argument("--config", metavar="TOML", help="optimiser config (TOML); options "
                        "below override it")
    parser.add_argument("--method", choices=METHODS,
                        help=f"how each cell's point is chosen (default {d.method.name})")
    parser.add_argument("--weights", metavar="W_EC,W_PITCH,W_CDWO",
                        help=f"objective weights >= 0 (default "
                        f"{','.join(f'{w:g}' for w in d.method.weights)})")
    parser.add_argument("--reference", metavar="Z_EC,Z_PITCH,Z_CDWO",
                        help="ASF reference point in normalised objectives (default "
                        f"{_listed(d.method.reference)})")
    parser.add_argument("--vc", metavar="START:STOP:STEP|LIST",
                        help=f"vc breakpoints in m/s (default {_listed(d.grid.vc_m_s)})")
    parser.add_argument("--ho-pct-wr", metavar="START:STOP:STEP|LIST",
                        help="hO breakpoints in %% of the wheel radius (default "
                        f"{_listed(d.grid.ho_pct_wr)})")
    parser.add_argument("--ho-m", metavar="LIST", help="hO breakpoints in m")
    parser.add_argument("--ho", metavar="H[wr]|LIST",
                        help="hO breakpoints in m, or as a fraction of the wheel radius with "
                        "the suffix wr (0.8wr, of the wheel radius "
                        f"{d.grid.wheel_radius_m:g} m); one value with one --vc studies that "
                        "cell")
    parser.add_argument("--cav-range", metavar="MIN,MAX",
                        help=f"damper range in Ns/mm (default {d.damper.cav_min_ns_mm:g},"
                        f"{d.damper.cav_max_ns_mm:g})")
    parser.add_argument("--margin", choices=("none", "prediction"),
                        help="travel constraint on the prediction or its upper bound "
                        f"(default {d.constraint.margin})")
    parser.add_argument("--p-cross-min", type=float, metavar="P",
                        help="with outcome classifiers in the fits: least probability of "
                        f"crossing (default {d.constraint.p_cross_min:g})")
    parser.add_argument("--p-tip-max", type=float, metavar="P",
                        help="with outcome classifiers in the fits: largest probability of "
                        f"tipping over (default {d.constraint.p_tip_max:g})")
    parser.add_argument("--level", type=float,
                        help="level of the upper prediction bound "
                        f"(default {d.constraint.level:g})")
    parser.add_argument("--smooth-cav-step", metavar="DVC,DHO",
                        help="smooth the table: largest c_AV change between neighbouring "
                        "vc and hO breakpoints (Ns/mm)")
    parser.add_argument("--smooth-tau-step", metavar="DVC,DHO",
                        help="smooth the table: largest tau change between neighbouring "
                        "vc and hO breakpoints (N m)")
    parser.add_argument("--solver", choices=("exact", "conic"),
                        help=f"per-cell solver (default {d.solver.cell_solver})")
    parser.add_argument("--figures", metavar="DIR",
                        help="also write heatmaps and Pareto fronts of some cells to DIR")


def build_config(args):
    """The resolved config: the TOML file, then the command-line overrides."""
    from surrogate._typedconfig import replace
    from surrogate.optimise.config import load_optimise_config

    cfg = load_optimise_config(args.config)
    m = cfg.method
    changes = {}
    if args.method:
        changes["name"] = args.method
    if args.weights:
        changes["weights"] = _floats(args.weights, "--weights", 3)
        if any(w < 0 for w in changes["weights"]):
            raise InputError(f"--weights must be >= 0, got {args.weights!r}; use "
                             "non-negative weights")
    if args.reference:
        changes["reference"] = _floats(args.reference, "--reference", 3)
    if changes:
        cfg = replace(cfg, method=replace(m, **changes))
    g = {}
    if args.vc:
        g["vc_m_s"] = _range_or_list(args.vc, "--vc")
    given = [n for n, v in (("--ho-pct-wr", args.ho_pct_wr), ("--ho-m", args.ho_m),
                            ("--ho", args.ho)) if v]
    if len(given) > 1:
        raise InputError(f"give the hO breakpoints either as {given[0]} or as {given[1]}, "
                         "not both")
    if args.ho:
        g["ho_m"] = _heights(args.ho, cfg.grid.wheel_radius_m)
    if args.ho_pct_wr:
        g["ho_pct_wr"] = _range_or_list(args.ho_pct_wr, "--ho-pct-wr")
        g["ho_m"] = ()
    if args.ho_m:
        g["ho_m"] = _range_or_list(args.ho_m, "--ho-m")
    if g:
        cfg = replace(cfg, grid=replace(cfg.grid, **g))
    if args.cav_range:
        lo, hi = _floats(args.cav_range, "--cav-range", 2)
        cfg = replace(cfg, damper=replace(cfg.damper, cav_min_ns_mm=lo, cav_max_ns_mm=hi))
    c = {}
    if args.margin:
        c["margin"] = args.margin
    if args.level is not None:
        c["level"] = args.level
    for key in ("p_cross_min", "p_tip_max"):
        if getattr(args, key) is not None:
            c[key] = getattr(args, key)
    if c:
        cfg = replace(cfg, constraint=replace(cfg.constraint, **c))
    s = {}
    if args.smooth_cav_step:
        s["cav_step_vc_ns_mm"], s["cav_step_ho_ns_mm"] = _floats(args.smooth_cav_step,
                                                                "--smooth-cav-step", 2)
    if args.smooth_tau_step:
        s["tau_step_vc_nm"], s["tau_step_ho_nm"] = _floats(args.smooth_tau_step,
                                                          "--smooth-tau-step", 2)
    if s:
        s["enabled"] = True
        cfg = replace(cfg, smooth=replace(cfg.smooth, **s))
    if args.solver:
        cfg = replace(cfg, solver=replace(cfg.solver, cell_solver=args.solver))
    return cfg


def _heights(text: str, wheel_radius_m: float) -> tuple[float, ...]:
    """``--ho`` values: metres, or fractions of the wheel radius with the suffix ``wr``."""
    out = []
    for item in (x.strip() for x in text.replace(";", ",").split(",")):
        if not item:
            continue
        wr = item.lower().endswith("wr")
        try:
            v = float(item[:-2] if wr else item.removesuffix("m"))
        except ValueError:
            raise InputError(f"--ho takes heights in m or fractions of the wheel radius like "
                             f"0.8wr, got {item!r}") from None
        out.append(v * wheel_radius_m if wr else v)
    if not out:
        raise InputError(f"--ho needs at least one height, got {text!r}")
    return tuple(out)


def _one_cell(args) -> tuple[float, float] | None:
    """(vc, hO) when the options name a single cell, else None."""
    if not args.vc or not args.ho or ":" in args.vc:
        return None
    vc = _floats(args.vc, "--vc")
    return None if len(vc) != 1 else (vc, args.ho)


def run(args) -> int:
    from surrogate.stages import optimise_fits, table_paths
    from surrogate.stages.optimise import check_out

    if _one_cell(args) is not None:
        return run_cell(args)
    if not args.out:
        raise InputError("--out TABLE.csv is required for a table; to study one cell give one "
                         "--vc and one --ho")
    check_out(args.out)  # before the options: a wrong output is the first thing reported
    from surrogate.pipeline._activity import activity

    with activity("optimise", enabled=False if args.quiet else None):
        table = optimise_fits(args.fits, build_config(args), out=args.out, figures=args.figures)
    csv_path, meta_path = table_paths(args.out)
    m = table.meta
    print(f"wrote {csv_path} ({m['n_cells']} cells, {m['n_infeasible']} infeasible, "
          f"{m['elapsed_s']:.2f} s) and {meta_path.name}")
    if m.get("hold_speed"):
        print(m["hold_speed"])
    if m.get("smoothing"):
        sm = m["smoothing"]
        print(f"smoothing gave up {sm['objective_given_up_total']:.4g} of the scalarised "
              f"objective in total (at most {sm['objective_given_up_max']:.4g} in one cell)")
    return 0


def _front_paths(args, vc: float, ho: float):
    from pathlib import Path

    from surrogate.stages.optimise import check_out

    out = args.out or f"front_vc{vc:g}_ho{ho:.4g}.csv"
    check_out(out)
    return Path(out), Path(out).with_suffix(".png")


def _front_csv(study) -> str:
    import pandas as pd

    fr = study.front
    df = pd.DataFrame({
        "cav_ns_mm": fr.X[:, 0], "tau_nm": fr.X[:, 1], "delta_ec_j": fr.F[:, 0],
        "abs_pitch_rate_t2_rad_s": fr.F[:, 1], "cdwo_s": -fr.F[:, 2],
    })
    return df.to_csv(index=False, float_format="%.17g", lineterminator="\n")


def _front_png(study, title: str) -> bytes:
    import io

    from surrogate._plotting import pyplot as _plt

    plt = _plt()
    fr, opt = study.front, study.optimum
    labels = ("ΔEc (J)", "|pitch rate at t2| (rad/s)", "CDWO (s)")
    sign = (1.0, 1.0, -1.0)
    fig, axes = plt.subplots(1, 3, figsize=(13, 4), constrained_layout=True)
    for ax, (a, b) in zip(axes, ((0, 1), (0, 2), (1, 2)), strict=True):
        if fr.F.shape[0]:
            sc = ax.scatter(sign[a] * fr.F[:, a], sign[b] * fr.F[:, b], c=fr.X[:, 0], s=6,
                            cmap="viridis")
            if opt is not None:
                ax.scatter([sign[a] * opt.F[a]], [sign[b] * opt.F[b]], marker="*", s=160,
                           color="red", label="optimum")
                ax.legend(loc="best")
        else:
            ax.text(0.5, 0.5, "no feasible point", ha="center", transform=ax.transAxes)
        ax.set_xlabel(labels[a])
        ax.set_ylabel(labels[b])
    if fr.F.shape[0]:
        fig.colorbar(sc, ax=axes[-1], label="c_AV (N s/mm)")
    fig.suptitle(title)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return buf.getvalue()


def run_cell(args) -> int:
    """Study one cell: print the optimum, binding constraints and ranges; write the front."""
    from surrogate._atomic import write_set
    from surrogate.optimise import load_fits
    from surrogate.optimise.cell import cell_study

    for name, value in (("--ho-m", args.ho_m), ("--ho-pct-wr", args.ho_pct_wr)):
        if value:
            raise InputError(f"give the hO breakpoints either as {name} or as --ho, not both")
    cfg = build_config(_without_grid(args))
    vc = _floats(args.vc, "--vc", 1)[0]
    ho = _heights(args.ho, cfg.grid.wheel_radius_m)
    if len(ho) != 1:
        raise InputError(f"one cell takes one --ho value, got {args.ho!r}")
    ho = ho[0]
    for name, value, what in (("--vc", vc, "speed in m/s"), ("--ho", ho, "height in m")):
        if not (math.isfinite(value) and value > 0):
            raise InputError(f"{name} must be a finite {what} above 0 for one cell, got "
                             f"{value:g}; give the cell's {what.split()[0]} as a number")
    csv_path, png_path = _front_paths(args, vc, ho)
    fits = load_fits(args.fits)
    st = cell_study(fits, vc, ho, cfg)
    frac = ho / cfg.grid.wheel_radius_m
    head = f"cell vc = {vc:g} m/s, hO = {ho:.6g} m ({frac:.3g} wheel radius)"
    if st.optimum is None:
        print(f"{head}: infeasible ({st.reason}); a table gives it the fallback")
    else:
        o, m = st.optimum, st.optimum.metrics
        state = "feasible" if not st.reason else f"feasible c_AV, {st.reason}"
        print(f"{head}: {state}")
        print(f"optimum ({cfg.method.name}): c_AV = {o.cav_ns_mm:.6g} N s/mm, tau = "
              f"{o.tau_nm:.6g} N m, score {o.value:.6g}")
        print(f"  delta_ec_j = {m['delta_ec_j']:.6g} J, pitch_rate_t2_rad_s = "
              f"{m['pitch_rate_t2_rad_s']:.6g} rad/s, cdwo_s = {m['cdwo_s']:.6g} s, "
              f"dxw_max_m = {m['dxw_max_m']:.6g} m (limit {st.problem.dxw_limit_m:.6g} m, "
              f"margin {st.problem.dxw_margin_m:.3g} m)")
        print(f"binding constraints: {', '.join(o.binding) if o.binding else 'none'}")
        lo, hi = st.norm.lo, st.norm.hi
        print(f"objective ranges over the feasible set: delta_ec_j [{lo[0]:.6g}, {hi[0]:.6g}] J; "
              f"|pitch_rate_t2_rad_s| [{lo[1]:.6g}, {hi[1]:.6g}] rad/s; cdwo_s "
              f"[{-hi[2]:.6g}, {-lo[2]:.6g}] s")
    write_set({csv_path: _front_csv(st), png_path: _front_png(st, head)})
    print(f"Pareto front: {st.front.F.shape[0]} points of {st.front.evaluated} evaluated, "
          f"hypervolume {st.hypervolume:.6g} (normalised, reference point 1); wrote "
          f"{csv_path} and {png_path.name}")
    return 0


def _without_grid(args):
    """The options less the breakpoints (one cell is not a table grid)."""
    import argparse

    ns = argparse.Namespace(**vars(args))
    ns.vc = ns.ho = ns.ho_m = ns.ho_pct_wr = None
    return ns
