"""The hand-readable C around the CasADi-generated solver: ``<name>.h``, ``<name>.c`` and the
folder's ``README.md`` (texts only; :mod:`workbench.export.package` writes them; the example
program and its Makefile are :mod:`workbench.export.example`).

``<name>.c`` holds the statically allocated work space (the sizes the generated code reports,
:data:`WorkSizes`) and the one entry point ``<name>_solve``, so a solve allocates nothing; it is
not reentrant (one work space per program — export under another name for a second solver).
"""
from __future__ import annotations

import re
import struct
from dataclasses import dataclass

from workbench.export.function import INFO_FIELDS, RESULT_STATUS
from workbench.export.layout import InputLayout

__all__ = ["WorkSizes", "work_sizes", "header", "wrapper", "readme", "c_identifier", "signature"]


def c_identifier(text: str) -> str:
    """``text`` as a C identifier: every other character becomes "_", a leading digit gets "_"."""
    out = re.sub(r"[^A-Za-z0-9_]", "_", text).strip("_") or "solver"
    return f"_{out}" if out[0].isdigit() else out


@dataclass(frozen=True)
class WorkSizes:
    """The work space of the generated solver: pointer arrays arg/res, integer and real work."""

    arg: int
    res: int
    iw: int
    w: int

    def union(self, other: "WorkSizes") -> "WorkSizes":
        """One work space for two Functions called one after the other."""
        return WorkSizes(max(self.arg, other.arg), max(self.res, other.res), max(self.iw, other.iw),
                         max(self.w, other.w))

    @property
    def bytes(self) -> int:
        """Static memory of the work space on this machine (pointers, long long, double)."""
        ptr = struct.calcsize("P")
        return self.arg * ptr + self.res * ptr + self.iw * 8 + self.w * 8


def work_sizes(source: str, fname: str, fn) -> WorkSizes:
    """The sizes ``<fname>_work`` of the generated ``source`` sets, at least CasADi's own
    ``sz_arg() … sz_w()`` of ``fn`` (the generated code may report fewer: the larger is allocated)."""
    body = re.search(rf"int {re.escape(fname)}_work\(.*?\{{(.*?)return 0;", source, re.S)
    if body is None:
        raise RuntimeError(f"the generated code has no {fname}_work function")
    found = {k: int(v) for k, v in re.findall(r"if \(sz_(\w+)\) \*sz_\w+ = (\d+);", body.group(1))}
    return WorkSizes(max(found["arg"], fn.sz_arg()), max(found["res"], fn.sz_res()), max(found["iw"], fn.sz_iw()),
                     max(found["w"], fn.sz_w()))


def _comment_rows(rows: list[str]) -> str:
    return "\n".join(f" *   {r}" for r in rows)


def _layout_rows(lay: InputLayout) -> dict[str, list[str]]:
    states = lay.state_names()
    x0 = [f"x0[{i}] = {s}" for i, s in enumerate(states)]
    ref = [f"reference[l*{lay.nq} + j] = q_ref[l][j]: coordinate j ({', '.join(f'{j} = {c}' for j, c in enumerate(lay.coordinates))}) "
           f"of the reference at grid point l = 0..{lay.horizon - 1}, time t0 + l*{lay.dt:g} s"]
    params = [f"params[{i}] = {n}: {d or 'model parameter'} (value of the '{lay.variant}' variant: {v!r})"
              for i, (n, d, v) in enumerate(zip(lay.parameter_names, lay.parameter_descriptions, lay.default_parameters))]
    names = ', '.join(f'{j} = {c}' for j, c in enumerate(lay.controls))
    prev = ([f"u_prev[j] = u(0), control j ({names}) applied last, before t0, in the user's units "
             f"(the problem's value: {list(lay.default_previous_control)!r}); it enters the control-rate term "
             f"Δu(1) = u(1) − u(0)"] if lay.has_previous_control else [])
    u = [f"[k*{lay.nu} + j] = control j ({', '.join(f'{j} = {c}' for j, c in enumerate(lay.controls))}) at stage "
         f"k = 0..{lay.stages - 1}, applied over [t0 + k*dt, t0 + (k+1)*dt)"
         + (f", scaled: u/control_scale with control_scale = {list(lay.control_scales)!r}" if lay.control_scales else "")]
    return {"x0": x0, "reference": ref, "params": params, "u_prev": prev, "controls": u}


