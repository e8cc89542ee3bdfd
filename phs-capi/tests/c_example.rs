//! The C interface from C: `examples/c/tank_controller.c` built with the system C compiler
//! against `libphs_capi` and `include/phs.h`, fed the measurements of a simulated run of
//! scenario A (the sampled-data closed loop at 1 kHz and at 100 Hz), gives that run's commands
//! bit for bit, and so does the Cartesian part on the 2-link arm; and the header declares every
//! function of the library with its parameters.

use std::path::{Path, PathBuf};
use std::process::Command;

use phs_runtime::{Budget, ClosedLoop, Connection, ControllerOptions, Part, Recording};
use phs_solvers::Method;
use phs_testkit::joins::{CARTESIAN_ON_ARM2, Joins, TANK_ON_MASS};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The directory holding `libphs_capi.so`: beside this test (`…/deps/`, where `cargo test`
/// builds it), or the profile's directory (where `cargo build` puts it).
fn library_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test's path");
    let deps = exe.parent().expect("deps/").to_path_buf();
    if deps.join("libphs_capi.so").is_file() { deps } else { deps.parent().expect("the profile").to_path_buf() }
}

/// A controller part and its plant, with the first output's name (the header's first column).
struct Case {
    joins: Joins,
    first_output: &'static str,
}

const TANK: Case = Case { joins: TANK_ON_MASS, first_output: "plant.e" };
const CARTESIAN: Case = Case { joins: CARTESIAN_ON_ARM2, first_output: "tip_x.e" };

fn record(case: &Case, rate: f64, substeps: usize) -> Recording {
    let models = root().join("examples/models");
    let part = Part::from_file_with(&models.join(case.joins.part), &[("law_rate", rate)]).unwrap();
    let plant = phs_model::Model::from_file(&models.join(case.joins.plant)).unwrap().compile().unwrap();
    let connections = Connection::all(case.joins.ports, case.joins.signals);
    let ctrl = part.controller(ControllerOptions::at(rate)).unwrap();
    let ticks = (3.0 * rate) as usize;
    let cl =
        ClosedLoop::new(&plant, &plant.initial_state(), Method::DiscreteGradient, substeps, ctrl, &connections, ticks)
            .unwrap();
    let (rec, run) = cl.run();
    run.unwrap();
    rec
}

/// Builds the C example into `dir`; panics with the compiler's message if it fails.
fn build_example(dir: &Path) -> PathBuf {
    let exe = dir.join("tank_controller");
    let lib = library_dir();
    assert!(lib.join("libphs_capi.so").is_file(), "no libphs_capi.so in {}", lib.display());
    let out = Command::new("cc")
        .arg(root().join("examples/c/tank_controller.c"))
        .arg("-I")
        .arg(root().join("phs-capi/include"))
        .arg("-L")
        .arg(&lib)
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .arg("-lphs_capi")
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-o"])
        .arg(&exe)
        .output()
        .expect("the system C compiler `cc` (CI installs it: .ci/run)");
    assert!(out.status.success(), "cc failed:\n{}", String::from_utf8_lossy(&out.stderr));
    exe
}

#[test]
fn the_c_example_gives_the_simulated_runs_commands_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let exe = build_example(dir.path());
    for (case, rate, substeps) in
        [(&TANK, 1000.0, 1), (&TANK, 100.0, 10), (&CARTESIAN, 1000.0, 1), (&CARTESIAN, 100.0, 10)]
    {
        let part = root().join("examples/models").join(case.joins.part);
        let rec = record(case, rate, substeps);
        // the measurements, each number in its shortest form that reads back to the same bits
        let inputs: String = rec
            .inputs
            .iter()
            .map(|row| row.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(",") + "\n")
            .collect();
        let file = dir.path().join(format!("inputs_{}_{rate}.csv", case.first_output));
        std::fs::write(&file, inputs).unwrap();
        let out = Command::new(&exe)
            .arg(&part)
            .arg(format!("{rate}"))
            .arg(&file)
            .arg(format!("law_rate={rate}"))
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let text = String::from_utf8(out.stdout).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap();
        assert!(header.starts_with(&format!("{},", case.first_output)), "{header}");
        for (k, want) in rec.outputs.iter().enumerate() {
            let line = lines
                .next()
                .unwrap_or_else(|| panic!("{}, {rate} Hz: the C example stopped at tick {k}", case.joins.part));
            let got: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
            assert_eq!(
                got.len(),
                want.len() + 1,
                "{}, {rate} Hz, tick {k}: the outputs and the faults",
                case.joins.part
            );
            assert_eq!(got.last(), Some(&0.0), "{}, {rate} Hz, tick {k}: faults", case.joins.part);
            for (i, (a, b)) in got.iter().zip(want).enumerate() {
                assert_eq!(
                    a.to_bits(),
                    b.to_bits(),
                    "{}, {rate} Hz, tick {k}, output {i}: {a} from C, {b} simulated",
                    case.joins.part
                );
            }
        }
        // the budget, and C's idea of its size
        let budget: Vec<&str> = lines.next().unwrap().split(',').collect();
        let b = rec.budgets.last().unwrap();
        assert_eq!(budget[0], "budget");
        assert_eq!(
            budget[2].parse::<f64>().unwrap().to_bits(),
            b.stored.to_bits(),
            "{}, {rate} Hz: stored",
            case.joins.part
        );
        assert_eq!(budget[5].parse::<u64>().unwrap(), b.ticks);
        assert_eq!(budget[6].parse::<usize>().unwrap(), std::mem::size_of::<Budget>(), "sizeof(phs_budget)");
        let tank = lines.find(|l| l.starts_with("storage,tank,")).expect("the tank's level");
        assert!(tank.split(',').nth(2).unwrap().parse::<f64>().unwrap() > 0.0, "{tank}");
    }
}

