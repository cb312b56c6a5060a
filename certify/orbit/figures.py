"""Figures of basin maps and parameter sweeps (saved atomically)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap

from symhop.plots import legend_outside, plt, save_figure

from .basin import BasinMap
from .model import ParamSweep

_FAIL = {"low_hop": (0.45, "gait lost (low hops)"), "not_converged": (0.7, "not converged"),
         "constraint": (0.85, "constraint violated"), "zeno": (0.3, "Zeno"),
         "nonfinite": (0.1, "non-finite"), "max_events": (0.6, "max events")}


_CAP = 10  # hops: colours saturate here


def plot_basin(basin: BasinMap, path: str | os.PathLike[str], title: str | None = None) -> Path:
    """Crossings of the section to converge per cell of the start family; failures in
    grey shades."""
    fig, ax = plt.subplots(figsize=(7.5, 6))
    hops = np.where(basin.hops > 0, basin.hops, np.nan).astype(float)
    top = int(np.nanmax(hops)) if np.any(np.isfinite(hops)) else 1
    top = min(top, _CAP)
    hops = np.minimum(hops, _CAP)
    cmap = ListedColormap(plt.get_cmap("viridis")(np.linspace(0, 1, max(top, 1))))
    norm = BoundaryNorm(np.arange(0.5, top + 1.5), cmap.N)
    ext = (basin.x[0], basin.x[-1], basin.y[0], basin.y[-1])
    d = (basin.x[1] - basin.x[0]) / 2 if basin.x.size > 1 else 0.5
    extent = (ext[0] - d, ext[1] + d, ext[2] - d, ext[3] + d)
    grey = np.full(basin.outcome.shape, np.nan)
    handles = []
    for key, (shade, label) in _FAIL.items():
        mask = basin.outcome == key
        if np.any(mask):
            grey[mask] = shade
            handles.append(plt.Rectangle((0, 0), 1, 1, color=str(shade),
                                         label=f"{label} ({int(mask.sum())})"))
    ax.imshow(grey, origin="lower", extent=extent, cmap="gray", vmin=0, vmax=1,
              interpolation="nearest")
    im = ax.imshow(hops, origin="lower", extent=extent, cmap=cmap, norm=norm,
                   interpolation="nearest")
    bar = fig.colorbar(im, ax=ax, label="section crossings until within tol of the fixed point",
                       ticks=range(1, top + 1))
    if top == _CAP:
        bar.ax.set_yticklabels([str(k) for k in range(1, _CAP)] + [f">={_CAP}"])
    if handles:  # below the map, where it hides no cell
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.12),
                  ncol=min(3, len(handles)), fontsize=8)
    ax.set_xlabel(f"initial {basin.axes[0]}")
    ax.set_ylabel(f"initial {basin.axes[1]}")
    n = basin.x.size
    fixed = ", ".join(f"{k} = {v:g}" for k, v in basin.settings.items()
                      if isinstance(v, float) and k not in (
                          "t_end", "tol", "cell_seconds_mean", "step", "rtol", "atol"))
    ax.set_title(title or (f"basin of the {basin.model} cycle ({basin.controller}), {n}x{n} "
                           f"starts{' at ' + fixed if fixed else ''}: "
                           f"{100 * basin.fraction_converged:.1f}% converge"),
                 fontsize=9)  # no run time: a figure regenerated from the same data is identical
    return save_figure(fig, path)


def plot_sweep(sweep: ParamSweep, path: str | os.PathLike[str], unit: str | None = None,
               default: float | None = None) -> Path:
    """Multiplier moduli of the cycle against the swept parameter: the spectral radius
    where a cycle converged (a downward triangle at the bound where the run resolves it
    only as ``< bound``), a red cross on the unit line where there is no cycle.

    ``unit`` labels the axis (default: the sweep's record of the parameter's unit);
    ``default`` marks the parameter's default value."""
    unit = sweep.unit if unit is None else unit
    fig, ax = plt.subplots(figsize=(7, 4))
    cells = sweep.results
    ok = np.array([bool(getattr(r, "converged", True)) for r in cells])

    def shown(r: object, value: float) -> tuple[float, bool]:
        res = float(getattr(r, "resolution", float("nan")))
        if res == res and value <= res:
            return res, False
        return value, True

    width = max((len(r.moduli) for r in cells), default=0)
    for k in range(width):
        pts = [shown(r, r.moduli[k]) if len(r.moduli) > k else (np.nan, True) for r in cells]
        vals = np.array([v for v, _ in pts])
        exact = np.array([e for _, e in pts])
        ax.semilogy(sweep.values[exact], vals[exact], ".", color="0.55", ms=5,
                    label="every |lambda|" if k == 0 else None)
        if np.any(~exact):
            ax.semilogy(sweep.values[~exact], vals[~exact], "v", color="0.55", ms=5,
                        label="|lambda| < bound (unresolved)" if k == 0 else None)
    rho = np.array([shown(r, r.spectral_radius)[0] if ok[i] else np.nan
                    for i, r in enumerate(cells)])
    ax.semilogy(sweep.values, rho, "o-", lw=1.2, label="spectral radius (converged cycle)")
    if np.any(~ok):  # along the bottom of the axes: no cycle, no modulus
        ax.plot(sweep.values[~ok], np.full(int((~ok).sum()), 0.04), "x", color="r", ms=8,
                mew=2, transform=ax.get_xaxis_transform(), clip_on=False,
                label=f"no cycle ({int((~ok).sum())} of {ok.size})")
    ax.axhline(1.0, color="r", ls="--", lw=0.8, label="|lambda| = 1")
    finite = rho[np.isfinite(rho) & (rho > 0)]
    low = min(float(finite.min()) if finite.size else 1.0, 1.0)
    high = max(float(finite.max()) if finite.size else 1.0, 1.0)
    ax.set_ylim(low / 10, high * 10)
    if default is not None:
        ax.axvline(default, color="0.4", ls=":", lw=0.8, label=f"default {default:g}")
    ax.set_xlabel(f"{sweep.name} [{unit}]" if unit else sweep.name)
    where = sweep.section or "its section"
    ax.set_ylabel(f"multiplier moduli of the return map ({where})")
    ax.set_title(f"{sweep.model or 'model'} ({sweep.controller}), return map on the section "
                 f"{where}: multipliers against {sweep.name}", fontsize=9)
    ax.grid(alpha=0.3, which="both")
    legend_outside(ax)
    return save_figure(fig, path)
