#!/usr/bin/env python3
"""Turns the last criterion run of the `steps` and `compile` benches into the Markdown tables
the book includes (book/src/measured/*.md): the library against the hand-written baselines, and
the cost per element of building, compiling and reading a model file. Ratios come from one run
of each bench. Each entry is criterion's median: this virtual machine has interruptions that
pull a mean of ten samples far off, and the median of the same samples stays put.

    cargo bench --bench steps && cargo bench --bench compile && cargo bench --bench fields
    cargo bench --bench arms
    cargo bench --bench ticks        (writes target/ticks.json)
    python3 .ci/bench_tables.py
"""
import json
import pathlib
import sys

root = pathlib.Path(__file__).resolve().parent.parent
crit = root / "target" / "criterion"
out = root / "book" / "src" / "measured"


def median_ns(*parts):
    f = crit.joinpath(*parts, "new", "estimates.json")
    if not f.is_file():
        return None
    return json.loads(f.read_text())["median"]["point_estimate"]


def fmt(ns):
    for unit, scale in (("s", 1e9), ("ms", 1e6), ("µs", 1e3)):
        if ns >= scale:
            return f"{ns / scale:.3g} {unit}"
    return f"{ns:.3g} ns"


def steps():
    rows = [
        "| chain | masses | library step | hand-written step | ratio | generated step (`phs generate`) | ratio |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for group, base, label in (
        ("chain_steps", "tridiagonal_midpoint", "linear"),
        ("hardening_chain_steps", "newton_tridiagonal", "hardening"),
    ):
        for n in (1, 10, 1000, 100000, 1000000):
            lib, ref = median_ns(group, "discrete_gradient", str(n)), median_ns(group, base, str(n))
            if lib is None or ref is None:
                continue
            gen = median_ns(group, "generated", str(n))
            g = f"{fmt(gen)} | {gen / ref:.2f}×" if gen is not None else "· | ·"
            rows.append(f"| {label} | {n} | {fmt(lib)} | {fmt(ref)} | {lib / ref:.2f}× | {g} |")
    lib, ref = median_ns("scenario_a_steps", "discrete_gradient"), median_ns("scenario_a_steps", "hand_written")
    if lib is not None and ref is not None:
        rows.append(f"| scenario A's closed loop | 1 | {fmt(lib)} | {fmt(ref)} | {lib / ref:.2f}× | · | · |")
    return "\n".join(rows) + "\n"


def fields():
    rows = ["| double pendulum step | time | against the hand-written step |", "|---|---:|---:|"]
    base = median_ns("field_steps", "hand_written")
    if base is None:
        return ""
    for name, label in (
        ("hand_written", "written by hand in Rust (Gonzalez + Newton from `x`, 4×4 elimination)"),
        (
            "hand_written_library_policy",
            "the same, with the library's start and refresh (from the last rate, the matrix once a step)",
        ),
        ("rust_field", "a `Field` whose energy is Rust code"),
        ("model_file", "the model file, `H` an expression"),
    ):
        t = median_ns("field_steps", name)
        if t is not None:
            rows.append(f"| {label} | {fmt(t)} | {t / base:.2f}× |")
    return "\n".join(rows) + "\n"


