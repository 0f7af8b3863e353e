"""The check's table (CSV, Parquet) and its HTML report: the resonance curves of every train
(deck acceleration, dynamic factor, twist, deflection against speed), the limit and the
resonance speeds n0 D / i marked in every panel, a legend in every panel, the checks and the
verdict line."""

from __future__ import annotations

import base64
import csv
import html
import io
from pathlib import Path

import numpy as np

from vbi_exudyn.en1991.check import COLUMNS, CheckResult
from vbi_exudyn.post import eurocode

#: the panels: (column, y label, limit getter)
PANELS = (("deck_acc", "deck vertical acceleration [m/s^2]"),
          ("phi_dyn", "dynamic factor phi'_dyn [-]"),
          ("twist_mm", "deck twist over 3 m [mm]"),
          ("span_over_deflection", "L / delta [-]"))
#: [-] figure resolution
DPI = 100
#: the command that installs what a Parquet table needs
STUDY_INSTALL = 'pip install "vbi-exudyn[study]"'


def write_table(result: CheckResult, folder: str | Path) -> list[Path]:
    """``check_table.csv`` always, ``check_table.parquet`` when pyarrow is installed (else one
    line on stderr naming the install); returns the written paths.  The Parquet table is written
    by pyarrow directly (``pd.read_parquet`` reads it as the frame of the rows; pandas' import
    was a third of the report's time)."""
    import sys

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    names = [c for c, _ in COLUMNS]
    path = folder / "check_table.csv"
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow([f"{c} [{u}]" if u != "-" else c for c, u in COLUMNS])
        for r in result.rows:
            w.writerow([r[c] for c in names])
    out = [path]
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.table({c: [r[c] for r in result.rows] for c in names})
        parquet = folder / "check_table.parquet"
        pq.write_table(table, parquet)
        out.append(parquet)
    except ImportError:
        print(f"vbi-exudyn: note: no Parquet table (needs pyarrow: {STUDY_INSTALL}); "
              f"wrote {path.name}", file=sys.stderr)
    return out


def _figure(result: CheckResult) -> str:
    """The resonance curves as one PNG, base64."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    spec, info = result.spec, result.info
    trains = info["trains"]
    fig, axes = plt.subplots(len(PANELS), 1, figsize=(10, 3.6 * len(PANELS)), sharex=True)
    limit_acc = eurocode.DECK_ACC_LIMITS[spec.track]
    for ax, (col, label) in zip(axes, PANELS, strict=True):
        for i, name in enumerate(trains):
            v, y = result.curve(name, col)
            ax.plot(v, y, "-", lw=1.0, color=f"C{i % 10}", label=name)
            D = info["coach_length"].get(name)
            if D:
                for j, vr in enumerate(3.6 * eurocode.resonance_speeds(info["n0_hz"], D), 1):
                    if spec.min_speed_kmh <= vr <= spec.top_speed_kmh:
                        ax.axvline(vr, color=f"C{i % 10}", ls=":", lw=0.7,
                                   label="n0 D / i (dotted)" if (i, j) == (0, 1) else None)
        if col == "deck_acc":
            ax.axhline(limit_acc, color="k", ls="--",
                       label=f"{limit_acc:g} m/s^2, EN 1990 A2.4.4.2.1 ({spec.track})")
        elif col == "twist_mm":
            v = np.linspace(spec.min_speed_kmh, spec.top_speed_kmh, 200)
            ax.plot(v, [1e3 * eurocode.twist_limit(x / 3.6) for x in v], "k--",
                    label="limit, EN 1990 A2.4.4.2.2(2)")
        elif col == "span_over_deflection":
            ax.axhline(spec.deflection_ratio, color="k", ls="--",
                       label=f"L / delta = {spec.deflection_ratio:g}")
            ax.set_yscale("log")
        elif col == "phi_dyn":
            ax.axhline(info["Phi"] - 1.0, color="k", ls="--",
                       label=f"Phi - 1 = {info['Phi'] - 1:.3f} (EN 1991-2 6.4.5.2)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=4, loc="best")
    axes[-1].set_xlabel("speed [km/h]")
    axes[0].set_title(f"resonance curves, n0 = {info['n0_hz']:.3f} Hz; dotted: n0 D / i")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI)
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def write_report(result: CheckResult, path: str | Path) -> Path:
    """The HTML report (module docstring); returns its path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    info, spec = result.info, result.spec
    verdict = html.escape(result.verdict())
    colour = "#1a7f37" if result.passed else "#b42318"
    rows = "".join(
        f"<tr><td>{html.escape(c.name)}</td><td>{c.value:.4g} {html.escape(c.unit)}</td>"
        f"<td>{c.limit:.4g}</td><td>{html.escape(c.clause)}</td><td>{html.escape(c.where)}</td>"
        f"<td>{'pass' if c.passed else 'FAIL' if c.binding else 'governs'}"
        f"{'' if c.binding else ' (informative)'}</td></tr>" for c in result.checks)
    facts = [("bridge", info["bridge_name"]), ("n0 = f1", f"{info['n0_hz']:.4f} Hz"),
             ("f3", f"{info['f3_hz']:.3f} Hz"),
             ("deck acceleration counted up to", f"{info['f_max_hz']:.2f} Hz"),
             ("damping ratio", f"{info['damping_ratio']:.4f} (Delta zeta "
                               f"{info['additional_damping']:.4f})"),
             ("L_Phi, Phi", f"{info['L_phi_m']:.2f} m, {info['Phi']:.4f} ({spec.maintenance})"),
             ("speeds", f"{spec.min_speed_kmh:g}-{spec.top_speed_kmh:g} km/h, step "
                        f"{spec.step_kmh:g}, refined to {spec.refine_kmh:g} at the peaks"),
             ("cases", f"{info['cases']} ({len(info['trains'])} trains)"),
             ("solver", f"{info['solver']}: {info['modes']} modes up to "
                        f"{info['basis_cutoff_hz']:.1f} Hz, dt {1e3 * info['dt_s']:.3f} ms"),
             ("wall time", f"{info.get('wall_time_s', float('nan')):.2f} s")]
    facts_html = "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>"
                         for k, v in facts)
    page = f"""<!DOCTYPE html><html><head><meta charset="utf-8">
<title>EN 1991-2 dynamic check</title>
<style>body{{font-family:sans-serif;margin:2em;max-width:70em}} td,th{{padding:2px 8px;
text-align:left;border-bottom:1px solid #ddd}} .verdict{{font-size:1.3em;font-weight:bold;
color:{colour}}}</style></head><body>
<h1>EN 1991-2 dynamic check</h1>
<p class="verdict">{verdict}</p>
<h2>Checks</h2><table><tr><th>check</th><th>worst value</th><th>limit</th><th>clause</th>
<th>where</th><th>verdict</th></tr>{rows}</table>
<h2>Bridge and run</h2><table>{facts_html}</table>
<h2>Resonance curves</h2><img alt="resonance curves" src="data:image/png;base64,{_figure(result)}">
<p>Table of every case: check_table.csv / check_table.parquet.  Method and clauses:
docs/en1991_check.md of vbi-exudyn.</p></body></html>
"""
    path.write_text(page, encoding="utf-8")
    return path


def write_check(result: CheckResult, folder: str | Path) -> list[Path]:
    """The table and the report into ``folder``; returns the written paths."""
    folder = Path(folder)
    return [*write_table(result, folder), write_report(result, folder / "en1991_report.html")]


__all__ = ["write_check", "write_report", "write_table"]
