//! `phs sweep`: every combination of the grids, one row per run, in parallel; shards that
//! concatenate into the same table; the Slurm and Kubernetes examples run as written.

use std::path::{Path, PathBuf};

use phs_cli::sweep::{Grid, Shard};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Runs the command in-process; (exit code, stdout, message).
fn phs(args: &[String]) -> (u8, String, String) {
    let mut out = Vec::new();
    let mut all = vec!["phs".to_owned()];
    all.extend(args.iter().cloned());
    let r = phs_cli::run(all, &mut out);
    let (code, msg) = match r {
        Ok(()) => (0, String::new()),
        Err(e) => (e.code(), e.to_string()),
    };
    (code, String::from_utf8(out).unwrap(), msg)
}

fn args(s: &str) -> Vec<String> {
    s.split_whitespace().map(str::to_owned).collect()
}

#[test]
fn grids_parse_into_computed_values() {
    assert_eq!(Grid::parse("k=0.05:0.05:0.2").unwrap().values, vec![0.05, 0.1, 0.15000000000000002, 0.2]);
    assert_eq!(Grid::parse("ctrl.E_max=1,2.5,6").unwrap().values, vec![1.0, 2.5, 6.0]);
    assert_eq!(Grid::parse("k=1:1:1").unwrap().values, vec![1.0]);
    for bad in ["k", "=1,2", "k=1:0:2", "k=2:1:1", "k=1:2", "k=a,b", "k=1:1e-300:1e300", "k=nan"] {
        assert!(Grid::parse(bad).is_err(), "{bad}");
    }
    assert_eq!(Shard::parse("2/4").unwrap().range(10), 5..7);
    for bad in ["4/4", "1", "a/2", "0/0"] {
        assert!(Shard::parse(bad).is_err(), "{bad}");
    }
}

