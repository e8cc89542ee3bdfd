"""The cost of running a model from Python against the same run from Rust, in one script.

Both sides read the model file once, then compile and simulate it with its own
`[simulation]`, keeping every trace column in memory: `Model::simulate` in Rust
(`examples/run_timing.rs`, a release build), `phs.Model.simulate()` here. The rounds
alternate (Rust, Python, Rust, …) so that a slow moment of the machine falls on both; the
medians of all runs are compared.

    cargo build --release --example run_timing
    python phs-python/bench/overhead.py [--runs 40] [--rounds 5]

Prints one line per model: the two medians and their ratio, and for the long run also how the
time of handing its trace to Python compares with the run.
"""

import argparse
import pathlib
import statistics
import subprocess
import time

import phs

ROOT = pathlib.Path(__file__).resolve().parents[2]
RUST = ROOT / "target" / "release" / "examples" / "run_timing"
CASES = [
    ("scenario A (3000 steps, 22 columns)", ROOT / "examples" / "models" / "energy_tank_a.toml", None),
    ("mass-spring-damper, 10⁶ steps (8 columns)", ROOT / "examples" / "models" / "mass_spring_damper.toml", 1000.0),
]


def rust_runs(model: pathlib.Path, runs: int, t_end) -> list:
    args = [str(RUST), str(model), str(runs)] + ([str(t_end)] if t_end is not None else [])
    out = subprocess.run(args, check=True, capture_output=True, text=True).stdout
    return [float(line) for line in out.split()]


def python_runs(model: pathlib.Path, runs: int, t_end) -> list:
    m = phs.Model.from_file(model)
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        run = m.simulate() if t_end is None else m.simulate(t_end=t_end)
        times.append(time.perf_counter() - start)
        assert run.steps > 0
        # freed outside the timing, as the Rust side frees its run after its clock stops
        del run
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=40, help="runs per side and round (the long case: a tenth)")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    if not RUST.exists():
        raise SystemExit(f"{RUST} is missing: cargo build --release --example run_timing")
    for name, model, t_end in CASES:
        runs = args.runs if t_end is None else max(2, args.runs // 10)
        rust, py = [], []
        for _ in range(args.rounds):
            rust += rust_runs(model, runs, t_end)
            py += python_runs(model, runs, t_end)
        r, p = statistics.median(rust), statistics.median(py)
        print(f"{name}: Rust {r * 1e3:.3f} ms, Python {p * 1e3:.3f} ms, Python/Rust = {p / r:.3f} "
              f"({len(rust)} runs each, medians)")


if __name__ == "__main__":
    main()
