"""C source of the lane loop: a block of runs advanced in lock step, runs innermost.

The law, the reference, the disturbance, the plant's right-hand side, the angle
wrap, the rotors (allocation with its limits, motor lag and the torque of eq. (3),
:mod:`prescribed.model.actuators`) and the metric accumulator
(:mod:`prescribed.sim.metrics`) are translated from the Python source the kernel
runs (:mod:`prescribed.export.translate`), as for an exported law; this module only
writes the loop around them. Runs are grouped in blocks of
:data:`WIDTH`; every state, torque, memory slot and parameter of a block is
stored struct-of-arrays (``y[j][lane]``), and the heavy part of each control
period is two lane loops that GCC vectorises (AVX-512 on this kind of
machine, calling libmvec's ``_ZGVeN8v_sin``, ``_cos`` and ``_exp``):
observation, reference and law (``pr_law_lanes``), and one Runge-Kutta step of
the plant with the disturbance (``pr_rk_lanes``). What GCC 12 needs for that:

- each lane loop in a function of its own, its pointers ``restrict``;
- unit-stride data: parameters as columns, each lane's struct rebuilt on the
  stack inside the loop (GCC replaces it by scalars);
- no ``#pragma omp simd``: its lane-private copies of arrays whose address is
  taken (every translated helper's out-array) stop the vectoriser;
- no unrolling of the lane loop before the vectoriser sees it, and every loop
  inside it unrolled whole (the copies of a law's memory, 31 floats for
  ``px4``, carry ``GCC unroll 128``: GCC unrolls up to 16 iterations by itself,
  and a loop left inside the lane loop makes a loop nest it does not vectorise);
- ``-fno-math-errno`` and ``-fno-trapping-math`` (no result changes) so that
  both sides of a law's branch are computed and selected, and
  ``-fdisable-tree-sincos``, since sin and cos of one angle fused into one
  ``sincos`` call have no vector variant;
- ``simd("notinbranch")`` declarations of the math functions, which glibc
  makes only under -ffast-math;
- loop trip counts, array sizes and memory offsets known to the compiler: the
  law's integer, enum and boolean fields of magnitude at most
  :data:`.lanes.SPECIALISED_RANGE` are written into the source as
  constants (a batch runs each group of rows sharing those values on the
  library made for them; larger values are read from their columns), and an
  integer power with a literal exponent is squared out in straight-line code;
- no boolean selects: ``and`` / ``or`` of conditions that are safe to evaluate
  whole are written ``&`` / ``|`` (:mod:`prescribed.export.translate`), and the law's lane loop
  is compiled without partial redundancy elimination (``no-tree-pre``), which
  would make one of ``x = c ? a : b; if (x > 0)``;
- no ``while`` loop left in the lane loop. The rule: a translated law function
  (other than ``torque``) that returns nothing and whose C body holds a
  ``while`` loop, its own or one of a helper expanded into it, is deferred.
  The vector pass runs a second translation of the law in which each call of a
  deferred function only raises the lane's flag (:mod:`prescribed.export.translate`); after it,
  each flagged lane gets its memory back as it was before the step and runs the
  whole step again with the full scalar code, alone. Which lanes are flagged
  depends only on their own data, and a flagged lane's step is exactly the
  scalar code's. It suits helpers a run needs rarely (the observer's
  coefficients, at the first period or when the period changes); a ``while``
  in ``torque`` itself or in a function that returns a value stays in the
  vector pass and keeps the lane loop scalar, and so does any ``while`` left in
  the vector copy (a loop that waits on what a deferred helper writes would
  never end there): then nothing is deferred.

These branch-free forms (``&`` / ``|``, squared-out powers) are the lanes' only:
the exported C keeps ``&&`` / ``||`` and ``pr_powi``.

The checks that end a run (non-finite state or torque, gimbal lock, a law's
singularity) and the metric updates run in lane loops of their own after the law
(GCC vectorises both; the metric loop calls the translated ``metrics_update`` for
each live lane), the checks with the same branches in the same order as
:mod:`prescribed.sim.kernel`. A lane whose run has stopped is reset to a
benign state (zero rates, identity attitude) and computes on, unread, so it
never slows or corrupts the other lanes; a block stops when all its lanes have.
With ``PR_LANES_FLOOR`` defined the checks and metrics are left out: the SIMD C
floor of the benchmarks.
"""

