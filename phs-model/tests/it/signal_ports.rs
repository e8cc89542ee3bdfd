//! Parts take and give signals: a part declares `signal_input`s and `signal_output`s; links
//! from outside reach its inputs (`ctrl.x_d`), its outputs are read as `ctrl.F_c` by links and
//! appear as trace columns; a part run on its own reads its inputs' defaults.

use phs_model::Model;

/// An impedance controller as a part: power port `plant`, signal input `x_d`, signal output
/// `F_c`; inside, a displacement sensor, an MSe actuator and the law as an expression block.
const PART: &str = include_str!("../fixtures/signal_ports_part.toml");

const PLANT: &str = include_str!("../fixtures/signal_ports_plant.toml");

fn dir(test: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("phs-signal-ports-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("impedance.toml"), PART).unwrap();
    std::fs::write(d.join("plant.toml"), PLANT).unwrap();
    d
}

#[test]
fn links_reach_into_and_out_of_a_part() {
    let d = dir("links");
    let run = Model::from_file(&d.join("plant.toml")).unwrap().simulate().unwrap();
    let col = |n: &str| run.trace.column(n).unwrap_or_else(|| panic!("no column {n}: {:?}", run.trace.names()));
    // the part's output is a trace column, equal to the inner signal it exposes
    assert_eq!(col("ctrl.F_c"), col("ctrl.law.F"));
    // and links read it: the probe doubles it
    let (f, p) = (col("ctrl.F_c"), col("probe.value"));
    assert!(f.iter().zip(&p).all(|(f, p)| *p == 2.0 * f));
    // the reference reached the law through the part's input: the mass tracks 0 → 1 m
    let x = col("ctrl.position.q");
    assert!((x[x.len() - 1] - 1.0).abs() < 1e-3, "x(3) = {}", x[x.len() - 1]);
    // the relay adds no delay: at every row, F = k (x_d − x) − b v with the instance's k = 50
    let xd = col("reference.value");
    assert_eq!(col("ctrl.x_d"), xd, "the part's input is the reference, row by row");
    assert_eq!(f[0], 50.0 * (xd[0] - x[0]));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_part_runs_alone_with_its_inputs_defaults() {
    let run = Model::from_toml(PART, "impedance.toml").unwrap().simulate().unwrap();
    // nothing feeds x_d: it reads its default 0.25; the open power port is an input at zero
    assert_eq!(run.trace.column("x_d").unwrap()[0], 0.25);
    let f = run.trace.column("F_c").unwrap();
    assert!(f.iter().all(|&f| f == 100.0 * 0.25), "held at rest: F = k·(x_d − x) = 25 N");
}

#[test]
fn unknown_signal_ports_are_located_errors() {
    let d = dir("errors");
    let text = PLANT.replace("to = \"ctrl.x_d\"", "to = \"ctrl.xd\"");
    let e = Model::from_toml(&text, &d.join("bad.toml").display().to_string()).unwrap().compile().err().unwrap();
    let msg = e.to_string();
    assert!(msg.contains("x_d"), "lists the part's signal inputs: {msg}");
    assert!(msg.contains("bad.toml:"), "{msg}");
    let text = PLANT.replace("from = \"ctrl.F_c\"", "from = \"ctrl.F\"");
    let e = Model::from_toml(&text, &d.join("bad.toml").display().to_string()).unwrap().compile().err().unwrap();
    assert!(e.to_string().contains("F_c"), "lists the part's signal outputs: {e}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn an_instance_input_that_nothing_feeds_reads_its_default() {
    let d = dir("default");
    // drop the link into ctrl.x_d: the part's input reads its default 0.25 m
    let text = PLANT.replace("[[link]]\nfrom = \"reference.value\"\nto = \"ctrl.x_d\"\n", "");
    let path = d.join("plant.toml");
    std::fs::write(&path, &text).unwrap();
    let run = Model::from_file(&path).unwrap().simulate().unwrap();
    let xd = run.trace.column("ctrl.x_d").unwrap();
    assert!(xd.iter().all(|&v| v == 0.25), "the default is read at every row");
    let x = run.trace.column("ctrl.position.q").unwrap();
    assert!((x[x.len() - 1] - 0.25).abs() < 1e-3, "the mass goes to the default target: {}", x[x.len() - 1]);
    std::fs::remove_dir_all(&d).unwrap();
}
