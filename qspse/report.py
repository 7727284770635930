"""The paper's result tables (Tables 4 to 13) beside ours, as Markdown, CSV, PNG figures and HTML.

Pure functions of the runs' summaries and traces; `qspse paper` runs the simulations and
calls `write_report`.
"""

from __future__ import annotations

import csv
import html
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from qspse.metrics import ENERGY_THRESHOLD_J
from qspse.simulate import Trace

#: the controllers the paper compares, in its column order, and ours added at the end
PAPER_CONTROLLERS = ("pid-lqr", "energy", "nftsmc")
REPORT_CONTROLLERS = PAPER_CONTROLLERS + ("lsmc",)
LABELS = {"pid-lqr": "PID-LQR", "energy": "Energy-based", "nftsmc": "NFTSMC (proposed)", "lsmc": "Linear SMC"}
COLORS = {"pid-lqr": "tab:green", "energy": "tab:blue", "nftsmc": "tab:red", "lsmc": "tab:purple"}
LOWER_IS_BETTER = {"overshoot_m", "max_swing_deg", "adjusting_time_s", "phase_lag_s"}


@dataclass(frozen=True)
class Row:
    """One row of a paper table: label, where our figure lives in a summary, unit, paper values."""

    label: str
    metric: str  #: summary key
    field: str  #: key inside it
    unit: str
    paper: dict  #: controller -> value (comparison tables) or 'estimated'/'actual' -> value


@dataclass(frozen=True)
class Table:
    """One of the paper's result tables."""

    number: int
    title: str
    case: str
    kind: str  #: 'compare' (controllers side by side) or 'estimate' (NFTSMC estimated vs actual)
    rows: tuple[Row, ...]


def _cmp(label: str, metric: str, field: str, unit: str, pid: float, energy: float, nft: float) -> Row:
    return Row(label, metric, field, unit, {"pid-lqr": pid, "energy": energy, "nftsmc": nft})


PAPER_TABLES: tuple[Table, ...] = (
    Table(
        4,
        "Position control in Case 1",
        "1",
        "compare",
        (
            _cmp("Overshoot of x", "overshoot_m", "x", "m", 0.024, 0.126, 0.033),
            _cmp("Overshoot of y", "overshoot_m", "y", "m", 0.024, 0.2, 0.018),
            _cmp("Overshoot of z", "overshoot_m", "z", "m", 0.034, 0.009, 0.003),
        ),
    ),
    Table(
        5,
        "Anti-swing control in Case 1",
        "1",
        "compare",
        (
            _cmp("Overshoot of alpha", "max_swing_deg", "alpha", "deg", 24.04, 39.18, 11.27),
            _cmp("Overshoot of beta", "max_swing_deg", "beta", "deg", 23.21, 35.25, 11.3),
        ),
    ),
    Table(
        6,
        "Estimated cable force and length in Case 1 (at 15 s)",
        "1",
        "estimate",
        (
            Row("Force of cable", "cable_force_N", "", "N", {"estimated": 4.571, "actual": 4.9}),
            Row("Length of cable", "cable_length_m", "", "m", {"estimated": 0.8857, "actual": 0.9064}),
        ),
    ),
    Table(
        7,
        "Adjusting time in Case 1",
        "1",
        "compare",
        (
            _cmp("Adjusting time of position", "adjusting_time_s", "position", "s", 5.95, 11.71, 5.37),
            _cmp("Adjusting time of anti-swing", "adjusting_time_s", "swing", "s", 4.95, 10.73, 3.95),
            _cmp("Adjusting time of system", "adjusting_time_s", "system", "s", 5.95, 11.71, 5.37),
        ),
    ),
    Table(
        8,
        "Position control in Case 2",
        "2",
        "compare",
        (
            _cmp("Overshoot of x", "overshoot_m", "x", "m", 0.105, 0.051, 0.216),
            _cmp("Overshoot of y", "overshoot_m", "y", "m", 0.153, 0.103, 0.372),
            _cmp("Overshoot of z", "overshoot_m", "z", "m", 0.038, 0.038, 0.217),
        ),
    ),
    Table(
        9,
        "Swing angle control in Case 2 (after the release)",
        "2",
        "compare",
        (
            _cmp("Overshoot of alpha", "max_swing_deg", "alpha", "deg", 17.47, 18.87, 14.82),
            _cmp("Overshoot of beta", "max_swing_deg", "beta", "deg", 23.21, 23.7, 16.4),
        ),
    ),
    Table(
        10,
        "Estimated vertical cable force and length in Case 2 (at 15 s)",
        "2",
        "estimate",
        (
            Row("Force of cable", "cable_force_N", "", "N", {"estimated": 4.65, "actual": 4.9}),
            Row("Length of cable", "cable_length_m", "", "m", {"estimated": 0.8906, "actual": 0.9064}),
        ),
    ),
    Table(
        11,
        "Adjusting time in Case 2",
        "2",
        "compare",
        (
            _cmp("Adjusting time of position", "adjusting_time_s", "position", "s", 9.82, 11.03, 8.61),
            _cmp("Adjusting time of anti-swing", "adjusting_time_s", "swing", "s", 9.11, 10.29, 5.68),
            _cmp("Adjusting time of system", "adjusting_time_s", "system", "s", 9.82, 11.03, 8.61),
        ),
    ),
    Table(
        12,
        "Swing angle control in Case 3",
        "3",
        "compare",
        (
            _cmp("Maximum of alpha", "max_swing_deg", "alpha", "deg", 25.39, 24.81, 25.81),
            _cmp("Maximum of beta", "max_swing_deg", "beta", "deg", 32.91, 42.69, 14.79),
        ),
    ),
    Table(
        13,
        "Estimation result of the adaptive controller at 10 s in Case 3",
        "3",
        "estimate",
        (
            Row("Force of cable", "cable_force_N", "", "N", {"estimated": 5.11, "actual": 5.071}),
            Row("Length of cable", "cable_length_m", "", "m", {"estimated": 0.9194, "actual": 0.9176}),
        ),
    ),
)