from __future__ import annotations

import inspect

from ...blocks.layout import layout_of
from ...export.c_types import BOOL_T, INT_T, REAL_T, Arr, Py, Record, Tup, Val
from ...export.templates import MATH_FUNCTIONS, precision_block
from ...export.translate import Program
from ...model.actuators import ActuatorRecord, allocate, rotor_torque, speeds_at
from ...model.attitude import rigid_body_rhs
from ...model.quaternion import quaternion_body_rhs, wrap_angle
from .. import metrics
from ..kernel import observe
from .lanes_template import LOOP

#: Runs per block (lanes): one AVX-512 register of doubles.
WIDTH = 8

#: Vector variants glibc's libmvec provides (double, AVX-512 "e" and AVX2 "d" ISAs).
VECTOR_MATH = (
    "sin",
    "cos",
    "exp",
    "log",
    "tan",
    "atan",
    "asin",
    "acos",
    "atan2",
    "sinh",
    "cosh",
    "tanh",
    "log10",
    "pow",
)


def struct(prefix: str, fields) -> str:
    """The C struct ``<prefix>_params`` of a parameter layout (fields in layout order)."""
    program = Program(prefix, prefix, fields)
    lines = []
    for name, fmt, shape in fields:
        ctype = {"?": "int", "i8": "long"}.get(fmt, "prescribed_real")
        dims = "".join(f"[{d}]" for d in shape)
        lines.append(f"    {ctype} {program.member(name)}{dims};")
    body = "\n".join(lines) or "    char unused;"
    return f"typedef struct {{\n{body}\n}} {prefix}_params;"


def columns(prefix: str, fields, constants=()) -> str:
    """``<prefix>_pack`` and ``<prefix>_unpack``: one run's parameter struct to and from
    column ``l`` of a struct-of-arrays block ``T[PR_<PREFIX>_F][PR_W]`` (doubles).

    The lane loops read their parameters as contiguous columns (GCC vectorises
    unit-stride loads; the structs of a block side by side are a stride it gives up
    on) and rebuild each lane's struct on the stack, which GCC replaces by scalars.
    Integer and boolean fields are exact in a double (they are codes and flags); those
    named in ``constants``, ``(name, value)`` pairs, are set to their value instead.
    """
    program = Program(prefix, prefix, fields)
    fixed = dict(constants)
    members = []
    for name, fmt, shape in fields:
        cast = {"?": "(int)", "i8": "(long)"}.get(fmt, "")
        indices = [""]
        for d in shape:
            indices = [f"{i}[{k}]" for i in indices for k in range(d)]
        members.extend((f"{program.member(name)}{i}", cast, fixed.get(name)) for i in indices)
    count = max(len(members), 1)
    pack = "\n".join(f"    T[{k}][l] = (double)p->{m};" for k, (m, _, _) in enumerate(members))
    unpack = "\n".join(
        f"    q->{m} = {cast}T[{k}][l];" if value is None else f"    q->{m} = {int(value)};"
        for k, (m, cast, value) in enumerate(members)
    )
    upper = prefix.upper()
    return (
        f"#define PR_{upper}_F {count}\n"
        f"static void {prefix}_pack(const {prefix}_params *p, double (*T)[PR_W], int l)\n"
        f"{{\n{pack or '    (void)p; (void)T; (void)l;'}\n}}\n\n"
        f"static inline __attribute__((always_inline)) void {prefix}_unpack(\n"
        f"    const double (*restrict T)[PR_W], int l, {prefix}_params *q)\n"
        f"{{\n{unpack or '    (void)T; (void)l; q->unused = 0;'}\n}}"
    )


def _vector_math() -> str:
    """Declarations that let GCC call libmvec's vector variants (glibc declares them only
    under -ffast-math, which would change the arithmetic; these change nothing else)."""
    lines = ["#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)"]
    two = {"atan2", "pow"}
    for f in VECTOR_MATH:
        if f in MATH_FUNCTIONS:
            args = "double, double" if f in two else "double"
            lines.append(f'__attribute__((simd("notinbranch"))) double {f}({args});')
    lines.append("#endif")
    return "\n".join(lines)


