//! # The C interface of `phs-runtime`
//!
//! A small C ABI over [`phs_runtime::Controller`], declared in `include/phs.h` (written by hand;
//! a test checks that every function here is declared there with its parameters, and that the
//! fault bits agree):
//!
//! ```c
//! char err[512];
//! phs_controller *c = phs_controller_new("energy_tank_controller.toml", 1000.0,
//!                                        names, values, n_params, err, sizeof err);
//! double in[3], out[8];
//! uint32_t faults = phs_controller_tick(c, in, 3, out, 8);   /* every period */
//! phs_budget b; phs_controller_budget(c, &b);                /* the energy budget */
//! phs_controller_free(c);
//! ```
//!
//! Every function takes null pointers and wrong lengths as errors (a return code, a fault bit
//! or a null handle), never as undefined behaviour, and catches any panic before it reaches C.
//! A controller is not thread-safe: one thread ticks it (as a real-time loop does).
//!
//! The only `unsafe` code of the workspace's libraries besides the test kit's allocator is
//! here: reading C strings and arrays by pointer, and taking the handle back in
//! [`phs_controller_free`]. Each block says why it is sound.

use std::ffi::{CStr, CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

use phs_runtime::{Budget, Controller, ControllerOptions};

/// A fault bit: an input was NaN or infinite (outputs zero this tick).
pub const PHS_FAULT_NON_FINITE_INPUT: u32 = 1;
/// A fault bit: the step failed; latched until `phs_controller_reset`.
pub const PHS_FAULT_STEP_FAILED: u32 = 2;
/// A fault bit: a fault latched earlier (outputs zero).
pub const PHS_FAULT_LATCHED: u32 = 4;
/// A fault bit: a null pointer or a wrong length (nothing done).
pub const PHS_FAULT_BAD_LENGTH: u32 = 8;
/// A fault bit: an output came out non-finite (outputs zero this tick).
pub const PHS_FAULT_NON_FINITE_OUTPUT: u32 = 16;
/// A fault bit: the held command did more work than the step could book (outputs kept).
pub const PHS_FAULT_OVERDRAWN: u32 = 32;

/// The budget as C sees it: `phs_budget` in `phs.h`, field for field [`Budget`].
pub type PhsBudget = Budget;

/// A controller with its channels' names as C strings.
pub struct PhsController {
    /// `None` once a panic (there is none to expect) left it unusable
    controller: Option<Controller>,
    inputs: Vec<CString>,
    outputs: Vec<CString>,
    storages: Vec<CString>,
}

/// Writes `message` into the caller's buffer `buf` of `len` bytes (NUL-terminated, cut to
/// fit); nothing when `buf` is null or `len` is 0.
///
/// # Safety
///
/// `buf` has `len` writable bytes or is null.
unsafe fn write_message(message: &str, buf: *mut c_char, len: usize) {
    if buf.is_null() || len == 0 {
        return;
    }
    let bytes = message.as_bytes();
    let n = bytes.len().min(len - 1);
    // SAFETY: the caller promises `len` writable bytes at `buf`; `n + 1 <= len`
    let out = unsafe { std::slice::from_raw_parts_mut(buf.cast::<u8>(), len) };
    out[..n].copy_from_slice(&bytes[..n]);
    out[n] = 0;
}

/// A C string's text; `None` for null or invalid UTF-8.
///
/// # Safety
///
/// `s` is a NUL-terminated string alive for `'s`, or null.
unsafe fn text<'s>(s: *const c_char) -> Option<&'s str> {
    if s.is_null() {
        return None;
    }
    // SAFETY: the caller promises a NUL-terminated string at `s`, alive during the call
    unsafe { CStr::from_ptr(s) }.to_str().ok()
}

fn names(v: Vec<&str>) -> Vec<CString> {
    // a name with an interior NUL cannot come from a model file (TOML strings are names)
    v.into_iter().map(|s| CString::new(s).unwrap_or_default()).collect()
}

fn create(path: &str, rate: f64, params: &[(&str, f64)]) -> Result<Box<PhsController>, String> {
    let controller =
        Controller::from_file_with(Path::new(path), params, ControllerOptions::at(rate)).map_err(|e| e.to_string())?;
    let part = controller.part();
    let (inputs, outputs, storages) = (names(part.input_names()), names(part.output_names()), names(part.storages()));
    Ok(Box::new(PhsController { controller: Some(controller), inputs, outputs, storages }))
}

/// Creates a controller from the part file at `path`, ticking at `rate_hz`, with `n_params`
/// parameters set first (`param_names[i] = param_values[i]`; both may be null when
/// `n_params` is 0). Returns null on failure, with the message (the file, line and column of
/// a bad model) in `error` (`error_len` bytes, NUL-terminated; may be null).
///
/// # Safety
///
/// `path` and each of `param_names[..n_params]` are NUL-terminated strings;
/// `param_values` has `n_params` numbers; `error` has `error_len` writable bytes (or is null).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn phs_controller_new(
    path: *const c_char,
    rate_hz: f64,
    param_names: *const *const c_char,
    param_values: *const f64,
    n_params: usize,
    error: *mut c_char,
    error_len: usize,
) -> *mut PhsController {
    let result = catch_unwind(|| {
        // SAFETY: the caller's promise for `path`
        let path = unsafe { text(path) }.ok_or("path: a null pointer or not UTF-8")?;
        let mut params = Vec::with_capacity(n_params);
        if n_params > 0 {
            if param_names.is_null() || param_values.is_null() {
                return Err("param_names or param_values: a null pointer with n_params > 0".to_owned());
            }
            // SAFETY: the caller promises `n_params` entries in both arrays
            let (ns, vs) = unsafe {
                (std::slice::from_raw_parts(param_names, n_params), std::slice::from_raw_parts(param_values, n_params))
            };
            for (k, (&n, &v)) in ns.iter().zip(vs).enumerate() {
                // SAFETY: the caller's promise for each name
                params.push((unsafe { text(n) }.ok_or(format!("param_names[{k}]: a null pointer or not UTF-8"))?, v));
            }
        }
        create(path, rate_hz, &params)
    });
    match result {
        Ok(Ok(c)) => Box::into_raw(c),
        Ok(Err(m)) => {
            // SAFETY: the caller's promise for `error`
            unsafe { write_message(&m, error, error_len) };
            std::ptr::null_mut()
        }
        Err(_) => {
            // SAFETY: the caller's promise for `error`
            unsafe { write_message("internal error: a panic was caught", error, error_len) };
            std::ptr::null_mut()
        }
    }
}