def signature(name: str, lay: InputLayout) -> str:
    """The parameter list of ``<name>_solve`` (``u_prev`` only with control rates)."""
    prev = "const double *u_prev,\n                 " if lay.has_previous_control else ""
    return (f"const double *x0, const double *reference, const double *params,\n                 {prev}"
            f"const double *warm_start, double *controls, {name}_info *info")


def header(name: str, lay: InputLayout, sizes: WorkSizes, about: dict) -> str:
    P = name.upper()
    rows = _layout_rows(lay)
    statuses = "\n".join(f"#define {P}_{s.upper()} {k}" for k, s in enumerate(RESULT_STATUS))
    defaults = ", ".join(repr(v) for v in lay.default_parameters) or "0"
    prev_doc = (f""" * u_prev ({P}_N_U_PREV = {lay.nu} doubles; {P}_DEFAULT_U_PREV is the problem's u(0)):
{_comment_rows(rows['u_prev'])}
""" if lay.has_previous_control else "")
    prev_macros = (f"#define {P}_N_U_PREV {lay.nu}\n#define {P}_DEFAULT_U_PREV "
                   f"{{{', '.join(repr(v) for v in lay.default_previous_control)}}}\n" if lay.has_previous_control else "")
    units = ("q in the model's coordinates (rad for a revolute joint, m for a prismatic one), q-dot in those per "
             "second" if lay.order == 2 else "the model's state")
    return f"""/* {name}.h: standalone C of the workbench method {about['method']} on problem {about['problem']}
 * (scenario {about['scenario']}), generated by `{about['command']}`
 * with CasADi {about['casadi']}. Re-export instead of editing.
 *
 * One receding-horizon solve: {about['solver_doc']}
 * The whole solve is one CasADi Function ({name}_casadi.c, the C the Python side compiles); it uses only the static work space
 * of {name}.c (no malloc, no CasADi, no Python at run time) and is therefore NOT reentrant.
 *
 * Units: the model's own ({units}; time in s; controls in the model's force/torque units).
 *
 * x0 ({P}_N_X0 = {lay.nx} doubles): the initial state x(1)
{_comment_rows(rows['x0'])}
 * reference ({P}_N_REFERENCE = {lay.n_reference} doubles, C layout double q_ref[{lay.horizon}][{lay.nq}]):
{_comment_rows(rows['reference'])}
 * params ({P}_N_PARAMS = {lay.n_params} doubles; {P}_DEFAULT_PARAMS are the problem's values):
{_comment_rows(rows['params'])}
{prev_doc} * warm_start ({P}_N_WARM = {lay.n_controls} doubles) and controls ({P}_N_CONTROLS = {lay.n_controls} doubles):
{_comment_rows(['warm_start' + rows['controls'][0], 'controls, the same layout: the optimised sequence; apply controls[0..' + str(lay.nu - 1) + '] now',
                'warm start of the next step: the previous controls shifted by one stage (last stage repeated)'])}
 */
#ifndef {P}_H
#define {P}_H

#ifdef __cplusplus
extern "C" {{
#endif

/* sizes */
#define {P}_NX {lay.nx}
#define {P}_NQ {lay.nq}
#define {P}_NU {lay.nu}
#define {P}_HORIZON {lay.horizon}      /* HL grid points */
#define {P}_STAGES {lay.stages}       /* M = HL - order controls per horizon */
#define {P}_DT {lay.dt!r}        /* s */
#define {P}_N_X0 {lay.nx}
#define {P}_N_REFERENCE {lay.n_reference}
#define {P}_N_PARAMS {lay.n_params}
#define {P}_N_WARM {lay.n_controls}
#define {P}_N_CONTROLS {lay.n_controls}
#define {P}_DEFAULT_PARAMS {{{defaults}}}
{prev_macros}
/* static work space of the generated solver ({name}.c allocates it once) */
#define {P}_SZ_ARG {sizes.arg}
#define {P}_SZ_RES {sizes.res}
#define {P}_SZ_IW {sizes.iw}
#define {P}_SZ_W {sizes.w}
#define {P}_WORK_BYTES ({P}_SZ_ARG * sizeof(const double *) + {P}_SZ_RES * sizeof(double *) \\
                        + {P}_SZ_IW * sizeof(long long int) + {P}_SZ_W * sizeof(double))

/* status codes ({name}_info.status) */
{statuses}

typedef struct {{
    int status;            /* a {P}_* status code; {name}_status_name() gives its name */
    int success;           /* 1: converged, finite and feasible (max_violation <= {about['feasibility_tol']!r}) */
    int iterations;        /* Newton steps (summed over the outer iterations) */
    int outer_iterations;  /* augmented-Lagrangian outer iterations (0 without path constraints/state bounds) */
    double cost;           /* J at the result */
    double max_violation;  /* largest violation of bounds, path constraints and state bounds */
}} {name}_info;

/* Solve one instance. Returns 0 on success, 1 when the solve ran but did not succeed (see
 * info->status), -1 when the generated code reported an error. */
int {name}_solve({signature(name, lay)});

/* The name of a status code ("converged", "max_iter", ...), "unknown" for others. */
const char *{name}_status_name(int status);

#ifdef __cplusplus
}}
#endif

#endif /* {P}_H */
"""