def _signal(prefix, cls, method, layout):
    program = Program(prefix, cls.__qualname__, layout.fields, lanes=True)
    function = inspect.getattr_static(cls, method).__func__
    args = [Val(REAL_T, "t"), Val(Record(layout.fields), "p"), Val(Arr(1, (9,), True), "out")]
    name = program.translate_entry(function, args, f"{prefix}_{method}")
    return program, name


def lane_source(
    law,
    reference,
    disturbance,
    quaternion: bool,
    singular: bool,
    tableau,
    sensors: bool = False,
    rotors: bool = False,
    constants=(),
) -> str:
    """C source of ``pr_lanes`` for compiled blocks ``law``, ``reference``, ``disturbance``.

    Parameters
    ----------
    law, reference, disturbance : CompiledBlock
        The batch's blocks (class, method and parameter layout are read).
    quaternion : bool
        Whether the plant integrates (q, ω) (7 states) or (Θ, ω) (6).
    singular : bool
        Whether the law is singular at |θ| = π/2 (stops with ``law_singular`` on the
        quaternion plant).
    tableau : Tableau
        The explicit Runge-Kutta method, written into the source as constants.
    sensors : bool
        Whether any run has sensor delay or noise (the measurement code is left out
        when none has).
    rotors : bool
        Whether the runs fly the rotor actuator (allocation, speed limits, motor lag).
    constants : tuple of (str, int)
        Integer, enum and boolean law fields written into the source as constants
        (chosen per run by :func:`.lanes.run_lanes`).

    Raises
    ------
    ExportError
        If a block uses a construct outside the translated subset.
    """
    torque_function = inspect.getattr_static(law.cls, "torque").__func__
    law_program = Program("law", law.cls.__qualname__, law.layout.fields, lanes=True)
    torque = law_program.translate_torque(torque_function, law.memory_size)
    deferred = law_program.looping(torque)
    vector_program, vector_torque = None, "PR_TORQUE_NO_DEFER"
    if deferred:
        vector_program = Program(
            "lawv", law.cls.__qualname__, law.layout.fields, "law", deferred, lanes=True
        )
        vector_torque = vector_program.translate_torque(torque_function, law.memory_size)
        if vector_program.has_while():
            # a loop still there could wait on what a deferred helper writes: no deferral
            deferred, vector_program, vector_torque = frozenset(), None, "PR_TORQUE_NO_DEFER"
    ref_program, ref_name = _signal("reference", reference.cls, reference.method, reference.layout)
    dist_program, dist_name = _signal(
        "disturbance", disturbance.cls, disturbance.method, disturbance.layout
    )
    size = 7 if quaternion else 6
    plant = Program("plant", "plant", (), lanes=True)
    nine = Tup((REAL_T,) * 9)
    body = quaternion_body_rhs if quaternion else rigid_body_rhs
    rhs = plant.translate_entry(
        body,
        [
            Val(Arr(1, (size,)), "x"),
            *(Val(REAL_T, n) for n in "abcdef"),
            Val(nine, "J"),
            Val(nine, "J_inv"),
            Val(Arr(1, (size,), True), "out"),
        ],
        "plant_rhs",
    )
    observe_state = plant.translate_entry(
        observe,
        [
            Val(Arr(1, (size,)), "y"),
            Val(Py(quaternion), const=quaternion),  # a constant: one branch is written
            Val(Arr(1, (6,), True), "out"),
        ],
        "plant_observe",
    )
    wrap = plant.translate_entry(wrap_angle, [Val(REAL_T, "a")], "plant_wrap")
    metric_program, metric_names = _metric_functions()
    actuator_program, actuator_names = _actuator_functions()
    programs = (
        law_program,
        *([vector_program] if deferred else []),
        ref_program,
        dist_program,
        plant,
        metric_program,
        actuator_program,
    )
    helpers = {}
    for program in programs:
        helpers.update(program.helpers)
    stages = len(tableau.b)
    defines = (
        f"#define PR_W {WIDTH}\n#define PR_NS {size}\n#define PR_S {stages}\n"
        f"#define PR_MS {max(law.memory_size, 1)}\n#define PR_MEMORY {law.memory_size}\n"
        f"#define PR_QUATERNION {int(quaternion)}\n#define PR_SINGULAR {int(singular)}\n"
        f"#define PR_SENSORS {int(sensors)}\n#define PR_ROTORS {int(rotors)}\n"
        f"#define PR_TORQUE {torque}\n#define PR_DEFERRED {int(bool(deferred))}\n"
        f"#define PR_TORQUE_VECTOR {vector_torque}\n#define PR_REFERENCE {ref_name}\n"
        f"#define PR_DISTURBANCE {dist_name}\n#define PR_RHS {rhs}\n"
        f"#define PR_OBSERVE {observe_state}\n#define PR_WRAP {wrap}\n"
        f"{_rk_step(tableau, size, rotors)}\n"
        + "\n".join(
            f"#define PR_{key.upper()} {name}"
            for key, name in {**metric_names, **actuator_names}.items()
        )
    )
    functions = [*helpers.values(), *(d for program in programs for d in program.definitions)]
    blocks = (
        ("law", law.layout.fields),
        ("reference", reference.layout.fields),
        ("disturbance", disturbance.layout.fields),
        ("metrics", METRICS_LAYOUT.fields),
        ("actuator", ACTUATOR_LAYOUT.fields),
    )
    parts = [
        "#define PRESCRIBED_REAL double",
        precision_block(),
        "typedef double prescribed_real;",
        _vector_math(),
        defines,
        *(struct(prefix, fields) for prefix, fields in blocks),
        *(
            columns(prefix, fields, constants if prefix == "law" else ())
            for prefix, fields in blocks
        ),
        *functions,
        _metric_and_status_codes(),
        LOOP,
    ]
    return "\n\n".join(parts) + "\n"


