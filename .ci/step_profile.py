#!/usr/bin/env python3
"""Where a small model's step goes: instructions a step by part of the library, counted by
callgrind (valgrind) on `examples/step_profile.rs`.

Each case runs twice, with STEPS and 6·STEPS steps; the difference, divided by the extra steps,
is the cost of a step without the set-up (compile, allocation, the first factorization).
The library's instructions are attributed to the part of the library whose source file they
were written in (inlined code included), the standard library's and the C library's to the
part whose function they ran in. Instruction counts do not
depend on the machine's load, so the table is the same on every run of the same build; time
is another matter (the `steps` and `ticks` benches measure it).

    python3 .ci/step_profile.py                 # prints the table
    python3 .ci/step_profile.py --out FILE.md   # and writes it (the book's is
                                                # book/src/measured/step_profile.md)

Needs valgrind (Debian: `apt-get install valgrind`). Builds into target/profile (release with
line tables), so that the normal release build is left as it is.
"""
import argparse
import os
import pathlib
import re
import subprocess
import sys

root = pathlib.Path(__file__).resolve().parent.parent
target = root / "target" / "profile"

CASES = [
    ("linear1", "chain of 1 mass, linear", 4000),
    ("linear10", "chain of 10 masses, linear", 2000),
    ("hardening1", "chain of 1 mass, hardening", 2000),
    ("hardening10", "chain of 10 masses, hardening", 1000),
    ("scenario_a", "scenario A's closed loop", 500),
    ("scenario_a_recorded", "scenario A, every row in a trace", 500),
    ("tick", "the tank part's tick (runtime, 1 kHz)", 500),
    ("cartesian_tick", "the Cartesian tank part's tick (the 2-link arm, 1 kHz)", 500),
]

# (part, patterns on the source file, patterns on the function's path): the library's own lines
# go by the file they are written in (inlined code included: a block's evaluation inlined into
# the system's update is the blocks' time), the standard library's and the C library's by the
# function they ran in
PARTS = [
    ("signal blocks",
     [r"phs-core/src/system/block_eval\.rs", r"phs-core/src/signal\.rs", r"phs-elements/src/(blocks|stateful|profile)",
      r"phs-elements/src/controllers/", r"phs-elements/src/expression/(block|eval)\.rs", r"phs-elements/src/signal"],
     [r"block_eval::", r"as phs_core::signal::SignalBlock>", r"phs_elements::controllers::",
      r"phs_elements::stateful::", r"phs_elements::profile::", r"phs_elements::expression::block::"]),
    ("Newton matrix, factor, solve",
     [r"phs-core/src/linalg\.rs", r"phs-solvers/src/(linear|banded|newton)\.rs", r"phs-core/src/system/(jacobian|loops)\.rs"],
     [r"phs_core::linalg::", r"phs_solvers::linear::", r"phs_solvers::banded::", r"phs_solvers::newton::",
      r"system::jacobian::"]),
    ("evaluation: ∇H, structure, flow",
     [r"phs-core/src/", r"phs-elements/src/", r"phs-solvers/src/gradient\.rs"],
     [r"phs_core::", r"phs_elements::", r"phs_solvers::gradient::"]),
    ("integrator: residual, Newton loop", [r"phs-solvers/src/stepper/"], [r"phs_solvers::stepper::"]),
    ("ledger", [r"phs-solvers/src/(ledger/|sums\.rs)"], [r"phs_solvers::ledger::", r"phs_solvers::sums::"]),
    ("sink", [r"phs-solvers/src/(trace|output)\.rs"], [r"phs_solvers::trace::", r"phs_solvers::output::"]),
    ("loop: schedule, samples, commit; the runtime's tick",
     [r"phs-solvers/src/(simulation|clock)", r"phs-runtime/src/"],
     [r"phs_solvers::simulation", r"phs_solvers::clock::", r"phs_runtime::"]),
    ("copies (memcpy, memset)", [], [r"__mem(cpy|set|move)"]),
]
OTHER = "other"
LINE = re.compile(r"\s*([\d,]+) \(\s*[\d.]+%\)\s+(\S+?):(\S.*?)( \[.*)?$")


def build():
    env = dict(os.environ, CARGO_PROFILE_RELEASE_DEBUG="line-tables-only")
    subprocess.run(["cargo", "build", "--release", "--example", "step_profile", "--target-dir", str(target)],
                   cwd=root, env=env, check=True)
    return target / "release" / "examples" / "step_profile"


def self_costs(binary, case, steps):
    """Instructions by (source file, function), self cost, for one run."""
    out = target / f"callgrind.{case}.{steps}"
    env = dict(os.environ, RUST_BACKTRACE="0")
    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(binary), case, str(steps)],
                   cwd=root, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    # --auto=no: without it the report also lists annotated source lines, and a line that
    # reads like `file:function` (`BlockSource::State(i) => x[i]`) would be counted again
    text = subprocess.run(["callgrind_annotate", "--inclusive=no", "--threshold=100", "--auto=no", str(out)],
                          capture_output=True, text=True, check=True).stdout
    costs = {}
    for line in text.splitlines():
        m = LINE.match(line)
        if not m or m.group(2) == "PROGRAM":
            continue
        key = (m.group(2), m.group(3))
        costs[key] = costs.get(key, 0) + int(m.group(1).replace(",", ""))
    out.unlink()
    return costs


def part_of(key):
    file, function = key
    ours = re.match(r"(/work/[^/]+/|\./)?(phs-[a-z]+/src/.*)", file)
    for part, files, functions in PARTS:
        if ours and any(re.search(p, ours.group(2)) for p in files):
            return part
        if not ours and any(re.search(p, function) for p in functions):
            return part
    return OTHER


def profile(binary, case, steps):
    """Instructions a step by part, from the runs of `steps` and `6·steps` steps."""
    a, b = self_costs(binary, case, steps), self_costs(binary, case, 6 * steps)
    parts = {}
    for key in set(a) | set(b):
        part = part_of(key)
        parts[part] = parts.get(part, 0) + b.get(key, 0) - a.get(key, 0)
    return {p: v / (5 * steps) for p, v in parts.items()}


def table(rows):
    names = [p for p, _, _ in PARTS] + [OTHER]
    head = "| part | " + " | ".join(label for _, label, _ in CASES) + " |"
    lines = [head, "|---|" + "---:|" * len(CASES)]
    totals = [sum(r.values()) for r in rows]
    lines.append("| **instructions a step** | " + " | ".join(f"**{t:,.0f}**" for t in totals) + " |")
    for name in names:
        cells = []
        for r, t in zip(rows, totals):
            v = max(r.get(name, 0.0), 0.0)
            cells.append("·" if v < 0.5 else f"{v:,.0f} ({100 * v / t:.0f}%)")
        if any(c != "·" for c in cells):
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=pathlib.Path, help="also write the table here")
    args = ap.parse_args()
    binary = build()
    rows = []
    for case, label, steps in CASES:
        print(f"{label} ...", file=sys.stderr)
        rows.append(profile(binary, case, steps))
    t = table(rows)
    print(t, end="")
    if args.out:
        args.out.write_text(t)


if __name__ == "__main__":
    main()
