"""Report section: the model, its parameters, and the uncontrolled and literal runs."""

from __future__ import annotations

from pathlib import Path

from ..hopper import SPECS, HopperParams, build_hopper, make_controller
from ..hopper.analysis import summarize
from ..plots import plot_trajectory
from ..simulate import simulate
from . import Progress, Section

ORDER = 10


def build(out: Path, progress: Progress) -> Section:
    params = HopperParams()
    rows = ["| parameter | value | unit | source / reason |", "|---|---|---|---|"]
    for name, spec in SPECS.items():
        rows.append(f"| `{name}` | {getattr(params, name):g} | {spec.unit} | {spec.note} |")
    runs = [
        ("uncontrolled", "none", "sign", (2.0, 0.3, 0.1), 10.0),
        ("paper_sign_drop", "paper", "sign", (3.0, 0.0, 0.0), 5.0),
        ("paper_sat_drop", "paper", "sat", (3.0, 0.0, 0.0), 5.0),
    ]
    table = ["| run | controller | x0 (z, theta, phi) | status | events | energy drift |",
             "|---|---|---|---|---|---|"]
    files = []
    for name, ctrl, psi, (z, th, ph), t_end in runs:
        progress(f"  simulating {name}")
        hopper = build_hopper(params, make_controller(ctrl, psi))
        traj = simulate(hopper.system, hopper.initial_state(z, th, ph), t_end)
        s = summarize(hopper, traj)
        png = f"core_{name}.png"
        plot_trajectory(hopper, traj, out / png)
        files.append(png)
        label = ctrl if ctrl == "none" else f"{ctrl} (psi={psi})"
        table.append(f"| {name} | {label} | ({z}, {th}, {ph}) | {s['status']}: {s['message']} "
                     f"| {s['n_events']} | {s['energy_drift']:.2e} |")
    text = (
        "Parameters (every one can be changed with `--param NAME=VALUE`):\n\n"
        + "\n".join(rows)
        + "\n\nBasic runs (RK8, fixed step 5e-4 s, event times localised to 1e-13 s). The "
        "energy drift is `max|E(t)-E(0)|/|E(0)|` of the mechanical energy including the "
        "springs; it is a conservation check only for the uncontrolled run (actuators do "
        "work otherwise).\n\n"
        + "\n".join(table)
        + "\n\nThe literal paper law dropped from 3 m: at touchdown `V < V_LC*`, so "
        "`psi = -1` and eq 32 retracts the legs (`u_LC = Gamma2 zdot < 0`); the compression "
        "`z0 + u_i - z_i` is negative the instant the leg touches, it lifts off at once and "
        "touches again: the supervisor chatters at one instant and the run stops as Zeno "
        "instead of integrating the body through the floor.\n\n"
        + "\n".join(f"![{f}]({f})" for f in files)
    )
    return Section("Model and basic runs", text, files)