#: The record layouts of the metric settings and of the actuator, as the kernel reads them.
METRICS_LAYOUT = layout_of(metrics.MetricSpec())
ACTUATOR_LAYOUT = layout_of(ActuatorRecord())


def _metric_functions():
    """The accumulator of :mod:`prescribed.sim.metrics` translated from its source:
    the program and the C names of ``metrics_start``, ``metrics_update`` and
    ``metrics_finish``."""
    fields = METRICS_LAYOUT.fields
    program = Program("metrics", "metrics", fields, lanes=True)
    acc = Arr(1, (metrics.ACC_SIZE,), True)
    period = [Val(REAL_T, "dt"), Val(INT_T, "last")]  # dt (s) and the last step N
    names = {
        "metrics_start": program.translate_entry(
            metrics.metrics_start, [Val(acc, "acc")], "metrics_start"
        ),
        "metrics_update": program.translate_entry(
            metrics.metrics_update,
            [
                Val(acc, "acc"),
                Val(INT_T, "k"),
                *(Val(REAL_T, n) for n in ("t", "z0", "z1", "z2")),
                Val(Arr(1, (3,)), "tau"),
                Val(BOOL_T, "saturated"),
                *period,
                Val(Record(fields), "spec"),
            ],
            "metrics_update",
        ),
        "metrics_finish": program.translate_entry(
            metrics.metrics_finish,
            [
                Val(Arr(1, (metrics.ACC_SIZE,)), "acc"),
                Val(BOOL_T, "completed"),
                *period,
                Val(Arr(1, (metrics.N_METRICS,), True), "out"),
            ],
            "metrics_finish",
        ),
    }
    return program, names


