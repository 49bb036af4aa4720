"""A C closed loop around an exported law, for software-in-the-loop checks: RK4, τ held.

:func:`loop_source` writes ``pr_run``, which integrates the Euler-angle plant of
eqs. (1)-(2) exactly as the simulator's fixed-step loop does (same tableau, same
order of operations) around the exported law's C, with the torque held over each
control period (ZOH); the plant's right-hand side, the reference and the
disturbance are translated from their Python source like the law. A law author
flies the C law against ``simulate`` with it before taking it to a flight
controller (tutorial 5); the tests assert the two agree, and
``benchmarks/bench_simulate.py`` times it. It is not part of an exported library.
"""

from __future__ import annotations

import inspect

from ..blocks.layout import layout_of
from ..model.attitude import rigid_body_rhs
from .c_types import REAL_T, Arr, Record, Tup, Val
from .emit import _defaults, _fields
from .translate import ExportError, Program

_LOOP = """
/* The loop: RK4 with the torque held over each control period, as prescribed.sim.kernel. */
static const double pr_a[4][4] = {{{a}}};
static const double pr_b[4] = {{{b}}};
static const double pr_c[4] = {{{c}}};

static void pr_plant_step(double t, double *y, double h, const double *tau)
{{
    double k[4][6], y_stage[6], d[3], J[9] = {{{J}}}, J_inv[9] = {{{J_inv}}};
    double B[9] = {{{B}}};
    double out[9];
    int s, j, m;
    for (s = 0; s < 4; ++s) {{
        for (j = 0; j < 6; ++j) {{
            double acc = y[j];
            for (m = 0; m < s; ++m) {{
                acc += h * pr_a[s][m] * k[m][j];
            }}
            y_stage[j] = acc;
        }}
        {disturbance}(t + pr_c[s] * h, &pr_disturbance_defaults, out);
        for (j = 0; j < 3; ++j) {{
            d[j] = B[3 * j] * out[0] + B[3 * j + 1] * out[1] + B[3 * j + 2] * out[2];
        }}
        {rhs}(y_stage, tau[0], tau[1], tau[2], d[0], d[1], d[2], J, J_inv, k[s]);
    }}
    for (j = 0; j < 6; ++j) {{
        double acc = 0.0;
        for (s = 0; s < 4; ++s) {{
            acc += pr_b[s] * k[s][j];
        }}
        y[j] += h * acc;
    }}
}}

/* One run from x0 over steps periods of dt; rows (steps + 1) x 9 of (state, torque) when
 * record is not NULL. Returns the periods completed; *peak is max |z1| for t >= ts. */
long pr_run(const {law}_params *p, const double *x0, double dt, long steps, double ts,
            double *record, double *peak)
{{
    {law}_state s;
    double y[6], ref[9], tau[3];
    long k;
    int j;
    *peak = 0.0;
    for (j = 0; j < 6; ++j) {{
        y[j] = x0[j];
    }}
    {law}_init(&s, p);
    for (k = 0; k <= steps; ++k) {{
        double t = k * dt;
        for (j = 0; j < 6; ++j) {{
            if (!isfinite(y[j])) {{
                return k;
            }}
        }}
        {reference}(t, &pr_reference_defaults, ref);
        {law}_step(&s, p, t, y, ref, tau);
        if (record != 0) {{
            for (j = 0; j < 6; ++j) {{
                record[9 * k + j] = y[j];
            }}
            for (j = 0; j < 3; ++j) {{
                record[9 * k + 6 + j] = tau[j];
            }}
        }}
        if (t >= ts) {{
            for (j = 0; j < 3; ++j) {{
                double e = fabs(y[j] - ref[j]);
                *peak = e > *peak ? e : *peak;
            }}
        }}
        if (fabs(y[1]) > {gimbal}) {{
            return k;
        }}
        if (k == steps) {{
            break;
        }}
        pr_plant_step(t, y, dt, tau);
    }}
    return steps;
}}

/* Runs n of them from x0s (n x 6), in parallel over runs with OpenMP when built with it. */
void pr_batch(const {law}_params *p, long n, const double *x0s, double dt, long steps,
              double ts, double *peaks, long *done)
{{
    long i;
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 8)
#endif
    for (i = 0; i < n; ++i) {{
        done[i] = pr_run(p, x0s + 6 * i, dt, steps, ts, 0, peaks + i);
    }}
}}
"""