#: the paper gives case 3's phase lag only as NFTSMC's reduction against each baseline, %
PAPER_PHASE_REDUCTION = {"x": {"pid-lqr": 92.1, "energy": 89.9}, "y": {"pid-lqr": 89.1, "energy": 89.2}}


def _num(v: float | None, digits: int = 4) -> str:
    return "—" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}g}"


def table_records(table: Table, summaries: dict) -> list[dict]:
    """Flat records (table, row, column, paper, ours, unit) of one table; summaries[(case, ctrl)]."""
    out = []
    for row in table.rows:
        if table.kind == "compare":
            for ctrl in REPORT_CONTROLLERS:
                ours = summaries[(table.case, ctrl)][row.metric][row.field]
                out.append(
                    {
                        "table": table.number,
                        "row": row.label,
                        "column": ctrl,
                        "unit": row.unit,
                        "paper": row.paper.get(ctrl),
                        "ours": ours,
                    }
                )
        else:
            ours = summaries[(table.case, "nftsmc")][row.metric]
            for col in ("estimated", "actual"):
                out.append(
                    {
                        "table": table.number,
                        "row": row.label,
                        "column": col,
                        "unit": row.unit,
                        "paper": row.paper[col],
                        "ours": ours[col],
                    }
                )
    return out


def markdown_table(table: Table, summaries: dict) -> str:
    """One table as Markdown, paper beside ours."""
    lines = [f"### Table {table.number}. {table.title}", ""]
    if table.kind == "compare":
        head = ["", *(f"{LABELS[c]} paper | {LABELS[c]} ours" for c in PAPER_CONTROLLERS), f"{LABELS['lsmc']} ours"]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * (2 * len(PAPER_CONTROLLERS) + 2)]
        for row in table.rows:
            cells = [f"{row.label} ({row.unit})"]
            for c in PAPER_CONTROLLERS:
                cells += [_num(row.paper[c]), _num(summaries[(table.case, c)][row.metric][row.field])]
            cells.append(_num(summaries[(table.case, "lsmc")][row.metric][row.field]))
            lines.append("| " + " | ".join(cells) + " |")
    else:
        lines += [
            "| NFTSMC | estimated, paper | actual, paper | estimated, ours | actual, ours | error paper | error ours |",
            "|---|---|---|---|---|---|---|",
        ]
        for row in table.rows:
            ours = summaries[(table.case, "nftsmc")][row.metric]
            lines.append(
                "| "
                + " | ".join(
                    [
                        f"{row.label} ({row.unit})",
                        _num(row.paper["estimated"]),
                        _num(row.paper["actual"]),
                        _num(ours["estimated"]),
                        _num(ours["actual"]),
                        _pct(row.paper["estimated"], row.paper["actual"]),
                        _pct(ours["estimated"], ours["actual"]),
                    ]
                )
                + " |"
            )
    return "\n".join(lines) + "\n"


