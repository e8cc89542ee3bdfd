/*
 * phs.h: the C interface of phs-runtime (a phs part run as a controller at a fixed rate).
 *
 * Link with libphs_capi (cargo build --release -p phs-capi: target/release/libphs_capi.so).
 * A controller is ticked by one thread; nothing in a tick allocates, locks or blocks (but
 * the tick whose step fails, which keeps its error's message once). Every function takes a
 * null pointer, or a length other than the controller's, as an error, never as undefined
 * behaviour; a length that is larger than the array it comes with is, as for any C function
 * taking a pointer and a length, the caller's to avoid.
 *
 * One tick at t_k = k / rate: inputs, in the order of phs_controller_input_name, are each
 * power port's variable now and its integral since the start ("plant.f", the velocity, and
 * "plant.f.integral", the position from the encoders), then the signal inputs ("x_d");
 * outputs, in the order of phs_controller_output_name, are each port's conjugate variable to
 * hold over the coming period ("plant.e", the force, + into the controller: apply minus it
 * to the robot), then the part's signal outputs ("E_tot", "P_c", ...: the energy-tank part's
 * F_c has the robot's sign, u is the transformer's ratio -F_c/s, not a force).
 *
 * The integral is used through its changes only: the part's own position starts at its x0
 * parameter (0 by default), so pass x0 = the encoder's reading at the first tick. The first
 * tick takes no step (the controller's time stays 0); each later one steps over the period
 * before it. A law_rate the part file leaves at 0 (the energy-tank parts') is set to the tick
 * rate, as phs replay and Python do; a law_rate among the parameters has the last word (0: the
 * continuous law, whose energy booked through the port is not the held force's work).
 *
 * The book's chapter "Running a controller on a robot" shows a ros2_control hardware
 * interface and an Orocos component calling it. tests/c_example.rs checks that every function
 * of phs-capi/src/lib.rs is declared here with its parameters.
 */
#ifndef PHS_H
#define PHS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The fault bits phs_controller_tick returns (0: none). Every fault but OVERDRAWN gives every
 * output its safe value (phs_controller_safe_output: 0 unless the part file says otherwise),
 * BAD_LENGTH zeroes the outputs given. A step that does not balance (a measurement far out of
 * scale) is STEP_FAILED. */
#define PHS_FAULT_NON_FINITE_INPUT 1u  /* an input was NaN or infinite: this tick only      */
#define PHS_FAULT_STEP_FAILED 2u       /* the step failed: latched until phs_controller_reset */
#define PHS_FAULT_LATCHED 4u           /* a fault latched earlier                             */
#define PHS_FAULT_BAD_LENGTH 8u        /* a null pointer or a wrong length: outputs zeroed, no step */
#define PHS_FAULT_NON_FINITE_OUTPUT 16u /* an output came out NaN or infinite: this tick only */
#define PHS_FAULT_OVERDRAWN 32u        /* the held command did more work than the tank could pay
                                          (its gate closed within the period): budget.unbooked
                                          counts it; the outputs are kept                    */

/* A controller (opaque). */
typedef struct phs_controller phs_controller;

/* The energy budget after a tick, the running ledger a robot logs. */
typedef struct phs_budget {
    double time;            /* the controller's time (s)                                 */
    double stored;          /* energy stored in the controller now (J): the tank, ...     */
    double supplied;        /* energy in through its ports since the start (J; < 0: out)  */
    double dissipated;      /* energy its dampers dissipated since the start (J)          */
    double last_supplied;   /* energy through its ports over the last period (J)          */
    double last_power;      /* power through its ports over the last period (W)           */
    double last_residual;   /* the last step's balance residual dH + D - S (J): round-off
                               (a step beyond 1e-9 of its energies fails the tick)       */
    double unbooked;        /* work of the held commands beyond what the steps booked,
                               since the start (J; < 0: the OVERDRAWN ticks)              */
    uint64_t ticks;         /* ticks taken                                                */
    uint32_t last_iterations; /* Newton iterations of the last tick's step                */
    uint32_t faults;        /* the last tick's fault bits                                 */
} phs_budget;

/* Creates a controller from the part file at path, ticking at rate_hz, with n_params
 * parameters set first (param_names[i] = param_values[i]; both may be NULL when n_params is
 * 0). Returns NULL on failure, with the message (file, line and column of a bad model) in
 * error (error_len bytes, NUL-terminated; error may be NULL). */
phs_controller *phs_controller_new(const char *path, double rate_hz, const char *const *param_names,
                                   const double *param_values, size_t n_params, char *error,
                                   size_t error_len);

/* Destroys a controller (NULL: nothing). */
void phs_controller_free(phs_controller *c);

/* The number of inputs and outputs of a tick (0 for NULL). */
size_t phs_controller_n_inputs(const phs_controller *c);
size_t phs_controller_n_outputs(const phs_controller *c);

/* Input and output i's names, valid while the controller lives; NULL past the last. */
const char *phs_controller_input_name(const phs_controller *c, size_t i);
const char *phs_controller_output_name(const phs_controller *c, size_t i);

/* The storages and the energy in storage i now (J; NaN past the last). Look the tank up by
 * name: the energy-tank part's are "position" (0 J: an integrator) and "tank". */
size_t phs_controller_n_storages(const phs_controller *c);
const char *phs_controller_storage_name(const phs_controller *c, size_t i);
double phs_controller_storage_energy(const phs_controller *c, size_t i);

/* The value output i takes when a fault withholds the commands: its port's or signal_output's
 * `safe` field in the part file (a holding force), 0 by default; NaN past the last. */
double phs_controller_safe_output(const phs_controller *c, size_t i);

/* One tick: n_inputs numbers in, n_outputs numbers out. Returns the fault bits. Work is
 * bounded: each Newton solve stops at 50 iterations (the runtime's default: C takes the part's
 * integrator and this cap, which Rust's ControllerOptions and Python's Model.controller can
 * change), and the energy tank's gate tries at most 60 solves of a step (a few in practice;
 * last_iterations counts them all). A null inputs or outputs is BAD_LENGTH, as a wrong length
 * is: the outputs given are zeroed and the budget's faults says so. */
uint32_t phs_controller_tick(phs_controller *c, const double *inputs, size_t n_inputs, double *outputs,
                             size_t n_outputs);

/* The budget after the last tick into *out. Returns 0, or -1 for a NULL pointer. */
int32_t phs_controller_budget(const phs_controller *c, phs_budget *out);

/* The message of the error that latched PHS_FAULT_STEP_FAILED into buf (len bytes,
 * NUL-terminated, cut to fit). Returns the message's whole length, as snprintf does, even
 * when it was cut (0: none latched). */
size_t phs_controller_last_error(const phs_controller *c, char *buf, size_t len);

/* Starts again from the part's initial state, faults cleared (allocates: not for the loop).
 * Returns 0, or -1 with the message in error. */
int32_t phs_controller_reset(phs_controller *c, char *error, size_t error_len);

#ifdef __cplusplus
}
#endif

#endif /* PHS_H */