def _signal(program_prefix, block, method):
    layout = layout_of(block)
    program = Program(program_prefix, type(block).__qualname__, layout.fields)
    function = inspect.getattr_static(type(block), method).__func__
    args = [Val(REAL_T, "t"), Val(Record(layout.fields), "p"), Val(Arr(1, (9,), True), "out")]
    name = program.translate_entry(function, args, f"{program_prefix}_{method}")
    struct = (
        f"typedef struct {{\n{_fields(block, layout, program)}\n}} {program_prefix}_params;"
        f"\nstatic const {program_prefix}_params pr_{program_prefix}_defaults = {{\n"
        f"{_defaults(block, layout, program)}\n}};"
    )
    return program, name, struct


def _numbers(values) -> str:
    return ", ".join(repr(float(v)) for v in values)


def loop_source(prefix: str, scenario) -> str:
    """C source of the loop for an exported law ``prefix`` and a scenario's plant and signals.

    Only the ideal actuator and perfect sensors are modelled; the disturbance is the
    scenario's, mapped by its input matrix (torque: J⁻¹, acceleration: I); the plant
    must be the Euler-angle one and the method fixed-step, one four-stage (RK4, the
    default) step per control period.
    """
    if getattr(scenario.plant.model, "value", scenario.plant.model) != "euler":
        raise ExportError("the C loop integrates the Euler-angle plant only")
    tableau = getattr(scenario.method, "tableau", None)
    if tableau is None or len(tableau.b) != 4 or getattr(scenario.method, "substeps", 1) != 1:
        raise ExportError("the C loop integrates with one four-stage (RK4) step per period")
    sensors = scenario.sensors
    ideal = type(scenario.actuator).__name__ == "IdealActuator" or scenario.actuator is None
    if not ideal or sensors.delay or sensors.attitude_noise or sensors.rate_noise:
        raise ExportError("the C loop models an ideal actuator and perfect sensors only")
    reference, ref_name, ref_struct = _signal("reference", scenario.reference, "evaluate")
    signal = scenario.disturbance.signal
    method = (
        "value"
        if isinstance(inspect.getattr_static(type(signal), "value", None), staticmethod)
        else "evaluate"
    )
    disturbance, dist_name, dist_struct = _signal("disturbance", signal, method)
    plant = Program("plant", "rigid_body_rhs", ())
    nine = Tup((REAL_T,) * 9)
    rhs = plant.translate_entry(
        rigid_body_rhs,
        [
            Val(Arr(1, (6,)), "x"),
            *(Val(REAL_T, n) for n in "abcdef"),
            Val(nine, "J"),
            Val(nine, "J_inv"),
            Val(Arr(1, (6,), True), "out"),
        ],
        "plant_rhs",
    )
    helpers = {**reference.helpers, **disturbance.helpers, **plant.helpers}
    inertia = scenario.plant.inertia
    body = _LOOP.format(
        a=", ".join("{" + _numbers(r) + "}" for r in tableau.a),
        b=_numbers(tableau.b),
        c=_numbers(tableau.c),
        J=_numbers(inertia.ravel()),
        J_inv=_numbers(scenario.plant.inertia_inverse.ravel()),
        B=_numbers(scenario.disturbance.input_matrix(inertia).ravel()),
        law=prefix,
        reference=ref_name,
        disturbance=dist_name,
        rhs=rhs,
        gimbal=repr(float(scenario.plant.gimbal_limit)),
    )
    from .templates import precision_block

    parts = [
        f'#include "{prefix}.h"',
        precision_block(),
        ref_struct,
        dist_struct,
        *helpers.values(),
        *reference.definitions,
        *disturbance.definitions,
        *plant.definitions,
        body,
    ]
    return "\n\n".join(parts)