/// Destroys a controller (null: nothing).
///
/// # Safety
///
/// `c` came from [`phs_controller_new`] and is not used again.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn phs_controller_free(c: *mut PhsController) {
    if !c.is_null() {
        // SAFETY: `c` came from `Box::into_raw` in `phs_controller_new`, given back once
        drop(unsafe { Box::from_raw(c) });
    }
}

/// The controller behind a handle; `None` for null.
///
/// # Safety
///
/// `c` is a live handle from [`phs_controller_new`], or null.
unsafe fn handle<'c>(c: *const PhsController) -> Option<&'c PhsController> {
    // SAFETY: the caller promises a live handle from `phs_controller_new` (or null)
    unsafe { c.as_ref() }
}

/// The number of inputs `phs_controller_tick` takes (0 for null).
///
/// # Safety
///
/// `c` is a live handle or null.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn phs_controller_n_inputs(c: *const PhsController) -> usize {
    unsafe { handle(c) }.map_or(0, |c| c.inputs.len())
}

/// The number of outputs `phs_controller_tick` writes (0 for null).
///
/// # Safety
///
/// `c` is a live handle or null.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn phs_controller_n_outputs(c: *const PhsController) -> usize {
    unsafe { handle(c) }.map_or(0, |c| c.outputs.len())
}

/// Input `i`'s name (`plant.f`, `plant.f.integral`, `x_d`), valid while the controller lives;
/// null past the last or for a null handle.
///
/// # Safety
///
/// `c` is a live handle or null.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn phs_controller_input_name(c: *const PhsController, i: usize) -> *const c_char {
    unsafe { handle(c) }.and_then(|c| c.inputs.get(i)).map_or(std::ptr::null(), |s| s.as_ptr())
}

/// Output `i`'s name (`plant.e`, `E_tot`, …), valid while the controller lives; null past the
/// last or for a null handle.
///
/// # Safety
///
/// `c` is a live handle or null.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn phs_controller_output_name(c: *const PhsController, i: usize) -> *const c_char {
    unsafe { handle(c) }.and_then(|c| c.outputs.get(i)).map_or(std::ptr::null(), |s| s.as_ptr())
}

/// The number of storages whose energies `phs_controller_storage_energy` reads.
///
/// # Safety
///
/// `c` is a live handle or null.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn phs_controller_n_storages(c: *const PhsController) -> usize {
    unsafe { handle(c) }.map_or(0, |c| c.storages.len())
}

/// Storage `i`'s name (`tank`), valid while the controller lives; null past the last.
///
/// # Safety
///
/// `c` is a live handle or null.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn phs_controller_storage_name(c: *const PhsController, i: usize) -> *const c_char {
    unsafe { handle(c) }.and_then(|c| c.storages.get(i)).map_or(std::ptr::null(), |s| s.as_ptr())
}

/// The energy in storage `i` now (J: the tank's level); NaN past the last or for null.
///
/// # Safety
///
/// `c` is a live handle or null.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn phs_controller_storage_energy(c: *const PhsController, i: usize) -> f64 {
    unsafe { handle(c) }.and_then(|c| c.controller.as_ref()).map_or(f64::NAN, |ctrl| ctrl.storage_energy(i))
}

