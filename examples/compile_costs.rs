//! Building, compiling and dropping the reference chain or star, per element: the best of
//! several runs, with freed memory kept in the process (as the `compile` bench does), so that
//! two versions of the library can be compared by alternating runs on a noisy machine.
//!
//! Run: `cargo run --release --example compile_costs -- 1000000 chain 3` (size, `chain` or
//! `star`, runs; the chain has 5N − 1 elements, the star N + 3).

use std::time::Instant;

use phs::core::compile;
use phs_testkit::measure::keep_freed_memory;
use phs_testkit::reference::{chain, star};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    keep_freed_memory();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: compile_costs SIZE chain|star RUNS";
    let n: usize = args.first().ok_or(usage)?.parse()?;
    let shape = args.get(1).map(String::as_str).ok_or(usage)?;
    let runs: usize = args.get(2).ok_or(usage)?.parse()?;
    let build = |n| match shape {
        "chain" => chain(n, 1.0, 100.0, 0.5, &[]),
        _ => star(n, 1.0, 1.0),
    };
    if !matches!(shape, "chain" | "star") || runs == 0 {
        return Err(usage.into());
    }
    let (mut t_build, mut t_compile, mut t_drop) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut elements = 0;
    for _ in 0..runs {
        let t = Instant::now();
        let g = build(n)?;
        t_build = t_build.min(t.elapsed().as_secs_f64());
        elements = g.len();
        let t = Instant::now();
        let sys = compile(&g)?;
        t_compile = t_compile.min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        drop(std::hint::black_box(sys));
        t_drop = t_drop.min(t.elapsed().as_secs_f64());
    }
    let per = |t: f64| t * 1e9 / elements as f64;
    println!(
        "{shape} {n} ({elements} elements), best of {runs}: build {:.0} ns, compile {:.0} ns, drop {:.0} ns per element",
        per(t_build),
        per(t_compile),
        per(t_drop)
    );
    Ok(())
}
