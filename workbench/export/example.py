"""The example program of an exported solve and its build: ``main.c`` (instances.csv →
solutions.csv, the time per solve measured in C) and the ``Makefile`` (texts only)."""
from __future__ import annotations

from workbench.core.compile import CODE_FLAGS

__all__ = ["main_c", "makefile", "build_steps"]


def main_c(name: str, previous_control: bool = False) -> str:
    """``main.c``; with ``previous_control`` (control rates) the rows carry u_prev[j] after the
    parameters and the solve takes them."""
    P = name.upper()
    prev_col, n_prev = (" u_prev[j],", f" + {P}_N_U_PREV") if previous_control else ("", "")
    prev_ptr = (f"\n        const double *u_prev = params + {P}_N_PARAMS;\n        const double *warm = u_prev + {P}_N_U_PREV;"
                if previous_control else f"\n        const double *warm = params + {P}_N_PARAMS;")
    prev_arg = " u_prev," if previous_control else ""
    return f"""/* main.c: example use of {name}_solve. Reads instances.csv (one row per instance, columns
 * x0[i], q_ref[l][j], p[name],{prev_col} warm[i] as documented in {name}.h), solves each, writes
 * solutions.csv (u[i], status, iterations, ...) and prints the time per solve measured here.
 *
 *   ./{name}_example instances.csv solutions.csv [repeats]
 *
 * repeats (default 1): solve each instance that many times in a row, all of them timed.
 * Reading the file allocates (setup); the solves do not. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "{name}.h"

#define N_IN ({P}_N_X0 + {P}_N_REFERENCE + {P}_N_PARAMS{n_prev} + {P}_N_WARM)

static double now_us(void) {{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double) t.tv_sec * 1e6 + (double) t.tv_nsec * 1e-3;
}}

static int ascending(const void *a, const void *b) {{
    double x = *(const double *) a, y = *(const double *) b;
    return (x > y) - (x < y);
}}

/* the q-quantile of sorted v[0..n-1], linear interpolation between order statistics */
static double quantile(const double *v, long n, double q) {{
    double pos = q * (double) (n - 1);
    long lo = (long) pos;
    double frac = pos - (double) lo;
    return lo + 1 < n ? v[lo] + frac * (v[lo + 1] - v[lo]) : v[n - 1];
}}

static int parse_row(char *line, double *row) {{
    char *s = line, *end;
    int k;
    for (k = 0; k < N_IN; ++k) {{
        row[k] = strtod(s, &end);
        if (end == s) return k;
        s = end;
        if (*s == ',') ++s;
    }}
    while (*s == '\\r' || *s == '\\n' || *s == ' ') ++s;
    return *s == '\\0' ? N_IN : -1;
}}

int main(int argc, char **argv) {{
    FILE *in, *out;
    char *line = NULL;
    size_t cap = 0;
    double *rows = NULL, *times;
    long n = 0, allocated = 0, i, total;
    int repeats = 1, r, k, columns = 1, failures = 0;
    double controls[{P}_N_CONTROLS];
    {name}_info info;

    if (argc < 3 || argc > 4) {{
        fprintf(stderr, "usage: %s instances.csv solutions.csv [repeats]\\n", argv[0]);
        return 2;
    }}
    if (argc == 4 && (repeats = atoi(argv[3])) < 1) {{
        fprintf(stderr, "error: repeats must be a positive integer, got %s\\n", argv[3]);
        return 2;
    }}
    if (!(in = fopen(argv[1], "r"))) {{
        fprintf(stderr, "error: cannot open %s\\n", argv[1]);
        return 2;
    }}
    if (getline(&line, &cap, in) < 0) {{
        fprintf(stderr, "error: %s is empty (expected a header line)\\n", argv[1]);
        return 2;
    }}
    for (k = 0; line[k]; ++k) columns += line[k] == ',';
    if (columns != N_IN) {{
        fprintf(stderr, "error: %s has %d columns, expected %d (x0, q_ref, p,{prev_col.replace('[j],', ',')} warm)\\n", argv[1], columns, N_IN);
        return 2;
    }}
    while (getline(&line, &cap, in) > 0) {{
        if (line[0] == '\\n' || line[0] == '\\r') continue;
        if (n == allocated) {{
            allocated = allocated ? 2 * allocated : 64;
            rows = (double *) realloc(rows, (size_t) allocated * N_IN * sizeof(double));
            if (!rows) {{ fprintf(stderr, "error: out of memory\\n"); return 2; }}
        }}
        if (parse_row(line, rows + n * N_IN) != N_IN) {{
            fprintf(stderr, "error: %s row %ld: expected %d numbers\\n", argv[1], n + 1, N_IN);
            return 2;
        }}
        ++n;
    }}
    fclose(in);
    free(line);
    if (n == 0) {{
        fprintf(stderr, "error: %s has no instances\\n", argv[1]);
        return 2;
    }}
    total = n * repeats;
    times = (double *) malloc((size_t) total * sizeof(double));
    if (!times || !(out = fopen(argv[2], "w"))) {{
        fprintf(stderr, "error: cannot write %s\\n", argv[2]);
        return 2;
    }}
    for (k = 0; k < {P}_N_CONTROLS; ++k) fprintf(out, "u[%d],", k);
    fprintf(out, "status,success,iterations,outer_iterations,cost,max_violation,time_us\\n");

    for (i = 0; i < n; ++i) {{
        const double *x0 = rows + i * N_IN;
        const double *reference = x0 + {P}_N_X0;
        const double *params = reference + {P}_N_REFERENCE;{prev_ptr}
        for (r = 0; r < repeats; ++r) {{
            double t0 = now_us();
            int rc = {name}_solve(x0, reference, params,{prev_arg} warm, controls, &info);
            times[i * repeats + r] = now_us() - t0;
            if (rc < 0) {{
                fprintf(stderr, "error: the generated solver failed on instance %ld\\n", i);
                return 1;
            }}
        }}
        failures += !info.success;
        for (k = 0; k < {P}_N_CONTROLS; ++k) fprintf(out, "%.17g,", controls[k]);
        fprintf(out, "%s,%d,%d,%d,%.17g,%.17g,%.3f\\n", {name}_status_name(info.status), info.success,
                info.iterations, info.outer_iterations, info.cost, info.max_violation, times[i * repeats + repeats - 1]);
    }}
    fclose(out);
    qsort(times, (size_t) total, sizeof(double), ascending);
    printf("{name}: %ld instances x %d, %d not successful, work space %lu bytes (static)\\n", n, repeats, failures,
           (unsigned long) {P}_WORK_BYTES);
    printf("median %.2f µs, p95 %.2f µs per solve\\n", quantile(times, total, 0.5), quantile(times, total, 0.95));
    free(times);
    free(rows);
    return 0;
}}
"""


