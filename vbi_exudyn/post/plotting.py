"""Figures in the paper's layout: dimensional (left) and dimensionless (right) panels.

Only matplotlib's object API with the non-interactive Agg backend is used, so scripts run
headless.  Every axis is labelled with its quantity and unit.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

#: [mm per m] plots show displacements in millimetres
MM = 1e3
#: [kN per N]
KN = 1e-3


def plot_bridge_response(results: dict[str, object], path: str | Path, *, s: float | None = None,
                         title: str = "") -> Path:
    """Midspan vertical and radial histories and radial envelopes, dimensional and dimensionless
    (the layout of the paper's Figs. 10-11), one line per labelled result."""
    fig, ax = plt.subplots(3, 2, figsize=(11, 10), constrained_layout=True)
    for label, r in results.items():
        j = 0 if s is None else int(np.argmin(np.abs(r.bridge_points - s)))
        x = r.t
        ax[0, 0].plot(x, r.bridge["vertical"][:, j] * MM, label=label)
        ax[1, 0].plot(x, r.bridge["radial"][:, j] * MM, label=label)
        ax[2, 0].plot(r.envelope_s, r.envelope_min["radial"] * MM, label=label)
        ax[0, 1].plot(x, r.dimensionless_bridge("vertical", r.bridge_points[j]), label=label)
        if np.any(r.pseudo_static["radial"]):
            ax[1, 1].plot(x, r.dimensionless_bridge("radial", r.bridge_points[j]), label=label)
            ps = r.pseudo_static["radial"][:, j]
            ax[2, 1].plot(r.envelope_s, r.envelope_min["radial"] / ps[np.argmax(np.abs(ps))],
                          label=label)
    pt = f"s = {results[next(iter(results))].bridge_points[0]:.1f} m" if s is None else f"s = {s} m"
    ax[0, 0].set(xlabel="t [s]", ylabel=f"vertical displacement at {pt} [mm]")
    ax[1, 0].set(xlabel="t [s]", ylabel=f"radial displacement at {pt} [mm]")
    ax[2, 0].set(xlabel="arc position s [m]", ylabel="radial envelope (min) [mm]")
    ax[0, 1].set(xlabel="t [s]", ylabel="vertical / pseudo-static [-]")
    ax[1, 1].set(xlabel="t [s]", ylabel="radial / pseudo-static [-]")
    ax[2, 1].set(xlabel="arc position s [m]", ylabel="radial envelope / pseudo-static [-]")
    return _finish(fig, ax, title, path)


def plot_vehicle_response(results: dict[str, object], path: str | Path, *, vehicle: int = 0,
                          axle: int = 0, title: str = "") -> Path:
    """Car-body accelerations, contact forces of one axle, derail and offload factors."""
    fig, ax = plt.subplots(3, 2, figsize=(11, 10), constrained_layout=True)
    for label, r in results.items():
        t = r.t
        ax[0, 0].plot(t, r.carbody_acceleration[:, vehicle, 0], label=label)
        ax[0, 1].plot(t, r.carbody_acceleration[:, vehicle, 1], label=label)
        ax[1, 0].plot(t, r.contact_forces[:, axle, 0] * KN, label=f"{label} right (+Z)")
        ax[1, 0].plot(t, r.contact_forces[:, axle, 1] * KN, "--", label=f"{label} left")
        ax[1, 1].plot(t, r.contact_forces[:, axle, 2] * KN, label=label)
        if np.all(r.normal_forces > 0):
            ax[2, 0].plot(t, r.derail_factor()[:, axle].max(axis=-1), label=label)
            ax[2, 1].plot(t, r.offload_factor()[:, axle], label=label)
    ax[0, 0].set(xlabel="t [s]", ylabel="car-body vertical acceleration [m/s$^2$]")
    ax[0, 1].set(xlabel="t [s]", ylabel="car-body lateral acceleration [m/s$^2$]")
    ax[1, 0].set(xlabel="t [s]", ylabel=f"normal contact forces, axle {axle} [kN]")
    ax[1, 1].set(xlabel="t [s]", ylabel=f"tangential contact force, axle {axle} [kN]")
    ax[2, 0].set(xlabel="t [s]", ylabel="derail factor (Eq. 33) [-]")
    ax[2, 1].set(xlabel="t [s]", ylabel="offload factor (Eq. 34) [-]")
    return _finish(fig, ax, title, path)


def _finish(fig, ax, title: str, path) -> Path:
    """Grid and legends on every panel, the title, and save."""
    for a in ax.ravel():
        a.grid(True, alpha=0.3)
        if a.lines:
            a.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return _save(fig, path)


def _save(fig, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