def arms():
    rows = ["| step or part | time | against |", "|---|---:|---:|"]
    base = median_ns("arm_steps", "arm2_hand_written")
    lib = median_ns("arm_steps", "arm2_library")
    if base is None or lib is None:
        return ""
    rows.append(f"| 2-link arm, written by hand in Rust (closed-form M(q), Gonzalez + Newton from `x`) | {fmt(base)} | 1.00× |")
    pol = median_ns("arm_steps", "arm2_hand_written_library_policy")
    if pol is not None:
        rows.append(f"| the same, with the library's start and refresh (from the last rate, the matrix once a step) | {fmt(pol)} | {pol / base:.2f}× |")
    rows.append(f"| 2-link arm, the model file's `arm` element, `energy_columns = false` | {fmt(lib)} | {lib / base:.2f}× the hand-written step |")
    cols = median_ns("arm_steps", "arm2_library_energy_columns")
    if cols is not None:
        rows.append(f"| the same with the energy columns (the default) | {fmt(cols)} | {cols / base:.2f}× the hand-written step |")
    free = median_ns("arm_steps", "arm7_free")
    for name, label in (
        ("arm7_free", "7-DOF arm, free under gravity (a step at dt = 1 ms; `energy_columns = false`)"),
        ("arm7_free_energy_columns", "the same with the trace's energy.kinetic and energy.potential"),
        ("arm7_impedance", "7-DOF arm with a Cartesian spring and damper at its tip"),
        ("arm7_energy", "7-DOF arm: H (kinematics, M(q), Cholesky)"),
        ("arm7_gradient", "7-DOF arm: ∇H"),
        ("arm7_hessian", "7-DOF arm: ∇²H (dual numbers over the gradient, 8 lanes)"),
    ):
        t = median_ns("arm_steps", name)
        if t is not None:
            against = "" if name == "arm7_free" or free is None else f"{t / free:.2f}× the free step"
            rows.append(f"| {label} | {fmt(t)} | {against} |")
    return "\n".join(rows) + "\n"


def ticks():
    f = root / "target" / "ticks.json"
    if not f.is_file():
        return ""
    rows = ["| controller | median | p99 | p99.9 | max | ticks |", "|---|---:|---:|---:|---:|---:|"]
    labels = {
        "nothing": "nothing (two clock reads: the clock's cost)",
        # the bench names these rows `busy N`, N their multiply-adds
        "busy": "{} dependent multiply-adds (the machine's noise on a computation that long)",
        "energy_tank": "the energy-tank part (`parts/energy_tank_controller.toml`, scenario A at 1 kHz)",
        "velocity_pi": "a velocity PI of stateful blocks (`parts/velocity_pi_controller.toml`)",
        "cartesian_tank": "the Cartesian energy-tank part (`parts/cartesian_tank_controller.toml`, "
                          "the 2-link arm at 1 kHz)",
    }
    for r in json.loads(f.read_text()):
        key, _, arg = r["controller"].partition(" ")
        name = labels.get(key, r["controller"]).format(arg)
        rows.append(
            f"| {name} | {fmt(r['median_ns'])} | {fmt(r['p99_ns'])} | {fmt(r['p999_ns'])} | {fmt(r['max_ns'])} "
            f"| {r['ticks']:,} |"
        )
    return "\n".join(rows) + "\n"


def compile_costs():
    rows = [
        "| shape | N | elements | graph building | per element | one `add` each, per element "
        "| compiling | per element | model file, per element |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    # chain: v, mass, damper, spring per mass and a 0-junction per spring after the first;
    # star: the junction, the mass, the damper and N springs
    count = {"chain": lambda n: 5 * n - 1, "star": lambda n: n + 3}
    for shape in ("chain", "star"):
        for n in (1000, 10000, 100000, 1000000):
            g, c = median_ns("build", f"graph_{shape}", str(n)), median_ns("build", f"compile_{shape}", str(n))
            if g is None or c is None:
                continue
            e = count[shape](n)
            one = median_ns("build", f"graph_{shape}_add", str(n))
            one = "–" if one is None else f"{one / e:.0f} ns"
            file = median_ns("build", f"file_{shape}", str(n))
            file = "–" if file is None else f"{file / e:.0f} ns"
            rows.append(
                f"| {shape} | {n} | {e} | {fmt(g)} | {g / e:.0f} ns | {one} | {fmt(c)} | {c / e:.0f} ns | {file} |"
            )
    return "\n".join(rows) + "\n"


def main():
    out.mkdir(parents=True, exist_ok=True)
    wrote = []
    for name, text in (("steps.md", steps()), ("compile.md", compile_costs()), ("fields_steps.md", fields()), ("arms_steps.md", arms()), ("ticks.md", ticks())):
        if text.count("\n") > 2:
            (out / name).write_text(text)
            wrote.append(name)
    if not wrote:
        sys.exit("no criterion results under target/criterion: run the benches first")
    print("wrote", ", ".join(str(out / w) for w in wrote))


if __name__ == "__main__":
    main()
