"""Scenario A of the energy-tank impedance controller (Tadele, de Vries, Stramigioli 2014), from
Python: the same model file as `cargo run --release --example energy_tank`, the same summary
lines (computed here from the trace's numpy arrays), and the paper's Fig. 3 with matplotlib when
it is installed.

    python examples/python/scenario_a.py [--plot fig3.png]
"""

import argparse
import math
import pathlib

import numpy as np

import phs

ROOT = pathlib.Path(__file__).resolve().parents[2]
MODEL = ROOT / "examples" / "models" / "energy_tank_a.toml"


def rust_e(v: float, digits: int) -> str:
    """`v` as Rust's `{:.3e}` writes it: `-2.181e-9`, not Python's `-2.181e-09`."""
    if v == 0.0:
        return f"{0.0:.{digits}f}e0"
    mantissa, exponent = f"{v:.{digits}e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def summary(run: phs.Run, mass: float) -> dict:
    """The numbers the Rust example prints, from the trace (as `phs_scenarios::paper_trace`)."""
    tr = run.trace
    t = tr["t"]
    power_limited = np.flatnonzero(tr["ctrl.law.power_limited"] > 0.5)
    energy_limited = np.flatnonzero(tr["ctrl.law.energy_limited"] > 0.5)
    h_tank = 0.5 * tr["ctrl.tank.s"] ** 2
    h_plant = 0.5 * tr["mass.p"] ** 2 / mass
    h_total = h_tank + h_plant
    return {
        "t_power_limit_first": t[power_limited[0]] if power_limited.size else None,
        "t_energy_limit_first": t[energy_limited[0]] if energy_limited.size else None,
        "max_E_tot": tr["ctrl.law.E_tot"].max(),
        "max_P_c": tr["ctrl.law.P_c"].max(),
        "max_delivered_power": (np.diff(h_plant) / np.diff(t)).max(),
        "min_k_c": tr["ctrl.law.k_c"].min(),
        "max_b": tr["ctrl.law.b"].max(),
        "gated_steps": int((tr["ctrl.driver.tank_gated"] > 0.5).sum()),
        "min_H_tank": h_tank.min(),
        "final_position_error": tr["ctrl.position.q"][-1] - tr["ctrl.law.x_d"][-1],
        "max_H_total_drift": np.abs(h_total - h_total[0]).max(),
        "max_step_residual": run.ledger.max_abs_residual,
    }


def print_summary(s: dict) -> None:
    def when(limit: str, v):
        return f"{limit} never binds" if v is None else f"{limit} binds first at {v:.3f} s"

    print(f"  {when('power limit', s['t_power_limit_first'])}, {when('energy limit', s['t_energy_limit_first'])}")
    print(
        f"  max E_tot = {s['max_E_tot']:.6f} J, max P_c = {s['max_P_c']:.6f} W, "
        f"max delivered power = {s['max_delivered_power']:.6f} W"
    )
    print(
        f"  min k_c = {s['min_k_c']:.3f} N/m, max b = {s['max_b']:.3f} N·s/m, "
        f"gated steps = {s['gated_steps']}, min H_tank = {s['min_H_tank']:.6f} J"
    )
    print(f"  final position error = {rust_e(s['final_position_error'], 3)} m")
    print(
        f"  max |H_total − H_total(0)| = {rust_e(s['max_H_total_drift'], 3)} J, "
        f"max step residual = {rust_e(s['max_step_residual'], 3)} J"
    )


def plot(run: phs.Run, path: str) -> None:
    """The paper's Fig. 3: the reference and the position, the force, the tank's energy."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure (pip install matplotlib)")
        return
    tr = run.trace
    fig, ax = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    ax[0].plot(tr["t"], tr["ctrl.law.x_d"], label="x_d (reference)")
    ax[0].plot(tr["t"], tr["ctrl.position.q"], label="x (mass)")
    ax[0].set_ylabel("position [m]")
    ax[1].plot(tr["t"], tr["ctrl.law.F_c"], label="F_c")
    ax[1].set_ylabel("force [N]")
    ax[2].plot(tr["t"], 0.5 * tr["ctrl.tank.s"] ** 2, label="H_tank")
    ax[2].set_ylabel("tank energy [J]")
    ax[2].set_xlabel("t [s]")
    for a in ax:
        a.legend(loc="best")
        a.grid(True, alpha=0.3)
    fig.suptitle("Scenario A: tracking under the energy and power limits (Tadele et al. 2014, Fig. 3)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plot", default="fig3_tracking.png", help="where to write Fig. 3 (needs matplotlib)")
    args = parser.parse_args()
    model = phs.Model.from_file(MODEL)
    run = model.simulate()
    s = run.summary
    print(f"scenario a · controller tank · {s['integrator']} · continuous · dt = {s['dt']} s")
    print_summary(summary(run, mass=1.0))
    run.assert_passive()
    print(f"audit: {'balanced and passive' if run.audit().ok else 'FAILED'}")
    if not math.isnan(s["final_time"]):
        plot(run, args.plot)


if __name__ == "__main__":
    main()