#[test]
fn a_bad_part_file_is_an_error_with_its_location_from_c() {
    let dir = tempfile::tempdir().unwrap();
    let exe = build_example(dir.path());
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "name = \"bad\"\n\n[[element]]\nname = \"m\"\ntype = \"mas\"\n").unwrap();
    let inputs = dir.path().join("inputs.csv");
    std::fs::write(&inputs, "").unwrap();
    let out = Command::new(&exe).arg(&bad).arg("1000").arg(&inputs).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.toml:5:") && err.contains("mas"), "{err}");
}

/// Each `pub unsafe extern "C" fn` of the library: its name and parameter count.
fn rust_functions() -> Vec<(String, usize)> {
    let src = std::fs::read_to_string(root().join("phs-capi/src/lib.rs")).unwrap();
    let mut out = Vec::new();
    for part in src.split("pub unsafe extern \"C\" fn ").skip(1) {
        let name = part.split('(').next().unwrap().trim().to_owned();
        let params = &part[part.find('(').unwrap() + 1..part.find(')').unwrap()];
        out.push((name, params.split(',').filter(|p| !p.trim().is_empty()).count()));
    }
    out
}

#[test]
fn the_header_declares_every_function_with_its_parameters() {
    let header = std::fs::read_to_string(root().join("phs-capi/include/phs.h")).unwrap();
    let functions = rust_functions();
    assert!(functions.len() >= 12, "{functions:?}");
    for (name, n) in &functions {
        let at = header.find(&format!("{name}(")).unwrap_or_else(|| panic!("phs.h does not declare {name}"));
        let rest = &header[at..];
        let params = &rest[rest.find('(').unwrap() + 1..rest.find(')').unwrap()];
        let count = params.split(',').filter(|p| !p.trim().is_empty()).count();
        assert_eq!(count, *n, "{name}: {count} parameters in phs.h, {n} in lib.rs");
    }
    // and declares nothing the library lacks: every `phs_controller_…(` outside comments
    let mut code = String::new();
    let mut rest = header.as_str();
    while let Some(start) = rest.find("/*") {
        code.push_str(&rest[..start]);
        rest = rest[start..].find("*/").map_or("", |end| &rest[start + end + 2..]);
    }
    code.push_str(rest);
    let mut declared = 0;
    for piece in code.split("phs_controller_").skip(1) {
        let ident: String = piece.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
        if piece[ident.len()..].starts_with('(') {
            let name = format!("phs_controller_{ident}");
            assert!(functions.iter().any(|(f, _)| *f == name), "phs.h declares {name}, which lib.rs does not define");
            declared += 1;
        }
    }
    assert_eq!(declared, functions.len(), "declarations in phs.h");
    // the fault bits agree with the runtime's
    for (c, bits) in [
        ("PHS_FAULT_NON_FINITE_INPUT 1u", phs_runtime::Faults::NON_FINITE_INPUT),
        ("PHS_FAULT_STEP_FAILED 2u", phs_runtime::Faults::STEP_FAILED),
        ("PHS_FAULT_LATCHED 4u", phs_runtime::Faults::LATCHED),
        ("PHS_FAULT_BAD_LENGTH 8u", phs_runtime::Faults::BAD_LENGTH),
        ("PHS_FAULT_NON_FINITE_OUTPUT 16u", phs_runtime::Faults::NON_FINITE_OUTPUT),
        ("PHS_FAULT_OVERDRAWN 32u", phs_runtime::Faults::OVERDRAWN),
    ] {
        assert!(header.contains(c), "phs.h: {c}");
        let value: u32 = c.split_whitespace().nth(1).unwrap().trim_end_matches('u').parse().unwrap();
        assert_eq!(value, bits.bits(), "{c}");
    }
    assert_eq!(phs_capi::PHS_FAULT_NON_FINITE_INPUT, phs_runtime::Faults::NON_FINITE_INPUT.bits());
    assert_eq!(phs_capi::PHS_FAULT_STEP_FAILED, phs_runtime::Faults::STEP_FAILED.bits());
    assert_eq!(phs_capi::PHS_FAULT_LATCHED, phs_runtime::Faults::LATCHED.bits());
    assert_eq!(phs_capi::PHS_FAULT_BAD_LENGTH, phs_runtime::Faults::BAD_LENGTH.bits());
    assert_eq!(phs_capi::PHS_FAULT_NON_FINITE_OUTPUT, phs_runtime::Faults::NON_FINITE_OUTPUT.bits());
    assert_eq!(phs_capi::PHS_FAULT_OVERDRAWN, phs_runtime::Faults::OVERDRAWN.bits());
}

