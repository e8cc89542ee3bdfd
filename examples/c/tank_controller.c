/*
 * A controller from a part file, ticked on measurements read from a file: what a robot's
 * control loop does each period, with the measurements from a file instead of the encoders.
 *
 *   tank_controller PART RATE_HZ INPUTS [NAME=VALUE ...]
 *
 * INPUTS has one line per tick: the inputs in the order the controller names them, separated
 * by commas. Prints the outputs' names, then one line of outputs (%.17g: every bit) and the
 * fault bits per tick, then the budget. tests/c_example.rs in phs-capi builds it with the
 * system C compiler and checks its outputs against the simulated run bit for bit.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "phs.h"

#define MAX_PARAMS 16
#define MAX_CHANNELS 64

int main(int argc, char **argv) {
    if (argc < 4) {
        fprintf(stderr, "usage: %s PART RATE_HZ INPUTS [NAME=VALUE ...]\n", argv[0]);
        return 2;
    }
    const char *names[MAX_PARAMS];
    double values[MAX_PARAMS];
    size_t n_params = 0;
    for (int a = 4; a < argc && n_params < MAX_PARAMS; a++) {
        char *eq = strchr(argv[a], '=');
        if (eq == NULL) {
            fprintf(stderr, "%s: expected NAME=VALUE\n", argv[a]);
            return 2;
        }
        *eq = '\0';
        names[n_params] = argv[a];
        values[n_params] = strtod(eq + 1, NULL);
        n_params++;
    }
    char err[1024];
    phs_controller *c = phs_controller_new(argv[1], strtod(argv[2], NULL), names, values, n_params, err, sizeof err);
    if (c == NULL) {
        fprintf(stderr, "%s\n", err);
        return 2;
    }
    size_t ni = phs_controller_n_inputs(c), no = phs_controller_n_outputs(c);
    if (ni > MAX_CHANNELS || no > MAX_CHANNELS) {
        fprintf(stderr, "too many channels\n");
        phs_controller_free(c);
        return 2;
    }
    for (size_t i = 0; i < no; i++) {
        printf("%s%s", i ? "," : "", phs_controller_output_name(c, i));
    }
    printf(",faults\n");
    FILE *f = fopen(argv[3], "r");
    if (f == NULL) {
        perror(argv[3]);
        phs_controller_free(c);
        return 2;
    }
    double in[MAX_CHANNELS], out[MAX_CHANNELS];
    char line[4096];
    while (fgets(line, sizeof line, f) != NULL) {
        char *p = line;
        for (size_t i = 0; i < ni; i++) {
            in[i] = strtod(p, &p);
            if (*p == ',') {
                p++;
            }
        }
        uint32_t faults = phs_controller_tick(c, in, ni, out, no);
        for (size_t i = 0; i < no; i++) {
            printf("%s%.17g", i ? "," : "", out[i]);
        }
        printf(",%u\n", faults);
    }
    fclose(f);
    phs_budget b;
    if (phs_controller_budget(c, &b) == 0) {
        printf("budget,%.17g,%.17g,%.17g,%.17g,%llu,%zu\n", b.time, b.stored, b.supplied, b.dissipated,
               (unsigned long long)b.ticks, sizeof(phs_budget));
    }
    for (size_t i = 0; i < phs_controller_n_storages(c); i++) {
        printf("storage,%s,%.17g\n", phs_controller_storage_name(c, i), phs_controller_storage_energy(c, i));
    }
    phs_controller_free(c);
    return 0;
}