def _pct(est: float | None, act: float | None) -> str:
    if est is None or act is None or act == 0:
        return "—"
    return f"{100.0 * abs(est - act) / abs(act):.1f} %"


def phase_table(summaries: dict) -> str:
    """Case 3 phase lag: ours per controller, and NFTSMC's reduction against the baselines vs the paper's."""
    lines = [
        "### Phase lag in Case 3 (the paper reports only NFTSMC's reduction)",
        "",
        "| axis | "
        + " | ".join(f"{LABELS[c]} lag (s)" for c in REPORT_CONTROLLERS)
        + " | reduction vs PID-LQR paper / ours | reduction vs energy paper / ours |",
        "|" + "---|" * (len(REPORT_CONTROLLERS) + 3),
    ]
    for axis in "xy":
        lags = {c: summaries[("3", c)]["phase_lag_s"][axis] for c in REPORT_CONTROLLERS}
        red = []
        for base in ("pid-lqr", "energy"):
            ours = None if not lags[base] else 100.0 * (1.0 - abs(lags["nftsmc"]) / abs(lags[base]))
            red.append(f"{PAPER_PHASE_REDUCTION[axis][base]:.1f} % / " + ("—" if ours is None else f"{ours:.0f} %"))
        lines.append(
            f"| {axis} | " + " | ".join(_num(lags[c]) for c in REPORT_CONTROLLERS) + " | " + " | ".join(red) + " |"
        )
    return "\n".join(lines) + "\n"


def worse_than_paper(summaries: dict) -> list[str]:
    """Sentences naming every NFTSMC figure of ours that is worse than the paper's, and by how much."""
    out = []
    for table in PAPER_TABLES:
        for row in table.rows:
            if table.kind == "compare":
                paper = row.paper["nftsmc"]
                ours = summaries[(table.case, "nftsmc")][row.metric][row.field]
                if ours is None or ours > paper:
                    how = (
                        "not reached"
                        if ours is None
                        else f"{ours:.4g} vs {paper:.4g} {row.unit} "
                        f"(+{ours - paper:.3g}, {100 * (ours - paper) / paper:+.0f} %)"
                    )
                    out.append(f"Table {table.number}, {row.label}: {how}")
            else:
                p, o = row.paper, summaries[(table.case, "nftsmc")][row.metric]
                pe = abs(p["estimated"] - p["actual"]) / p["actual"]
                oe = (
                    abs(o["estimated"] - o["actual"]) / o["actual"]
                    if o["estimated"] is not None and o["actual"]
                    else None
                )
                if oe is None or oe > pe:
                    out.append(
                        f"Table {table.number}, {row.label}: estimate error "
                        f"{_num(None if oe is None else 100 * oe, 3)} % vs the paper's {100 * pe:.1f} %"
                    )
    return out