#[test]
fn one_row_per_combination_with_metrics_that_match_a_direct_run() {
    let m = root().join("examples/models/mass_spring_damper.toml");
    let cmd = format!("sweep {} --t-end 0.5 --grid k=50,100 --grid b=1:1:3 --metric spring.q:max", m.display());
    let (code, out, msg) = phs(&args(&cmd));
    assert_eq!(code, 0, "{msg}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 7);
    assert!(lines[0].starts_with("index,k,b,status,"), "{}", lines[0]);
    assert!(lines[0].ends_with(",balanced,passive,max(spring.q)"));
    // row 4 is k = 100, b = 2 (the last grid varies fastest)
    let row4: Vec<&str> = lines[5].split(',').collect();
    assert_eq!(&row4[..4], ["4", "100.0", "2.0", "ok"]);
    // the metric is what a direct run with those values gives
    let mut model = phs_model::Model::from_file(&m).unwrap();
    model.set("k", 100.0).unwrap();
    model.set("b", 2.0).unwrap();
    let sys = model.compile().unwrap();
    let opts = phs_solvers::SimulationOptions { t_end: 0.5, ..model.simulation_options().unwrap() };
    let run = phs_solvers::simulate(&sys, &sys.initial_state(), opts).unwrap();
    let max = run.trace.column("spring.q").unwrap().into_iter().fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(row4.last().unwrap().parse::<f64>().unwrap(), max);
    // one thread or all cores: the same table
    let (_, one, _) = phs(&args(&format!("{cmd} --jobs 1")));
    let (_, two, _) = phs(&args(&format!("{cmd} --jobs 2")));
    assert_eq!(one, out);
    assert_eq!(two, out);
}

#[test]
fn shards_concatenate_into_the_whole_table() {
    let m = root().join("examples/models/mass_spring_damper.toml");
    let cmd = format!("sweep {} --t-end 0.2 --grid k=10:10:70 --grid b=1,2", m.display());
    let (_, whole, _) = phs(&args(&cmd));
    for n in [1, 3, 5] {
        let joined: String = (0..n).map(|i| phs(&args(&format!("{cmd} --shard {i}/{n}"))).1).collect();
        assert_eq!(joined, whole, "{n} shards");
    }
}

#[test]
fn failures_and_typos() {
    let m = root().join("examples/models/mass_spring_damper.toml");
    let m = m.display();
    // a typo in a grid or a metric fails before any run
    let (code, _, msg) = phs(&args(&format!("sweep {m} --grid kk=1,2")));
    assert_eq!(code, 2);
    assert!(msg.contains("--grid kk") && msg.contains("did you mean 'k'"), "{msg}");
    let (code, _, msg) = phs(&args(&format!("sweep {m} --grid k=1,2 --metric spring.x:max")));
    assert_eq!(code, 2);
    assert!(msg.contains("no column 'spring.x'"), "{msg}");
    // a run whose audit fails is reported with its index, and the table is still written
    let (code, out, msg) = phs(&args(&format!("sweep {m} --t-end 1 --integrator euler --dt 0.01 --grid k=100,200")));
    assert_eq!(code, 1, "{msg}");
    assert!(msg.contains("2 of 2 runs"), "{msg}");
    assert_eq!(out.lines().count(), 3);
    assert!(out.lines().nth(1).unwrap().contains(",false,"), "{out}");
}

/// The `phs sweep …` command line of an example file, with `vars` substituted.
fn command_of(file: &Path, vars: &[(&str, String)]) -> Vec<String> {
    let text = std::fs::read_to_string(file).unwrap();
    let line = text.lines().map(str::trim).find_map(|l| l.strip_prefix("- phs sweep").or(l.strip_prefix("phs sweep")));
    let mut line = format!("sweep{}", line.expect("a phs sweep line"));
    for (k, v) in vars {
        line = line.replace(&format!("${{{k}:-0}}"), v).replace(&format!("${k}"), v);
    }
    // the examples run from the repository's root; a test runs in this crate's directory
    let at_root =
        |w: &str| if w.starts_with("examples/") { root().join(w).display().to_string() } else { w.to_owned() };
    line.split_whitespace().map(|w| at_root(w.trim_matches('"'))).collect()
}

#[test]
fn the_cluster_examples_run_as_written() {
    let dir = std::env::temp_dir().join(format!("phs-sweep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let whole = {
        let mut cmd = command_of(&root().join("examples/sweep/slurm.sh"), &[]);
        let k = cmd.iter().position(|w| w == "--shard").unwrap();
        cmd.drain(k..);
        phs(&cmd).1
    };
    assert_eq!(whole.lines().count(), 1 + 5 * 3);
    for (file, n) in [("slurm.sh", 4), ("indexed-job.yaml", 4)] {
        let mut joined = String::new();
        for i in 0..n {
            let out = dir.join(format!("runs-{i}.csv"));
            let vars = [
                ("SLURM_ARRAY_TASK_ID", i.to_string()),
                ("SLURM_ARRAY_TASK_COUNT", n.to_string()),
                ("SLURM_CPUS_PER_TASK", "1".to_owned()),
                ("JOB_COMPLETION_INDEX", i.to_string()),
            ];
            let mut cmd = command_of(&root().join("examples/sweep").join(file), &vars);
            let o = cmd.iter().position(|w| w == "--out").unwrap();
            cmd[o + 1] = out.display().to_string();
            let (code, _, msg) = phs(&cmd);
            assert_eq!(code, 0, "{file} shard {i}: {msg}");
            joined.push_str(&std::fs::read_to_string(&out).unwrap());
        }
        assert_eq!(joined, whole, "{file}: the shards concatenate into the whole table");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn one_parameter_in_two_grids_is_an_error_and_jobs_are_capped() {
    let m = root().join("examples/models/mass_spring_damper.toml");
    let (code, _, msg) = phs(&args(&format!("sweep {} --grid k=1,2 --grid k=3", m.display())));
    assert_eq!(code, 2, "{msg}");
    assert!(msg.contains("--grid k: the parameter has two grids"), "{msg}");
    // a 3-run grid with a hundred thousand jobs starts no more threads than runs (or cores)
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    assert_eq!(phs_cli::sweep::worker_count(100_000, 3), 3.min(cores));
    assert_eq!(phs_cli::sweep::worker_count(0, 1000), cores);
    assert_eq!(phs_cli::sweep::worker_count(5, 0), 1);
    let (code, out, msg) = phs(&args(&format!("sweep {} --grid k=1,2,3 --t-end 0.1 --jobs 100000", m.display())));
    assert_eq!(code, 0, "{msg}");
    assert_eq!(out.lines().count(), 4);
    // and says so, on standard error
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_phs"))
        .args(args(&format!("sweep {} --grid k=1,2,3 --t-end 0.1 --jobs 100000", m.display())))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    let want = format!("warning: --jobs 100000 capped at {} ({cores} cores, 3 runs)", 3.min(cores));
    assert!(run.status.success() && err.contains(&want), "{err}");
}

/// A sweep stopped by SIGTERM (or Ctrl-C) ends at once and keeps, at its --out path, the rows
/// it finished: the signal is sent once the first row is in the file, whatever the machine's
/// speed, and the sweep is far too long to finish by itself.
#[test]
fn a_terminated_sweep_stops_and_keeps_its_rows() {
    let dir = std::env::temp_dir().join(format!("phs-sweep-term-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("rows.csv");
    let m = root().join("examples/models/mass_spring_damper.toml");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_phs"))
        .args(["sweep", m.to_str().unwrap(), "--grid", "k=1:1:2000", "--t-end", "20", "--jobs", "2", "--out"])
        .arg(&out)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // the rows stream into the output's temporary file beside it until the sweep ends
    let rows_so_far = || -> usize {
        std::fs::read_dir(&dir)
            .into_iter()
            .flatten()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().ends_with(".part"))
            .map(|e| std::fs::read_to_string(e.path()).map_or(0, |t| t.lines().count()))
            .sum()
    };
    let first_row = std::time::Instant::now();
    while rows_so_far() < 2 {
        assert!(first_row.elapsed().as_secs() < 600, "no row after 10 minutes");
        std::thread::sleep(std::time::Duration::from_millis(50));
        assert!(child.try_wait().unwrap().is_none(), "the sweep ended by itself");
    }
    let st = std::process::Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    assert!(st.success());
    let status = child.wait().unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(err.contains("interrupted") && err.contains("rows.csv"), "{err}");
    let table = std::fs::read_to_string(&out).unwrap();
    assert!(table.starts_with("index,k,status") && table.lines().count() >= 2, "{table}");
    assert!(table.lines().count() < 2001, "it stopped early");
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".part"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}
