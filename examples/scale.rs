//! How building, compiling, parsing and stepping scale with the model's size.
//!
//! For chains (N masses, springs, dampers: 2N states) and stars (one 1-junction carrying a mass,
//! a damper and N springs: N + 1 states), from 10³ to 10⁶ elements, prints the time per element of
//! each stage, the compiler's peak working memory per element (beyond the graph it reads), the
//! most heap reading the model file holds at once per element (beyond the file's text), and
//! the bytes per state of the compiled system and of the stepper (the heap bytes each keeps,
//! counted by a global allocator). The stepper's set-up includes its first step,
//! which computes the sparse LU's numeric factors. A model file is capped at 64 MiB and 2·10⁶
//! elements: larger sizes show "–" in the model-file column (which includes compiling).
//!
//! Run: `cargo run --release --example scale` (add `-- --max 100000` for a shorter run, and
//! `--out FILE` to write the table as Markdown too; the book's table is
//! `-- --out book/src/measured/scale.md`).

use std::time::Instant;

use phs::core::compile;
use phs::model::Model;
use phs::solvers::{Method, Simulation, SimulationOptions};
use phs_testkit::measure::{CountingAllocator, live, peak, reset_peak};
use phs_testkit::reference::{chain, chain_file, star, star_file};

#[global_allocator]
static A: CountingAllocator = CountingAllocator;

/// Runs `f`; returns its value, the seconds it took and the heap bytes it kept.
fn timed<T>(f: impl FnOnce() -> T) -> (T, f64, usize) {
    let base = reset_peak();
    let t = Instant::now();
    let out = f();
    (out, t.elapsed().as_secs_f64(), live().saturating_sub(base))
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let value = |flag: &str| args.iter().position(|a| a == flag).and_then(|i| args.get(i + 1));
    let max: usize = value("--max").and_then(|s| s.parse().ok()).unwrap_or(1_000_000);
    let mut table = String::from(
        "| shape | N | states | build ns/element | compile ns/element | compile peak B/element | model file ns/element | file reading peak B/element | stepper set-up ns/state | step ns/state | compiled B/state | stepper B/state |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    print!("{table}");
    for shape in ["chain", "star"] {
        let mut n = 1_000;
        while n <= max {
            let (g, t_build, _) = timed(|| {
                if shape == "chain" { chain(n, 1.0, 100.0, 0.5, &[0.1]).unwrap() } else { star(n, 1.0, 0.1).unwrap() }
            });
            let elements = g.len();
            let (sys, t_compile, phs_bytes) = timed(|| compile(&g).unwrap());
            // the compiler's working memory at its largest, beyond the graph it reads
            let compile_peak = peak().saturating_sub(live()) + phs_bytes;
            drop(g);
            let text = if shape == "chain" { chain_file(n, 1.0, 100.0, 0.5) } else { star_file(n, 1.0, 0.1) };
            // A model file is capped at MAX_MODEL_BYTES and MAX_ELEMENTS; larger sizes skip this stage.
            let fits = text.len() <= phs::model::MAX_MODEL_BYTES as usize && elements <= phs::model::MAX_ELEMENTS;
            let t_file = fits.then(|| timed(|| Model::from_toml(&text, "scale.toml").unwrap().compile().unwrap()).1);
            // reading alone, for the most it holds at once (the parsed model included)
            let read_peak = fits.then(|| {
                let base = live();
                drop(timed(|| Model::from_toml(&text, "scale.toml").unwrap()));
                peak().saturating_sub(base)
            });
            drop(text);
            let states = sys.n_states();
            let x0 = sys.initial_state();
            let (mut sim, t_setup, stepper_bytes) = timed(|| {
                Simulation::new(
                    &sys,
                    &x0,
                    SimulationOptions {
                        decimation: usize::MAX / 2,
                        ..SimulationOptions::new(Method::DiscreteGradient, 1e-3, 1.0)
                    },
                )
                .map(|mut sim| {
                    sim.step().unwrap(); // the first step factors numerically
                    sim
                })
                .unwrap()
            });
            let steps = (20_000_000 / states).clamp(3, 2_000);
            let t = Instant::now();
            for _ in 0..steps {
                sim.step().unwrap();
            }
            let t_step = t.elapsed().as_secs_f64() / steps as f64;
            drop(sim);
            let row = format!(
                "| {shape} | {n} | {states} | {:.0} | {:.0} | {} | {} | {} | {:.0} | {:.1} | {} | {} |\n",
                t_build * 1e9 / elements as f64,
                t_compile * 1e9 / elements as f64,
                compile_peak / elements,
                t_file.map_or("–".to_string(), |t| format!("{:.0}", t * 1e9 / elements as f64)),
                read_peak.map_or("–".to_string(), |b| (b / elements).to_string()),
                t_setup * 1e9 / states as f64,
                t_step * 1e9 / states as f64,
                phs_bytes / states,
                stepper_bytes / states,
            );
            print!("{row}");
            table.push_str(&row);
            n *= 10;
        }
    }
    if let Some(path) = value("--out") {
        std::fs::write(path, table).expect("the --out file is writable");
    }
}