CLOSING_WHY = """\
Why we think the remaining gaps exist:
- **Max swing in Case 1** (ours 12.3 / 12.1 deg against 11.27 / 11.3 deg): with the paper's
  Table 2 gains the horizontal law commands about 3.7 m/s^2 at the start (k s with s = 2.5 m),
  and the anti-swing virtual input is scaled by M L / U_z = 0.07, so it tilts the vehicle by
  only a few degrees; the peak swing is set by that first acceleration. A search over every
  gain the paper does not give (attitude gains, boundary layers, k_z, observer bandwidth,
  adaptation floor) kept it between 11.7 and 12.9 deg. The paper's unstated boundary layer,
  attitude gains or solver details probably account for the last degree.
- **Overshoot of z in Case 1 and of x, y, z in Case 2, beta in Case 2**: our estimate starts at
  T_z_hat = 0 (the law must not know the load), so at first nothing compensates the cable:
  the climb sags and the adaptation (fast, eta2 = 50, while |v_z| < 0.5 m/s) overshoots
  before it settles; in Case 2 the released load pulls the vehicle sideways with about 4 N
  and down with 2.5 N before the estimate has grown. The paper does not say where its
  estimate starts. The tilt limit NFT_TILT_MAX = 0.25 rad (0.6 before) keeps the swing loop
  from throwing the vehicle sideways: Case 2 x, y overshoot 0.41, 0.67 -> 0.30, 0.46 m, beta
  20.8 -> 19.5 deg, Case 1 unchanged, z 0.26 -> 0.28 m. Other gains one at a time (k_z 8,
  observer 20 or 80 rad/s, adaptation floor 1, boundary layers, coupling weight 0.7 or 1.5)
  always worsened another figure (k_z 8: z 0.19 m but x, y 0.45, 0.73 m and Case 1 swing
  13.4 deg; coupling 0.7: x, y 0.32, 0.51 m but Case 1 swing 13.5 deg).
- **Adjusting times** depend entirely on the kinetic-energy threshold, which the paper does
  not state; ours is {threshold:g} J (quadrotor moving at 3.2 cm/s). Near rest the NFTSMC
  reaching rate carries the factor |e_dot|^(mu2 - 1), which leaves a slow final creep; that is
  the tail the threshold measures.
- **Case 3 estimate at 10 s** (2.5 % against 0.8 %): the spiral climbs at just over
  v0 = 0.5 m/s (measured 0.5003 to 0.5035 m/s after 5 s), so the adaptation runs at the slow
  eta1 = 8 throughout, with |e_z_dot| near 0 where the NFTSMC factor |e_dot|^(mu2 - 1)
  nearly stops it; the estimate is still converging at 10 s (the height error is 0.7 to 1.8 cm).
- **Phase lag**: our energy-based law feeds the reference acceleration forward with its
  estimated total mass, so it has almost no lag; the paper's energy baseline evidently had
  one. Against PID-LQR (error-only PID) NFTSMC cuts the lag by about 80 % (paper 90 %).
"""


def closing_note(summaries: dict) -> str:
    """Where ours is worse than the paper, by how much and why (Markdown)."""
    worse = worse_than_paper(summaries)
    lines = ["## Closing note", "", "NFTSMC figures of ours that are worse than the paper's:", ""]
    lines += [f"- {w}" for w in worse] or ["- none"]
    return "\n".join(lines) + "\n\n" + CLOSING_WHY.format(threshold=ENERGY_THRESHOLD_J)


def markdown_report(summaries: dict, extras: dict) -> str:
    """The whole report as Markdown."""
    parts = [
        "# The paper's results beside ours",
        "",
        "Paper: Ru et al., Drones 2024, 8, 708. Ours: `qspse paper` (Euler attitude model, forward "
        "Euler at 1 ms, torques applied directly, k = 16 N/m). Adjusting time: last time the kinetic "
        f"energy exceeds {ENERGY_THRESHOLD_J:g} J. Max swing in Case 2: after the first zero crossing. "
        "Case 3 estimates at 10 s. Linear SMC is ours only (the paper names it but gives no numbers).",
        "",
    ]
    parts += [markdown_table(t, summaries) for t in PAPER_TABLES]
    parts.append(phase_table(summaries))
    parts.append("### Also measured (not in the paper)\n")
    parts.append("| scenario | controller | 90 % rise time (s) | hold error after 10 s (m) |\n|---|---|---|---|")
    for (case, ctrl), x in sorted(extras.items()):
        parts.append(f"| {case} | {LABELS[ctrl]} | {_num(x['rise_time_s'])} | {_num(x['hold_error_m'])} |")
    parts.append("")
    parts.append(closing_note(summaries))
    return "\n".join(parts)


def write_csv(path: Path, summaries: dict) -> None:
    """Every table row as CSV: table, row, column, unit, paper, ours."""
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["table", "row", "column", "unit", "paper", "ours"])
        w.writeheader()
        for t in PAPER_TABLES:
            w.writerows(table_records(t, summaries))


