"""Figures of ``surrogate optimise --figures``: the table's heatmaps and the Pareto
fronts of the cells with the most trade-off, drawn by the report's figure
functions (``surrogate.stages._figures``)."""

from __future__ import annotations

import logging
from pathlib import Path

from surrogate.optimise.methods import objective_ranges
from surrogate.optimise.pareto import epsilon_front

__all__ = ["write_figures"]

log = logging.getLogger(__name__)


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _cells_with_tradeoffs(table, fits, config, n: int = 2):
    """The ``n`` cells (of a coarse scan) whose Pareto fronts have the most points."""
    from surrogate.optimise.table import cell_problems

    vc = table.vc_m_s[:: max(1, table.vc_m_s.size // 6)]
    ho = table.ho_m[:: max(1, table.ho_m.size // 5)]
    scored = []
    for row in cell_problems(fits, config, vc=vc, ho=ho):
        for p in row:
            S = p.feasible_set()
            if S.size:
                k = len(epsilon_front(p, objective_ranges(p, S), points=5).solutions)
                scored.append((-k, p.vc_m_s, p.ho_m))
    scored.sort()
    return [(v, h) for _, v, h in scored[:n]] or [(float(vc[0]), float(ho[0]))]


def write_figures(table, fits, config, out_dir, cells=None) -> list[Path]:
    """Write ``heatmaps.png`` and ``pareto_fronts.png`` into ``out_dir``."""
    from surrogate.stages._figures import pareto_fronts, table_heatmaps

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if cells is None:
        cells = _cells_with_tradeoffs(table, fits, config)
    paths = [out / "heatmaps.png", out / "pareto_fronts.png"]
    table_heatmaps(table).savefig(paths[0], dpi=120)
    pareto_fronts(fits, config, cells, table).savefig(paths[1], dpi=120)
    log.info("wrote %s", ", ".join(map(str, paths)))
    return paths