/// A null `inputs` or `outputs` is `BAD_LENGTH` as a wrong length is: the outputs given are
/// zeroed and the budget's `faults` says so.
#[test]
fn a_null_array_zeroes_the_outputs_and_is_in_the_budget() {
    let path =
        std::ffi::CString::new(root().join("examples/models/parts/energy_tank_controller.toml").to_str().unwrap())
            .unwrap();
    let mut err = [0 as std::ffi::c_char; 512];
    // SAFETY: a NUL-terminated path, no parameters, a writable message buffer
    let c = unsafe {
        phs_capi::phs_controller_new(
            path.as_ptr(),
            1000.0,
            std::ptr::null(),
            std::ptr::null(),
            0,
            err.as_mut_ptr(),
            err.len(),
        )
    };
    assert!(!c.is_null());
    // SAFETY: a live handle
    let (ni, no) = unsafe { (phs_capi::phs_controller_n_inputs(c), phs_capi::phs_controller_n_outputs(c)) };
    let inputs = vec![0.0; ni];
    let mut out = vec![42.0; no];
    let mut budget = Budget::default();
    // SAFETY: a live handle, `ni` readable and `no` writable numbers, or null
    unsafe {
        assert_eq!(phs_capi::phs_controller_tick(c, inputs.as_ptr(), ni, out.as_mut_ptr(), no), 0);
        out.fill(42.0);
        assert_eq!(phs_capi::phs_controller_tick(c, std::ptr::null(), ni, out.as_mut_ptr(), no), 8);
        assert!(out.iter().all(|&v| v == 0.0), "{out:?}");
        assert_eq!(phs_capi::phs_controller_budget(c, &mut budget), 0);
        assert_eq!(budget.faults, 8);
        assert_eq!(phs_capi::phs_controller_tick(c, inputs.as_ptr(), ni, std::ptr::null_mut(), no), 8);
        assert_eq!(phs_capi::phs_controller_budget(c, &mut budget), 0);
        assert_eq!((budget.faults, budget.ticks), (8, 1));
        phs_capi::phs_controller_free(c);
    }
}

/// The C example reads its inputs strictly: a header line, a time column (a field too many), a
/// rate or a parameter that is not a number are errors that name them; a blank line is skipped.
/// Without `law_rate` the part's law is sampled at the tick's rate (as `phs replay` and Python
/// do): the same bits as `law_rate=1000` given.
#[test]
fn the_c_example_refuses_inputs_it_cannot_read_and_samples_the_law_at_the_tick_rate() {
    let dir = tempfile::tempdir().unwrap();
    let exe = build_example(dir.path());
    let part = root().join("examples/models").join(TANK.joins.part);
    let run = |inputs: &str, args: &[&str]| {
        let file = dir.path().join("inputs.csv");
        std::fs::write(&file, inputs).unwrap();
        let out = Command::new(&exe).arg(&part).arg(args[0]).arg(&file).args(&args[1..]).output().unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let good = "0,0,0.2\n\n0.01,0.00001,0.2\n";
    let (code, sampled, _) = run(good, &["1000"]);
    assert_eq!(code, Some(0));
    // the header, two ticks, the budget, the two storages
    assert_eq!(sampled.lines().count(), 1 + 2 + 1 + 2, "{sampled}");
    assert_eq!(run(good, &["1000", "law_rate=1000"]).1, sampled);
    assert_ne!(run(good, &["1000", "law_rate=0"]).1, sampled, "law_rate = 0: the continuous law");
    for (inputs, args, want) in [
        ("plant.f,plant.f.integral,x_d\n0,0,0.2\n", vec!["1000"], "inputs.csv:1:1: field 1 is not a number"),
        ("0,0,0,0.2\n", vec!["1000"], "inputs.csv:1: more than 3 fields"),
        ("0,0\n", vec!["1000"], "inputs.csv:1: 2 fields"),
        ("0,0,0.2x\n", vec!["1000"], "inputs.csv:1:5: field 3 is not a number"),
        (good, vec!["1000x"], "RATE_HZ 1000x: not a number"),
        (good, vec!["1000", "law_rate=abc"], "law_rate=abc: not a number"),
    ] {
        let (code, _, err) = run(inputs, &args);
        assert_eq!(code, Some(2), "{inputs:?} {args:?}: {err}");
        assert!(err.contains(want), "{inputs:?} {args:?}: {err}");
    }
}
