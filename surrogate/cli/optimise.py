"""``surrogate optimise``: optimal c_AV and τ tables from fitted surrogates."""

from __future__ import annotations

from surrogate.errors import InputError

NAME = "optimise"
HELP = "Optimise c_AV and tau over vc x hO from fitted surrogates and write the table (CSV)."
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


def add_arguments(parser) -> None:
    from surrogate.optimise.config import METHODS, OptimiseConfig

    d = OptimiseConfig()
    parser.add_argument("fits", metavar="FITS.json", help="fits written by 'surrogate fit'")
    parser.add_argument("--out", required=True, metavar="TABLE.csv",
                        help="table to write (a TABLE.meta.json with provenance is written "
                        "next to it)")
    parser.add_argument("--config", metavar="TOML", help="optimiser config (TOML); options "
                        "below override it")
    parser.add_argument("--method", choices=METHODS,
                        help=f"how each cell's point is chosen (default {d.method.name})")
    parser.add_argument("--weights", metavar="W_EC,W_PITCH,W_CDWO",
                        help=f"objective weights >= 0 (default "
                        f"{','.join(f'{w:g}' for w in d.method.weights)})")
    parser.add_argument("--reference", metavar="Z_EC,Z_PITCH,Z_CDWO",
                        help="ASF reference point in normalised objectives (default 0,0,0)")
    parser.add_argument("--vc", metavar="START:STOP:STEP|LIST",
                        help="vc breakpoints in m/s (default 3:15:0.5)")
    parser.add_argument("--ho-pct-wr", metavar="START:STOP:STEP|LIST",
                        help="hO breakpoints in %% of the wheel radius (default 25:100:5)")
    parser.add_argument("--ho-m", metavar="LIST", help="hO breakpoints in m")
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
    if args.ho_pct_wr and args.ho_m:
        raise InputError("give the hO breakpoints either as --ho-pct-wr or as --ho-m, not both")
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


def run(args) -> int:
    from surrogate.stages import optimise_fits, table_paths
    from surrogate.stages.optimise import check_out

    check_out(args.out)  # before the options: a wrong output is the first thing reported
    table = optimise_fits(args.fits, build_config(args), out=args.out, figures=args.figures)
    csv_path, meta_path = table_paths(args.out)
    m = table.meta
    print(f"wrote {csv_path} ({m['n_cells']} cells, {m['n_infeasible']} infeasible, "
          f"{m['elapsed_s']:.2f} s) and {meta_path.name}")
    if m.get("tau_rule"):
        print(f"no torque factor in the fits: {m['tau_rule']}")
    if m.get("smoothing"):
        sm = m["smoothing"]
        print(f"smoothing gave up {sm['objective_given_up_total']:.4g} of the scalarised "
              f"objective in total (at most {sm['objective_given_up_max']:.4g} in one cell)")
    return 0