def wrapper(name: str, lay: InputLayout, n_solve_out: int, n_solve_info: int) -> str:
    P = name.upper()
    names = ", ".join(f'"{s}"' for s in RESULT_STATUS)
    info = "\n".join(f"    info->{f} = {'(int) ' if f not in ('cost', 'max_violation') else ''}{name}_out[{i}];"
                     for i, f in enumerate(INFO_FIELDS))
    unused = "\n".join(f"    {name}_res[{i}] = 0;  /* an output the entry point does not use */"
                       for i in range(2, n_solve_out))
    n_p = lay.n_p
    copy_prev = (f"\n    memcpy({name}_p + {P}_N_X0 + {P}_N_REFERENCE + {P}_N_PARAMS, u_prev, {P}_N_U_PREV * sizeof(double));"
                 if lay.has_previous_control else "")
    p_doc = "[x0; reference; params; u_prev]" if lay.has_previous_control else "[x0; reference; params]"
    return f"""/* {name}.c: the entry point {name}_solve around the CasADi-generated solve ({name}_casadi.c, the
 * source the workbench compiles for its Python side) and its result reading ({name}_result.c), with
 * one work space for both, allocated statically (once, here). Generated by the workbench export. */
#include <string.h>

#include "{name}.h"

/* (w0, p) -> (w, info, ...): the solver's whole solve, p = {p_doc} */
int {name}_casadi(const double **arg, double **res, long long int *iw, double *w, int mem);
/* (w, p, info) -> [status, success, iterations, outer_iterations, cost, max_violation] */
int {name}_result(const double **arg, double **res, long long int *iw, double *w, int mem);

static const double *{name}_arg[{P}_SZ_ARG];
static double *{name}_res[{P}_SZ_RES];
static long long int {name}_iw[{P}_SZ_IW > 0 ? {P}_SZ_IW : 1];
static double {name}_w[{P}_SZ_W > 0 ? {P}_SZ_W : 1];
static double {name}_p[{n_p}];
static double {name}_solve_info[{n_solve_info}];
static double {name}_out[{len(INFO_FIELDS)}];

static const char *const {name}_status_names[] = {{{names}}};

const char *{name}_status_name(int status) {{
    if (status < 0 || status >= (int) (sizeof({name}_status_names) / sizeof({name}_status_names[0]))) return "unknown";
    return {name}_status_names[status];
}}

int {name}_solve({signature(name, lay)}) {{
    memcpy({name}_p, x0, {P}_N_X0 * sizeof(double));
    memcpy({name}_p + {P}_N_X0, reference, {P}_N_REFERENCE * sizeof(double));
    memcpy({name}_p + {P}_N_X0 + {P}_N_REFERENCE, params, {P}_N_PARAMS * sizeof(double));{copy_prev}
    {name}_arg[0] = warm_start;
    {name}_arg[1] = {name}_p;
    {name}_res[0] = controls;
    {name}_res[1] = {name}_solve_info;
{unused}
    if ({name}_casadi({name}_arg, {name}_res, {name}_iw, {name}_w, 0)) return -1;
    {name}_arg[0] = controls;
    {name}_arg[1] = {name}_p;
    {name}_arg[2] = {name}_solve_info;
    {name}_res[0] = {name}_out;
    if ({name}_result({name}_arg, {name}_res, {name}_iw, {name}_w, 0)) return -1;
{info}
    return info->success ? 0 : 1;
}}
"""