/// The value output `i` takes when a fault withholds the commands (its port's or
/// `signal_output`'s `safe` field, 0 by default); NaN past the last or for null.
///
/// # Safety
///
/// `c` is a live handle or null.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn phs_controller_safe_output(c: *const PhsController, i: usize) -> f64 {
    unsafe { handle(c) }
        .and_then(|c| c.controller.as_ref())
        .and_then(|ctrl| ctrl.part().safe_outputs().get(i).copied())
        .unwrap_or(f64::NAN)
}

/// One tick (see `phs_runtime::Controller::tick`): `inputs` has `n_inputs` numbers in the order
/// of `phs_controller_input_name`, `outputs` room for `n_outputs`. Returns the fault bits
/// (0: none; `PHS_FAULT_BAD_LENGTH` for a null pointer or a wrong length).
///
/// # Safety
///
/// `c` is a live handle or null; `inputs` has `n_inputs` readable numbers and `outputs`
/// `n_outputs` writable ones (or they are null).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn phs_controller_tick(
    c: *mut PhsController,
    inputs: *const f64,
    n_inputs: usize,
    outputs: *mut f64,
    n_outputs: usize,
) -> u32 {
    // SAFETY: the caller promises a live handle (or null), used by this thread alone
    let Some(c) = (unsafe { c.as_mut() }) else { return PHS_FAULT_BAD_LENGTH };
    // a null array is an empty one, which no controller has (a part has inputs and outputs):
    // the tick is BAD_LENGTH as for a wrong length, zeroes the outputs it was given and says so
    // in the budget
    let inputs: &[f64] = if inputs.is_null() {
        &[]
    } else {
        // SAFETY: the caller promises `n_inputs` readable numbers
        unsafe { std::slice::from_raw_parts(inputs, n_inputs) }
    };
    let outputs: &mut [f64] = if outputs.is_null() {
        &mut []
    } else {
        // SAFETY: the caller promises `n_outputs` writable numbers
        unsafe { std::slice::from_raw_parts_mut(outputs, n_outputs) }
    };
    let Some(ctrl) = c.controller.as_mut() else { return PHS_FAULT_LATCHED };
    catch_unwind(AssertUnwindSafe(|| ctrl.tick(inputs, outputs).bits())).unwrap_or_else(|_| {
        // a panic (there is none to expect) leaves the controller unusable: latched
        c.controller = None;
        PHS_FAULT_STEP_FAILED | PHS_FAULT_LATCHED
    })
}

/// Writes the energy budget after the last tick into `out`. Returns 0, or -1 for a null
/// pointer.
///
/// # Safety
///
/// `c` is a live handle or null; `out` points to a writable `phs_budget` or is null.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn phs_controller_budget(c: *const PhsController, out: *mut PhsBudget) -> i32 {
    let Some(ctrl) = unsafe { handle(c) }.and_then(|c| c.controller.as_ref()) else { return -1 };
    // SAFETY: the caller promises a writable `phs_budget` at `out` (or null)
    match unsafe { out.as_mut() } {
        Some(o) => {
            *o = ctrl.budget();
            0
        }
        None => -1,
    }
}

/// The message of the error that latched `PHS_FAULT_STEP_FAILED` into `buf` (`len` bytes,
/// NUL-terminated, cut to fit). Returns its length in bytes (0: no error latched).
///
/// # Safety
///
/// `c` is a live handle or null; `buf` has `len` writable bytes or is null.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn phs_controller_last_error(c: *const PhsController, buf: *mut c_char, len: usize) -> usize {
    let Some(e) = unsafe { handle(c) }.and_then(|c| c.controller.as_ref()).and_then(|c| c.latched_error()) else {
        return 0;
    };
    let m = e.to_string();
    // SAFETY: the caller's promise for `buf`
    unsafe { write_message(&m, buf, len) };
    m.len()
}

/// Starts again from the part's initial state with the faults cleared (allocates: not for the
/// loop). Returns 0, or -1 (the message in `error`).
///
/// # Safety
///
/// `c` is a live handle or null; `error` has `error_len` writable bytes or is null.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn phs_controller_reset(c: *mut PhsController, error: *mut c_char, error_len: usize) -> i32 {
    // SAFETY: the caller promises a live handle (or null)
    let Some(c) = (unsafe { c.as_mut() }) else {
        // SAFETY: the caller's promise for `error`
        unsafe { write_message("c: a null pointer", error, error_len) };
        return -1;
    };
    let Some(ctrl) = c.controller.as_mut() else {
        // SAFETY: the caller's promise for `error`
        unsafe { write_message("the controller panicked earlier and cannot be reset", error, error_len) };
        return -1;
    };
    match ctrl.reset() {
        Ok(()) => 0,
        Err(e) => {
            // SAFETY: the caller's promise for `error`
            unsafe { write_message(&e.to_string(), error, error_len) };
            -1
        }
    }
}
