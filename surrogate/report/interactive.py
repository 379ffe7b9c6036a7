"""The table as an interactive map: every cell's decision and why, on hover.

One Plotly heatmap of c_AV over vc × hO whose hover gives the cell's whole
decision — c_AV, the torque policy and τ, the predicted P(tip-over) and
P(crossing), whether the cell is feasible and what binds or why it falls back —
where a static figure would need a table beside it. plotly.js is inlined once,
so the report stays one file that works offline; the figure's id is fixed, so
the same table gives the same page.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["table_map"]

DIV_ID = "table-map"


def _hover(row) -> str:
    hold = str(row.get("torque_policy", "constant")) == "hold-speed"
    tau = "hold speed" if hold else f"τ = {row['tau_nm']:.2f} N m"
    lines = [f"vc = {row['vc_m_s']:g} m/s, hO = {1e3 * row['ho_m']:.1f} mm",
             f"c_AV = {row['cav_ns_mm']:.2f} N s/mm, {tau}"]
    for key, name in (("p_tip", "P(tip-over)"), ("p_cross", "P(crossing)")):
        v = row.get(key)
        if v is not None and isinstance(v, float) and math.isfinite(v):
            lines.append(f"{name} = {v:.2f}")
    if bool(row.get("feasible", True)):
        binding = str(row.get("binding", "") or "none").replace(";", ", ")
        lines.append(f"feasible; binding: {binding}")
    else:
        lines.append(f"fallback: {row.get('reason', '') or 'no admissible setting'}")
    return "<br>".join(lines)


def table_map(table) -> str:
    """The interactive map of ``table`` as an HTML fragment (plotly.js inlined).

    Examples
    --------
    >>> from surrogate.optimise import OptimiseConfig, demo_fits, optimise_table
    >>> html = table_map(optimise_table(demo_fits(), OptimiseConfig()))
    >>> 'id="table-map"' in html and "plotly" in html
    True
    """
    import plotly.graph_objects as go

    f = table.frame
    vc, ho = np.asarray(table.vc_m_s, float), np.asarray(table.ho_m, float)
    z = np.full((ho.size, vc.size), np.nan)
    text = np.full((ho.size, vc.size), "", dtype=object)
    iv = {v: i for i, v in enumerate(vc)}
    ih = {h: j for j, h in enumerate(ho)}
    for _, row in f.iterrows():
        i, j = iv[float(row["vc_m_s"])], ih[float(row["ho_m"])]
        z[j, i] = float(row["cav_ns_mm"])
        text[j, i] = _hover(row.to_dict())
    fig = go.Figure(go.Heatmap(
        x=vc, y=1e3 * ho, z=z, text=text, hovertemplate="%{text}<extra></extra>",
        colorscale="Viridis", colorbar={"title": {"text": "c_AV (N s/mm)"}}))
    fig.update_layout(xaxis_title="speed vc (m/s)", yaxis_title="obstacle height hO (mm)",
                      height=420, margin={"l": 60, "r": 20, "t": 20, "b": 50},
                      template="plotly_white")
    return fig.to_html(full_html=False, include_plotlyjs=True, div_id=DIV_ID,
                       config={"displaylogo": False, "responsive": True})