def readme(name: str, lay: InputLayout, sizes: WorkSizes, about: dict) -> str:
    rows = _layout_rows(lay)
    P = name.upper()
    table = ["| input / output | C array | entries | what |", "|---|---|---|---|"]
    table += [f"| x0 | `x0` | {lay.nx} | " + "; ".join(rows["x0"]) + " |",
              f"| reference | `reference` | {lay.n_reference} | " + rows["reference"][0] + " |",
              f"| parameters | `params` | {lay.n_params} | the model parameters, listed below |",
              *([f"| previous control | `u_prev` | {lay.nu} | " + rows["u_prev"][0] + " |"]
                if lay.has_previous_control else []),
              f"| warm start | `warm_start` | {lay.n_controls} | warm_start{rows['controls'][0]} |",
              f"| solution | `controls` | {lay.n_controls} | the same layout; apply `controls[0..{lay.nu - 1}]` now |"]
    statuses = ", ".join(f"{k} `{s}`" for k, s in enumerate(RESULT_STATUS))
    if lay.has_previous_control:
        decl = f"double u_prev[{P}_N_U_PREV] = {P}_DEFAULT_U_PREV;\n"
        call, fill = "params, u_prev, warm", "x0, reference and u_prev (the control applied last)"
        columns = (f"`p[name]`, `u_prev[j]` (the previous control u(0), "
                   f"{', '.join(f'j = {j}: {c}' for j, c in enumerate(lay.controls))}), `warm[i]`. The previous "
                   "control is an input because the cost or the bounds have a control-rate term; the previous solution "
                   "enters through the warm start.")
    else:
        decl, call, fill = "", "params, warm", "x0 and reference"
        columns = ("`p[name]`, `warm[i]`. There is no previous-control input: the cost has no rate term; the previous "
                   "solution\nenters through the warm start.")
    return f"""# {name}: {about['method']} on {about['problem']} as standalone C

Exported by `{about['command']}` (CasADi {about['casadi']}). {about['solver_doc']}

Files: `{name}.h` (the entry point, sizes, layout, status codes), `{name}.c` (the static work space and
`{name}_solve`), `{name}_casadi.c` (the CasADi-generated solve: the source the workbench compiles for its
Python side), `{name}_result.c` (the result read from it: status, success, cost, violation), `main.c` (example), `Makefile`,
`instances.csv` ({about['instances']} instances recorded from the scenario's replay, with the warm start the
Python solve used), `python_solutions.csv` (the Python solve of the same instances), `export.json` (the
configuration and the check).

## Build and run

    make
    ./{name}_example instances.csv solutions.csv [repeats]

prints `median X µs, p95 Y µs per solve`, measured in C around `{name}_solve`, and writes `solutions.csv`
(`u[i]`, `status`, `success`, `iterations`, `outer_iterations`, `cost`, `max_violation`, `time_us`), to
compare with `python_solutions.csv`. Flags: `{' '.join(about['flags'])}` (the Python side's compiled solve);
the binary links the C library and libm only.

## Calling it

```c
#include "{name}.h"
double x0[{P}_N_X0], reference[{P}_N_REFERENCE], params[{P}_N_PARAMS] = {P}_DEFAULT_PARAMS;
{decl}double warm[{P}_N_WARM] = {{0}}, controls[{P}_N_CONTROLS];
{name}_info info;
/* fill {fill}, then: */
int rc = {name}_solve(x0, reference, {call}, controls, &info);  /* 0: success */
```

Units are the model's own (time in s; dt = {lay.dt:g} s, HL = {lay.horizon} grid points, M = {lay.stages} stages).

{chr(10).join(table)}

Parameters (`{P}_DEFAULT_PARAMS` holds the values the problem uses):

{chr(10).join("- " + r for r in rows["params"])}

In `instances.csv` the columns are named after this layout: `x0[i]`, `q_ref[l][j]` (= `reference[l*{lay.nq} + j]`),
{columns}

Status codes (`info.status`, macros `{P}_<NAME>`): {statuses}. `info.success` is 1 when the solve converged, is
finite and its violation is at most {about['feasibility_tol']:g}.

## Memory

The work space is static ({name}.c): `{P}_SZ_ARG` = {sizes.arg} and `{P}_SZ_RES` = {sizes.res} pointers,
`{P}_SZ_IW` = {sizes.iw} integers, `{P}_SZ_W` = {sizes.w} doubles — {sizes.bytes} bytes on the exporting machine
(`{P}_WORK_BYTES`). A solve allocates nothing and is not reentrant: one solve at a time per program.
"""