FIGURES = (
    ("positions", "Position (m)", (("x", "x"), ("y", "y"), ("z", "z")), True),
    ("attitude", "Attitude (deg)", (("phi", "phi"), ("theta", "theta"), ("psi", "psi")), False),
    ("swing", "Swing angle (deg)", (("alpha", "alpha"), ("beta", "beta")), False),
    ("cable_length", "Cable length (m)", (("cable_length", "L"),), False),
    (
        "kinetic_energy",
        "Kinetic energy (J)",
        (("ke_quad", "quadrotor"), ("ke_load", "load"), ("ke_total", "total")),
        False,
    ),
)
DEGREES = {"phi", "theta", "psi", "alpha", "beta"}


def plot_case(traces: dict, case: str, out: Path) -> list[str]:
    """The paper's figures for one case, every controller on one plot; returns the PNG names."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = []
    for stem, ylabel, cols, with_ref in FIGURES:
        fig, axes = plt.subplots(len(cols), 1, figsize=(8, 2.2 * len(cols) + 0.6), sharex=True, squeeze=False)
        for ax, (col, label) in zip(axes[:, 0], cols):
            for ctrl in REPORT_CONTROLLERS:
                tr = traces[(case, ctrl)]
                y = np.degrees(tr[col]) if col in DEGREES else tr[col]
                ax.plot(tr["t"], y, color=COLORS[ctrl], lw=1.0, label=LABELS[ctrl])
            if with_ref:
                ax.plot(tr["t"], tr[f"{col}_ref"], "k--", lw=0.8, label="reference")
            if stem == "kinetic_energy":
                ax.set_yscale("log")
                ax.set_ylim(1e-7, None)
                ax.axhline(ENERGY_THRESHOLD_J, color="k", ls=":", lw=0.8, label="adjusting threshold")
            ax.set_ylabel(f"{label}")
            ax.grid(alpha=0.3)
        axes[0, 0].set_title(f"Case {case}: {ylabel}")
        axes[0, 0].legend(fontsize=7, ncol=3)
        axes[-1, 0].set_xlabel("t (s)")
        fig.tight_layout()
        name = f"case{case}_{stem}.png"
        fig.savefig(out / name, dpi=90)
        plt.close(fig)
        names.append(name)
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    tr = traces[(case, "nftsmc")]
    for ax, (est, act, label) in zip(
        axes, (("force_est", "tension", "cable force (N)"), ("length_est", "cable_length", "cable length (m)"))
    ):
        ax.plot(tr["t"], tr[act], "k", lw=0.8, label="actual")
        ax.plot(tr["t"], tr[est], color=COLORS["nftsmc"], lw=1.0, label="NFTSMC estimate")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_title(f"Case {case}: estimated vs actual cable force and length")
    axes[1].set_xlabel("t (s)")
    fig.tight_layout()
    name = f"case{case}_estimates.png"
    fig.savefig(out / name, dpi=90)
    plt.close(fig)
    return names + [name]


def write_index(path: Path, markdown: str, figures: dict, title: str = "qspse: paper results") -> None:
    """index.html: the report text (pre-formatted Markdown) and every figure, grouped by case (no heading for
    the case '')."""
    body = [f"<pre>{html.escape(markdown)}</pre>"]
    for case, names in figures.items():
        if case:
            body.append(f"<h2>Case {html.escape(case)}</h2>")
        body += [f'<img src="{html.escape(n)}" alt="{html.escape(n)}" style="max-width:48%">' for n in names]
    path.write_text(
        f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title></head>"
        "<body style='font-family:sans-serif'>" + "\n".join(body) + "</body></html>\n"
    )


def write_report(
    out: Path, traces: dict[tuple[str, str], Trace], summaries: dict, extras: dict, figure_cases: tuple[str, ...]
) -> list[Path]:
    """Write tables.md, tables.csv, the PNG figures and index.html into out; returns the paths."""
    out.mkdir(parents=True, exist_ok=True)
    md = markdown_report(summaries, extras)
    (out / "tables.md").write_text(md)
    write_csv(out / "tables.csv", summaries)
    figures = {case: plot_case(traces, case, out) for case in figure_cases}
    write_index(out / "index.html", md, figures)
    return [out / "tables.md", out / "tables.csv", out / "index.html"] + [
        out / n for ns in figures.values() for n in ns
    ]
