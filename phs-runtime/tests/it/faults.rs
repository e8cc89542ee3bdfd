//! Bad input: a defined safe output and a fault flag, never a panic.

use phs_runtime::{ControllerOptions, Faults};

use crate::support::tank_part;

#[test]
fn a_non_finite_measurement_gives_a_zero_command_and_a_fault() {
    let part = tank_part(1000.0);
    let mut ctrl = part.controller(ControllerOptions::at(1000.0)).unwrap();
    let mut out = vec![0.0; part.outputs().len()];
    assert!(ctrl.tick(&[0.0, 0.0, 0.1], &mut out).is_empty());
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for slot in 0..3 {
            let mut inputs = [0.0, 0.0, 0.1];
            inputs[slot] = bad;
            out.fill(7.0);
            let faults = ctrl.tick(&inputs, &mut out);
            assert_eq!(faults, Faults::NON_FINITE_INPUT, "input {slot} = {bad}");
            assert!(out.iter().all(|&v| v == 0.0), "{out:?}");
        }
    }
    // the next good tick commands again
    let faults = ctrl.tick(&[0.0, 0.0, 0.1], &mut out);
    assert!(faults.is_empty());
    assert!(out[part.output_index("plant.e").unwrap()] < -5.0, "{out:?}");
    assert!(ctrl.budget().stored > 5.99, "{:?}", ctrl.budget());
}

#[test]
fn slices_of_the_wrong_length_do_nothing() {
    let part = tank_part(1000.0);
    let mut ctrl = part.controller(ControllerOptions::at(1000.0)).unwrap();
    let mut out = vec![1.0; part.outputs().len()];
    assert_eq!(ctrl.tick(&[0.0, 0.0], &mut out), Faults::BAD_LENGTH);
    assert_eq!(ctrl.tick(&[0.0, 0.0, 0.0], &mut out[..2]), Faults::BAD_LENGTH);
    assert_eq!(ctrl.budget().ticks, 0);
}

#[test]
fn a_failed_step_latches_until_reset() {
    let part = tank_part(1000.0);
    let mut ctrl = part.controller(ControllerOptions::at(1000.0)).unwrap();
    let mut out = vec![0.0; part.outputs().len()];
    assert!(ctrl.tick(&[0.0, 0.0, 0.1], &mut out).is_empty());
    // a displacement of 10³⁰⁰ m in a millisecond: the step's state is not finite
    let faults = ctrl.tick(&[0.0, 1e300, 0.1], &mut out);
    assert_eq!(faults, Faults::STEP_FAILED, "{:?}", ctrl.latched_error());
    assert!(out.iter().all(|&v| v == 0.0));
    let message = ctrl.latched_error().unwrap().to_string();
    assert!(!message.is_empty());
    assert_eq!(ctrl.tick(&[0.0, 0.0, 0.1], &mut out), Faults::LATCHED);
    ctrl.reset().unwrap();
    assert!(ctrl.tick(&[0.0, 0.0, 0.1], &mut out).is_empty());
    assert_eq!(ctrl.budget().ticks, 1);
}

#[test]
fn a_rate_that_is_not_a_number_is_refused() {
    let part = tank_part(1000.0);
    for rate in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = part.controller(ControllerOptions::at(rate)).unwrap_err();
        assert!(e.to_string().contains("rate"), "{e}");
    }
}

/// A measurement far out of scale: a held force of 20 N while the position jumps. A jump the
/// tank cannot pay is flagged OVERDRAWN (the gate closes within the period; the budget counts
/// what the plant got beyond what was booked); one whose step does not balance fails the tick.
#[test]
fn a_position_jump_is_overdrawn_or_a_failed_step_never_silent() {
    let part = tank_part(1000.0);
    let mut out = vec![0.0; part.outputs().len()];
    for (jump, want) in [(1e3, Faults::OVERDRAWN), (1e15, Faults::STEP_FAILED)] {
        let mut ctrl = part.controller(ControllerOptions::at(1000.0)).unwrap();
        assert!(ctrl.tick(&[0.0, 0.0, 0.2], &mut out).is_empty());
        let force = out[part.output_index("plant.e").unwrap()];
        assert!((force + 20.0).abs() < 1e-12, "{force}");
        let faults = ctrl.tick(&[0.0, jump, 0.2], &mut out);
        let b = ctrl.budget();
        assert!(faults.contains(want), "a jump of {jump} m: {faults:?}, {b:?}");
        if want == Faults::OVERDRAWN {
            // the plant got 20 N × 10³ m; the tank paid what it had
            assert!((b.unbooked + 2e4).abs() < 1e-3 * 2e4, "{b:?}");
            assert!(b.stored >= 0.0 && b.stored < 6.0, "{b:?}");
        } else {
            let message = ctrl.latched_error().unwrap().to_string();
            assert!(message.contains("does not balance"), "{message}");
        }
    }
}

/// The budget's power is the ports': the velocity PI part drives its port through a source of
/// its own, whose supply (equal and opposite) is not counted.
#[test]
fn the_budgets_power_is_through_the_ports_only() {
    let path = crate::support::models().join("parts/velocity_pi_controller.toml");
    let part = phs_runtime::Part::from_file(&path).unwrap();
    let mut ctrl = part.controller(ControllerOptions::at(1000.0)).unwrap();
    let mut out = vec![0.0; part.outputs().len()];
    assert!(ctrl.tick(&[0.0, 0.0, 1.0], &mut out).is_empty());
    let effort = out[part.output_index("plant.e").unwrap()];
    assert!(effort != 0.0, "{out:?}");
    // the port moves at 0.5 m/s over the period under the effort held
    assert!(ctrl.tick(&[0.5, 0.5e-3, 1.0], &mut out).is_empty());
    let b = ctrl.budget();
    assert!((b.last_power - effort * 0.5).abs() <= 1e-12 * effort.abs(), "{b:?}, effort {effort}");
    assert!((b.last_supplied - effort * 0.5e-3).abs() <= 1e-12 * effort.abs(), "{b:?}");
}