def makefile(name: str, flags: tuple[str, ...]) -> str:
    return f"""# Builds {name}_example from the exported solver: the system C compiler, the optimisation flags
# of the workbench's compiled solve, libc and libm only (no CasADi, no Python, no IPOPT).
#   make            build ./{name}_example
#   ./{name}_example instances.csv solutions.csv [repeats]
CC = cc
OPTFLAGS = {' '.join(flags)}
CFLAGS = $(OPTFLAGS) -std=c99
LDLIBS = -lm
OBJECTS = main.o {name}.o {name}_casadi.o {name}_result.o

{name}_example: $(OBJECTS)
\t$(CC) $(OPTFLAGS) -o $@ $(OBJECTS) $(LDLIBS)

main.o: main.c {name}.h
\t$(CC) $(CFLAGS) -c main.c -o $@

{name}.o: {name}.c {name}.h
\t$(CC) $(CFLAGS) -c {name}.c -o $@

# The solve: the C the workbench compiles for its Python side, with the same command
# (cc OPTFLAGS CODEFLAGS), so both run the same machine code.
CODEFLAGS = {' '.join(CODE_FLAGS)}
{name}_casadi.o: {name}_casadi.c
\t$(CC) $(OPTFLAGS) $(CODEFLAGS) -c {name}_casadi.c -o $@

{name}_result.o: {name}_result.c
\t$(CC) $(OPTFLAGS) $(CODEFLAGS) -c {name}_result.c -o $@

clean:
\trm -f {name}_example $(OBJECTS) solutions.csv

.PHONY: clean
"""


def build_steps(name: str, flags: tuple[str, ...]) -> list[list[str]]:
    """The Makefile's recipes as compiler arguments (after ``cc``), in build order: what
    :func:`workbench.export.build.build` runs where ``make`` is missing."""
    opt = list(flags)
    objects = ["main.o", f"{name}.o", f"{name}_casadi.o", f"{name}_result.o"]
    return [[*opt, "-std=c99", "-c", "main.c", "-o", "main.o"],
            [*opt, "-std=c99", "-c", f"{name}.c", "-o", f"{name}.o"],
            [*opt, *CODE_FLAGS, "-c", f"{name}_casadi.c", "-o", f"{name}_casadi.o"],
            [*opt, *CODE_FLAGS, "-c", f"{name}_result.c", "-o", f"{name}_result.o"],
            [*opt, "-o", f"{name}_example", *objects, "-lm"]]
