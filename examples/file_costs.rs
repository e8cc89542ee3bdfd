//! Reading the reference chain's or star's model file, per element and stage: the `toml`
//! crate's document of the whole text alone, reading it into a model (`Model::from_toml`),
//! building the graph from the model, and freeing the model; the best of several runs. Also
//! the most heap each reading holds at once, per element (beyond the text).
//!
//! With `keep` as the last argument freed memory stays in the process (as the `compile` bench
//! keeps it); without, glibc hands large blocks back to the kernel when they are freed, and
//! each run touches fresh pages, as a process that reads one file does.
//!
//! Run: `cargo run --release --example file_costs -- chain 5` (`chain` or `star`, runs, then
//! optionally `keep`); sizes 10³, 10⁴ and 10⁵ (the chain has 5N − 1 elements, the star N + 3).

use std::time::Instant;

use phs::model::Model;
use phs_testkit::measure::{CountingAllocator, keep_freed_memory, peak, reset_peak};
use phs_testkit::reference::{chain_file, star_file};

#[global_allocator]
static A: CountingAllocator = CountingAllocator;

/// The least of `runs` timings of `f` (seconds), and the most heap it held at once.
fn best(runs: usize, mut f: impl FnMut() -> f64) -> (f64, usize) {
    let mut t = f64::INFINITY;
    let base = reset_peak();
    for _ in 0..runs {
        t = t.min(f());
    }
    (t, peak().saturating_sub(base))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: file_costs chain|star RUNS [keep]";
    let shape = args.first().ok_or(usage)?.as_str();
    let runs: usize = args.get(1).ok_or(usage)?.parse()?;
    if args.get(2).map(String::as_str) == Some("keep") {
        keep_freed_memory();
    }
    println!("{shape}: ns per element (best of {runs}); peak heap bytes per element");
    println!(
        "{:>7} {:>9} | {:>9} {:>6} | {:>9} {:>6} | {:>6} {:>6}",
        "N", "elements", "document", "peak", "reading", "peak", "graph", "free"
    );
    for n in [1_000, 10_000, 100_000] {
        let text = match shape {
            "chain" => chain_file(n, 1.0, 100.0, 0.5),
            "star" => star_file(n, 1.0, 1.0),
            _ => return Err(usage.into()),
        };
        let elements = if shape == "chain" { 5 * n - 1 } else { n + 3 };
        let (document, document_peak) = best(runs, || {
            let t = Instant::now();
            drop(std::hint::black_box(toml::de::DeTable::parse(&text)));
            t.elapsed().as_secs_f64()
        });
        let (reading, reading_peak) = best(runs, || {
            let t = Instant::now();
            let m = Model::from_toml(&text, "file.toml").expect("a valid file");
            let s = t.elapsed().as_secs_f64();
            drop(m);
            s
        });
        let model = Model::from_toml(&text, "file.toml")?;
        let (graph, _) = best(runs, || {
            let t = Instant::now();
            let g = model.graph().expect("a valid graph");
            let s = t.elapsed().as_secs_f64();
            drop(g);
            s
        });
        drop(model);
        let (free, _) = best(runs, || {
            let m = Model::from_toml(&text, "file.toml").expect("a valid file");
            let t = Instant::now();
            drop(m);
            t.elapsed().as_secs_f64()
        });
        let ns = |s: f64| s * 1e9 / elements as f64;
        println!(
            "{n:>7} {elements:>9} | {:>9.0} {:>6} | {:>9.0} {:>6} | {:>6.0} {:>6.0}",
            ns(document),
            document_peak / elements,
            ns(reading),
            reading_peak / elements,
            ns(graph),
            ns(free)
        );
    }
    Ok(())
}
