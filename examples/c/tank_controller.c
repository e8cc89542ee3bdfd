/*
 * A controller from a part file, ticked on measurements read from a file: what a robot's
 * control loop does each period, with the measurements from a file instead of the encoders.
 *
 *   tank_controller PART RATE_HZ INPUTS [NAME=VALUE ...]
 *
 * INPUTS has one line per tick: the inputs in the order the controller names them
 * (phs_controller_input_name), separated by commas; no header line, no time column, blank lines
 * skipped. A line that is not that, a RATE_HZ or a VALUE that is not a number, is an error
 * that names it (exit 2). Prints the outputs' names, then one line of outputs (%.17g: every bit)
 * and the fault bits per tick, then the budget. tests/c_example.rs in phs-capi builds it with the
 * system C compiler and checks its outputs against the simulated run bit for bit.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "phs.h"

#define MAX_PARAMS 16
#define MAX_CHANNELS 64

/* The number that is all of `s` (leading and trailing blanks aside) into *v; 0 when there is
 * none, or something else follows it. */
static int number(const char *s, double *v) {
    char *end;
    *v = strtod(s, &end);
    if (end == s) {
        return 0;
    }
    while (*end == ' ' || *end == '\t' || *end == '\r' || *end == '\n') {
        end++;
    }
    return *end == '\0';
}

/* Reads the ni numbers of one line of INPUTS into in[]; 0 (and a message naming the line and
 * the field) when the line does not hold exactly that. */
static int read_inputs(char *line, size_t ni, double *in, const char *file, long lineno) {
    char *p = line;
    for (size_t i = 0; i < ni; i++) {
        char *comma = strchr(p, ',');
        if (comma == NULL && i + 1 < ni) {
            fprintf(stderr, "%s:%ld: %zu fields, the controller has %zu inputs\n", file, lineno, i + 1, ni);
            return 0;
        }
        if (comma != NULL) {
            *comma = '\0';
        }
        if (i + 1 == ni && comma != NULL) {
            fprintf(stderr, "%s:%ld: more than %zu fields, the controller has %zu inputs\n", file, lineno, ni, ni);
            return 0;
        }
        if (!number(p, &in[i])) {
            fprintf(stderr, "%s:%ld:%ld: field %zu is not a number (%s); the file has no header line\n", file,
                    lineno, (long)(p - line) + 1, i + 1, p);
            return 0;
        }
        p = comma == NULL ? p : comma + 1;
    }
    return 1;
}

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
        if (!number(eq + 1, &values[n_params])) {
            fprintf(stderr, "%s=%s: not a number\n", argv[a], eq + 1);
            return 2;
        }
        n_params++;
    }
    double rate;
    if (!number(argv[2], &rate)) {
        fprintf(stderr, "RATE_HZ %s: not a number\n", argv[2]);
        return 2;
    }
    char err[1024];
    phs_controller *c = phs_controller_new(argv[1], rate, names, values, n_params, err, sizeof err);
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
    long lineno = 0;
    while (fgets(line, sizeof line, f) != NULL) {
        lineno++;
        if (strspn(line, " \t\r\n") == strlen(line)) {
            continue;
        }
        if (!read_inputs(line, ni, in, argv[3], lineno)) {
            fclose(f);
            phs_controller_free(c);
            return 2;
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