#[test]
fn faults_print_by_name() {
    assert_eq!(Faults::NONE.to_string(), "none");
    assert_eq!(Faults::OVERDRAWN.to_string(), "OVERDRAWN");
    assert_eq!((Faults::STEP_FAILED | Faults::LATCHED).to_string(), "STEP_FAILED | LATCHED");
    // every bit has its name, each once
    let all = Faults::ALL.iter().fold(Faults::NONE, |a, &(b, _)| a | b);
    assert_eq!(all.to_string().split(" | ").count(), Faults::ALL.len());
    assert_eq!(all.bits(), 63);
}

/// A free 1 kg mass under the held command, stepped exactly over each period (constant force),
/// its position's reading NaN at tick `glitch` (an encoder's glitch): the tank, the mass's
/// kinetic energy and the budget's `unbooked` add up to the tank's initial 6 J before, and after
/// it up to exactly the work of the force held over the glitch's period, which no reading
/// measured. The reading after the glitch starts the integral again: the change since the last
/// finite one (two periods, under two different commands) is not booked at the new command.
#[test]
fn a_glitch_of_the_position_books_nothing_it_did_not_measure() {
    let part = tank_part(1000.0);
    let (e, q) = (part.output_index("plant.e").unwrap(), 1);
    assert_eq!(part.input_index("plant.f.integral"), Some(q));
    let (period, glitch) = (1e-3, 150);
    let mut ctrl = part.controller(ControllerOptions::at(1000.0)).unwrap();
    let mut out = vec![0.0; part.outputs().len()];
    let (mut x, mut v, mut missed) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..400 {
        let mut inputs = [v, x, 0.2];
        if k == glitch {
            inputs[q] = f64::NAN;
        }
        let faults = ctrl.tick(&inputs, &mut out);
        let want = if k == glitch { Faults::NON_FINITE_INPUT } else { Faults::NONE };
        assert_eq!(faults, want, "tick {k}: {:?}", ctrl.budget());
        let b = ctrl.budget();
        let balance = b.stored + 0.5 * v * v + b.unbooked - 6.0;
        assert!((balance - missed).abs() < 1e-12, "tick {k}: off by {balance:e} J, {missed:e} J unmeasured");
        // the period to the next tick under the force the robot now holds (minus the port's)
        let x_next = x + v * period + 0.5 * -out[e] * period * period;
        if k + 1 == glitch {
            missed = -out[e] * (x_next - x);
        }
        x = x_next;
        v += -out[e] * period;
    }
    assert!(missed.abs() > 1e-4, "the glitch's period did work: {missed:e} J");
}

/// A part names what it outputs when a fault withholds its commands: the port's `safe` field
/// (a holding force against gravity, here an expression of the part's parameters) and a
/// `signal_output`'s (set from outside as `F_c.safe`); the others stay 0. A wrong length still
/// zeroes the slice it was given.
#[test]
fn a_fault_gives_the_parts_safe_outputs() {
    let path = crate::support::models().join("parts/energy_tank_controller.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let text = text.replace(
        "type = \"port\"\nvariable = \"flow\"\n",
        "type = \"port\"\nvariable = \"flow\"\nsafe = \"-m*9.81\"\n",
    );
    let mut model = phs_model::Model::from_toml(&text, "energy_tank_controller.toml").unwrap();
    model.set("m", 2.0).unwrap();
    model.set("F_c.safe", 19.62).unwrap();
    phs_runtime::sample_law_at(&mut model, 1000.0).unwrap();
    let part = phs_runtime::Part::from_model(&model).unwrap();
    let (e, f) = (part.output_index("plant.e").unwrap(), part.output_index("F_c").unwrap());
    let mut want = vec![0.0; part.outputs().len()];
    (want[e], want[f]) = (-19.62, 19.62);
    assert_eq!(part.safe_outputs(), want.as_slice());
    let mut ctrl = part.controller(ControllerOptions::at(1000.0)).unwrap();
    let mut out = vec![0.0; part.outputs().len()];
    assert!(ctrl.tick(&[0.0, 0.0, 0.1], &mut out).is_empty());
    assert_ne!(out, want);
    assert_eq!(ctrl.tick(&[f64::NAN, 0.0, 0.1], &mut out), Faults::NON_FINITE_INPUT);
    assert_eq!(out, want);
    assert_eq!(ctrl.tick(&[0.0, 1e300, 0.1], &mut out), Faults::STEP_FAILED);
    assert_eq!(out, want);
    assert_eq!(ctrl.tick(&[0.0, 0.0, 0.1], &mut out), Faults::LATCHED);
    assert_eq!(out, want);
    out.fill(7.0);
    assert_eq!(ctrl.tick(&[0.0, 0.0], &mut out), Faults::BAD_LENGTH);
    assert!(out.iter().all(|&v| v == 0.0), "{out:?}");
    // a safe value that is not a finite number is refused where it is written
    let bad = text.replace("safe = \"-m*9.81\"", "safe = nan");
    let e = phs_model::Model::from_toml(&bad, "bad.toml").and_then(|m| m.compile().map(|_| ())).unwrap_err();
    assert!(e.to_string().contains("bad.toml:51:") && e.to_string().contains("finite"), "{e}");
}