def _actuator_functions():
    """The rotors of :mod:`prescribed.model.actuators` translated from their source: the
    program and the C names of ``allocate``, ``speeds_at`` and ``rotor_torque``."""
    record = Val(Record(ACTUATOR_LAYOUT.fields), "act_p")
    program = Program("actuator", "actuator", ACTUATOR_LAYOUT.fields, lanes=True)
    four, four_out = Arr(1, (4,)), Arr(1, (4,), True)
    names = {
        "allocate": program.translate_entry(
            allocate, [record, Val(Arr(1, (3,)), "tau"), Val(four_out, "cmd")], "actuator_allocate"
        ),
        "speeds_at": program.translate_entry(
            speeds_at,
            [
                record,
                Val(four, "cmd"),
                Val(four, "s0"),
                Val(REAL_T, "elapsed"),
                Val(four_out, "out"),
            ],
            "actuator_speeds_at",
        ),
        "rotor_torque": program.translate_entry(
            rotor_torque, [record, Val(four, "speed")], "actuator_rotor_torque"
        ),
    }
    return program, names


def _rk_step(tableau, size: int, rotors: bool) -> str:
    """``PR_RK_STEP``: one Runge-Kutta step of lane ``l`` written out stage by stage
    (straight-line code, which GCC vectorises; a loop over stages with a stage-dependent
    inner loop it does not), as a macro the lane loop expands.

    The order of operations is :func:`prescribed.sim.kernel._rk_step`'s.
    """
    stages = len(tableau.b)
    lines = [f"double k{s}[PR_NS];" for s in range(stages)]
    held = None  # the stage time whose B d is in d0, d1, d2 (the kernel's one-entry cache)
    for s in range(stages):
        for j in range(size):
            terms = "".join(f" + h * {float(tableau.a[s][m])!r} * k{m}[{j}]" for m in range(s))
            lines.append(f"ys[{j}] = y[{j}][l]{terms};")
        if float(tableau.c[s]) != held:
            held = float(tableau.c[s])
            lines.append(f"PR_DISTURBANCE(t0 + {held!r} * h, &dq, out);")
            for i in range(3):
                row = " + ".join(f"Bl[{3 * i + m}] * out[{m}]" for m in range(3))
                lines.append(f"d{i} = {row};")
        lines.extend(_stage_torque(float(tableau.c[s]), rotors))
        lines.append(f"PR_RHS(ys, u0, u1, u2, d0, d1, d2, Jl, Il, k{s});")
    for j in range(size):
        total = "0.0" + "".join(f" + {float(tableau.b[s])!r} * k{s}[{j}]" for s in range(stages))
        lines.append(f"y[{j}][l] += h * ({total});")
    if size == 7:
        lines.append("{")
        lines.append(
            "    double n = sqrt(y[0][l] * y[0][l] + y[1][l] * y[1][l] + y[2][l] * y[2][l]"
            " + y[3][l] * y[3][l]);"
        )
        lines.extend(f"    y[{j}][l] /= n;" for j in range(4))
        lines.append("}")
    return "#define PR_RK_STEP \\\n" + " \\\n".join(f"    {line}" for line in lines)


def _stage_torque(c: float, rotors: bool) -> list[str]:
    """The torque of one stage: held, or with rotors eq. (3) at the speeds the motors reach
    ``t_stage − t_k`` after the command (``speeds_at`` and ``rotor_torque`` of
    :mod:`prescribed.model.actuators`, translated)."""
    if not rotors:
        return ["u0 = tq[0][l];", "u1 = tq[1][l];", "u2 = tq[2][l];"]
    return [
        "{",
        "    double w[4], u3[3];",
        f"    PR_SPEEDS_AT(&aq, cm, sp0, (t0 + {c!r} * h) - tk, w);",
        "    PR_ROTOR_TORQUE(&aq, w, u3);",
        "    u0 = u3[0];",
        "    u1 = u3[1];",
        "    u2 = u3[2];",
        "}",
    ]


def _metric_and_status_codes() -> str:
    """The accumulator's size and the status codes, from the Python modules that define them."""
    from ..result import Status

    slots = {
        "ACC": metrics.ACC_SIZE,
        "N_METRICS": metrics.N_METRICS,
        "OK": int(Status.OK),
        "DIVERGED": int(Status.DIVERGED),
        "GIMBAL": int(Status.GIMBAL_LOCK),
        "LAW_SINGULAR": int(Status.LAW_SINGULAR),
        "LAW_ERROR": int(Status.LAW_ERROR),
        "TIMEOUT": int(Status.TIMEOUT),
    }
    return "\n".join(f"#define PR_{k} {v}" for k, v in slots.items())
