"""Python functions → C99 functions, typed per call (specialised by the arguments' types).

A law's ``torque`` and every helper it calls, resolved through the functions'
globals and closures, are parsed with :mod:`ast` and written as static C
functions: tuples of reals become arrays (a helper returning one writes it
through an out-pointer), the parameter record a pointer to the generated
struct, arrays pointers. A helper that returns an array is expanded in place
in its caller (its arrays are C99 variable-length arrays). Anything outside
the subset raises :class:`ExportError` naming the file, line and construct.

A program made with ``deferred`` functions is a copy that leaves them out: every
function of it takes one more argument, ``prescribed_real *pr_defer``, and each call
of a deferred function (which returns nothing) is written as ``*pr_defer = 1.0``
instead, so that the caller knows the step needs the full code
(:mod:`prescribed.sim.backends.lanes_source`).
"""

from __future__ import annotations

import ast
import inspect
import math
import re
import textwrap

from .c_types import BOOL_T, INT_T, REAL, REAL_T, Arr, Py, Record, Scalar, Tup, Val, tuple_of, unify
from .expressions import ExpressionMixin, SubsetError, kind_name, literal
from .library import reserved

_ALLOC_NAMES = ("empty", "zeros", "ones", "eye")


class ExportError(ValueError):
    """A law cannot be written in C; the message names the law, file:line and construct."""


class _InlineError(Exception):
    """The function returns an array: expand it in its caller instead."""


class Program:
    """The C functions one law needs, each specialised once per argument types."""

    def __init__(
        self,
        prefix: str,
        law_name: str,
        fields: tuple,
        record: str | None = None,
        deferred: frozenset = frozenset(),
        lanes: bool = False,
    ):
        self.prefix = prefix
        self.lanes = lanes  # for the lane loops: branch-free forms (the export keeps C's own)
        self.record = record or prefix  # the parameter struct is ``<record>_params``
        self.law_name = law_name
        self.fields = fields
        self.deferred = deferred
        self.functions: dict = {}  # key → (C name, return type)
        self.definitions: list[str] = []  # in dependency order
        # C name → (Python function, definition, whether its body holds a while loop)
        self.sources: dict = {}
        self.helpers: dict[str, str] = {}
        # the interface's own names and the struct's: no translated function takes them
        self.names: set[str] = {f"{p}_{n}" for p in {prefix, self.record} for n in _INTERFACE} | {
            "prescribed_real"
        }
        self.active: list = []
        self.hints: dict = {}  # (function, argument types, Python name) → widest scalar type
        self.members: dict[str, str] = {}
        for name, _, _ in fields:
            c = name
            if reserved(c):
                c = f"f{c}" if c.startswith("_") else f"{c}_"
            while c in self.members.values():
                c = f"{c}_"
            self.members[name] = c

    def member(self, name: str) -> str:
        """The C struct member of parameter ``name`` (a C keyword or macro gets a ``_``)."""
        return self.members.get(name, name)

    def local_prefixes(self) -> tuple:
        """Beginnings a translated local's C name may not have: the generated code's
        (``pr_``, ``tmp``) and those of this program's functions and types."""
        return ("pr_", "PR_", "tmp", f"{self.prefix}_", f"{self.record}_")

    @property
    def storage(self) -> str:
        """How every function of the program is declared: ``static``, and in the lanes
        ``always_inline`` too (GCC vectorises a lane loop only when nothing but
        straight-line code is left in it)."""
        return "static inline __attribute__((always_inline)) " if self.lanes else "static "

    def helper(self, name: str, source: str | None = None) -> None:
        """Emit library helper ``name`` (or ``source``, a definition without its storage
        class) once."""
        from .library import HELPERS

        if name not in self.helpers:
            self.helpers[name] = self.storage + (source or HELPERS[name])

    def unique(self, base: str) -> str:
        name, k = base, 2
        while name in self.names or reserved(name):
            name, k = f"{base}_{k}", k + 1
        self.names.add(name)
        return name

    def fail(self, function, node, what: str):
        file, first = _where(function)
        line = first + getattr(node, "lineno", 1) - 1
        raise ExportError(f"cannot export {self.law_name}: {file}:{line}: {what}")

    def translate_torque(self, function, memory_size: int) -> str:
        """The static C function of the law's torque; returns its C name."""
        args = [
            Val(REAL_T, "t"),
            Val(Arr(1, (6,)), "x"),
            Val(Arr(1, (9,)), "ref"),
            Val(Record(self.fields), "p"),
            Val(Arr(1, (memory_size,), True), "memory"),
            Val(Arr(1, (3,), True), "tau"),
        ]
        name, _ = self.specialise(function, args, None, self.unique(f"{self.prefix}_torque"))
        return name

    def translate_entry(self, function, args, name: str) -> str:
        """The static C function of ``function`` for argument values ``args``; its C name."""
        made, _ = self.specialise(function, args, None, self.unique(name))
        return made

    def specialise(self, function, args, node, name=None):
        key = (function, tuple(_key(a) for a in args))
        if key in self.functions:
            return self.functions[key]
        if function in self.active:
            self.fail(function, node, f"recursion into {function.__qualname__}")
        self.active.append(function)
        try:
            for _ in range(_WIDENINGS):
                saved = self.snapshot()
                translator = FunctionTranslator(self, function, args)
                made = translator.static(
                    name or self.unique(f"{self.prefix}_{function.__name__.strip('_')}")
                )
                if not translator.widened:
                    break
                self.restore(saved)  # a local widened after it was read: again, typed widest
            else:
                self.fail(function, node, "locals whose types do not settle")
        finally:
            self.active.pop()
        self.functions[key] = made[:2]
        self.definitions.append(made[2])
        self.sources[made[0]] = (function, made[2], translator.has_while)
        return made[:2]

    def snapshot(self):
        return (
            dict(self.functions),
            list(self.definitions),
            dict(self.helpers),
            set(self.names),
            dict(self.sources),
        )

    def restore(self, saved) -> None:
        (self.functions, self.definitions, self.helpers, self.names, self.sources) = (
            dict(saved[0]),
            list(saved[1]),
            dict(saved[2]),
            set(saved[3]),
            dict(saved[4]),
        )

    def looping(self, entry: str) -> frozenset:
        """The Python functions, other than ``entry`` (a C name), translated as C functions
        that return nothing and whose body holds a ``while`` loop (their own, or one of a
        helper expanded into them)."""
        returns = dict(self.functions.values())
        return frozenset(
            function
            for name, (function, _, has_while) in self.sources.items()
            if name != entry and returns[name] is None and has_while
        )

    def has_while(self) -> bool:
        """Whether any function of the program holds a ``while`` loop."""
        return any(has_while for _, _, has_while in self.sources.values())


#: Names of the exported interface, after the law's prefix (``<prefix>_step``, …).
_INTERFACE = ("step", "init", "defaults", "params", "state", "pack", "unpack")
#: Translations of one function before its locals' types must have settled.
_WIDENINGS = 32


def _nonnegative(v: Val) -> bool:
    return v.type == INT_T and v.bounds is not None and v.bounds[0] >= 0


def _key(v: Val):
    if isinstance(v.type, Tup):
        return tuple_of(v.type)
    if isinstance(v.type, Arr) and v.dims and not v.type.local:
        return v.type, "length"  # a slice whose length the C knows: passed beside it
    if _nonnegative(v):
        return v.type, "nonnegative"  # an index into the caller's arrays, say
    return v.type if not isinstance(v.type, Py) else Py(v.const)


def _where(function):
    try:
        return inspect.getsourcefile(function), inspect.getsourcelines(function)[1]
    except (OSError, TypeError):
        return getattr(function, "__qualname__", "<unknown>"), 1


def _parse(program, function):
    try:
        source = textwrap.dedent(inspect.getsource(function))
    except (OSError, TypeError):
        program.fail(function, None, f"the source of {function.__qualname__} is not available")
    tree = ast.parse(source)
    node = tree.body[0]
    if not isinstance(node, ast.FunctionDef):
        program.fail(function, node, f"{function.__qualname__} is not a def")
    body = node.body
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
        body = body[1:]  # the docstring
    return node, body


def _env(function) -> dict:
    env = dict(function.__globals__)
    for name, cell in zip(function.__code__.co_freevars, function.__closure__ or (), strict=True):
        env[name] = cell.cell_contents
    return env


def _store_counts(body) -> dict:
    counts: dict[str, int] = {}
    for stmt in body:
        for n in ast.walk(stmt):
            if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store):
                counts[n.id] = counts.get(n.id, 0) + 1
    return counts


def _stored(body) -> set:
    return {
        n.id
        for stmt in body
        for n in ast.walk(stmt)
        if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)
    }


class FunctionTranslator(ExpressionMixin):
    """One Python function written as C, statically or expanded into a caller."""

    def __init__(self, program, function, args, parent=None):
        self.program = program
        self.function = getattr(function, "py_func", function)
        self.env = _env(self.function)
        self.args = args
        self.parent = parent
        self.root = self if parent is None else parent.root
        self.scope: dict[str, Val] = {}
        self.owned: dict[str, list] = {}  # Python name → blocks where its C variable was made
        self.blocks = [0] if parent is None else list(parent.blocks)
        self.base_depth = len(self.blocks)
        self.elementwise = None
        self.fresh_ok = False
        self.result = None
        self.node = None
        self.hint_key = (self.function, tuple(_key(a) for a in args))
        if parent is None:
            self.widened = False
            self.has_while = False  # a while loop in the body, its own or an expanded one's
            self.lines: list = []
            self.decls: dict[str, str] = {}
            self.reads: set[str] = set()
            self.cnames: set[str] = set()
            self.temps = 0
            self.arrays: list = []
        self.tree, self.body = _parse(program, self.function)
        self.assigned = _stored(self.body)
        self.stores = _store_counts(self.body)
        self.aliases: set[str] = set()
        params = [a.arg for a in self.tree.args.args]
        if self.tree.args.vararg or self.tree.args.kwarg or self.tree.args.kwonlyargs:
            self.fail(self.tree, "a function with *args, **kwargs or keyword-only arguments")
        if len(params) != len(args):
            self.fail(
                self.tree,
                f"{self.function.__qualname__} called with {len(args)} "
                f"arguments, it takes {len(params)}",
            )
        self.params = params

    # -- output --------------------------------------------------------------------------
    @property
    def unroll(self) -> str:
        """What precedes a ``for`` loop: in the lanes, GCC's pragma to unroll it (a loop
        left inside a lane loop makes a loop nest, which GCC 12 does not vectorise)."""
        return '_Pragma("GCC unroll 16") ' if self.program.lanes else ""

    def emit(self, text: str) -> list:
        line = [len(self.blocks) - 1, text]
        self.root.lines.append(line)
        return line

    def fail(self, node, what):
        self.program.fail(self.function, node, what)

    def cname(self, python_name: str) -> str:
        base = (
            python_name
            if self.parent is None
            else f"{self.function.__name__.strip('_')}_{python_name}"
        )
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", base):
            self.fail(self.node, f"the name {python_name!r} (C names are ASCII)")
        if reserved(base):
            base = f"v{base}" if base.startswith("_") else f"{base}_"
        while base.startswith(self.program.local_prefixes()):
            base = f"v{base}"
        return self.fresh(base)

    def fresh(self, base: str) -> str:
        """A C name of this function no other has taken: ``base``, else ``base`` numbered."""
        root = self.root
        name, k = base, 2
        while name in root.cnames:
            name, k = f"{base}{k}", k + 1
        root.cnames.add(name)
        return name

    def hint(self, name):
        """The widest scalar type a previous translation gave local ``name`` (or None)."""
        return self.program.hints.get((*self.hint_key, name))

    def widen(self, name, current, t):
        """Give local ``name`` (its value ``current``) the type joining its own and ``t``; the
        function is then translated again with it from the start (Numba types a local once
        for the whole function: ``s = 0`` then ``s += 0.5`` makes s a real throughout)."""
        joined = unify(current.type, t)
        if joined is None or joined == current.type:
            return joined
        self.program.hints[(*self.hint_key, name)] = joined
        self.root.widened = True
        self.declare(current.c, joined.c_type)
        current.type = joined
        return joined

    def temp(self, ctype: str, size: int | None = None) -> str:
        self.root.temps += 1
        name = self.fresh(f"tmp{self.root.temps}")
        self.root.reads.add(name)
        self.declare(name, ctype, size)
        return name

    def declare(self, name, ctype, size=None):
        if size is None:
            init = "PR_C(0.0)" if ctype == REAL else "0"
            self.root.decls[name] = f"{ctype} {name} = {init};"
        else:
            self.root.decls[name] = f"{ctype} {name}[{size}] = {{0}};"

    def lookup(self, name, node):
        v = self.scope.get(name)
        if v is None:
            return None
        made = self.owned.get(name)
        if made is not None and isinstance(v.type, Arr) and v.type.local:
            if self.blocks[: len(made)] != made:
                self.fail(node, f"the array {name!r} used outside the block that made it")
        for word in re.findall(r"[A-Za-z_][A-Za-z0-9_]*", v.c):
            self.root.reads.add(word)
        if self.elementwise is not None and isinstance(v.type, Arr) and v.type.local:
            return Val(REAL_T, f"{v.c}[{self.elementwise}]")
        return v

    # -- functions -----------------------------------------------------------------------
    def static(self, name):
        """Translate as a static C function; returns (name, return type, definition)."""
        params = []
        for pname, v in zip(self.params, self.args, strict=True):
            c = self.cname(pname)
            t = v.type
            if isinstance(t, Scalar):
                params.append(f"{t.c_type} {c}")
                self.scope[pname] = Val(t, c, bounds=(0, math.inf) if _nonnegative(v) else None)
            elif isinstance(t, Tup):
                params.append(f"const {REAL} *{c}")
                self.scope[pname] = Val(tuple_of(t), c)
            elif isinstance(t, Arr):
                if t.local:
                    raise _InlineError
                const = "" if t.writable else "const "
                dims = "".join(f"[{d}]" for d in t.shape[1:]) if t.ndim > 1 else ""
                params.append(
                    f"{const}{REAL} {c}[{t.shape[0]}]{dims}"
                    if t.ndim > 1
                    else f"{const}{REAL} *{c}"
                )
                self.scope[pname] = Val(t, c)
                if v.dims:  # a slice: its length comes beside it
                    length = self.fresh(f"{c}_n")
                    params.append(f"long {length}")
                    self.scope[pname] = Val(t, c, dims=(length,))
            elif isinstance(t, Record):
                params.append(f"const {self.program.record}_params *{c}")
                self.scope[pname] = Val(t, c)
            else:
                self.scope[pname] = v
            self.own_parameter(pname)
        self.returns = None
        self.statements(self.body)
        ret = self.returns
        if self.program.deferred:
            params.append(f"{REAL} *pr_defer")
        if isinstance(ret, Tup):
            params.append(f"{REAL} *pr_ret")
        ctype = ret.c_type if isinstance(ret, Scalar) else "void"
        unused = [p.split()[-1].lstrip("*").split("[")[0] for p in params]
        unused = [u for u in unused if u not in self.reads and u != "pr_ret"]
        body = [f"    {d}" for d in self.decls.values()]
        body += [f"    (void){u};" for u in unused]
        body += [f"    (void){n};" for n in self.decls if n not in self.reads]
        for line, array in self.arrays:
            if array not in self.reads:
                line[1] += f" (void){array};"
        body += ["    " * (depth + 1) + text for depth, text in self.lines]
        signature = _wrap(f"{self.program.storage}{ctype} {name}(", params or ["void"])
        origin = f"/* {self.function.__module__}.{self.function.__qualname__} */"
        return name, ret, f"{origin}\n{signature}\n{{\n" + "\n".join(body) + "\n}"

    def call_function(self, obj, node):
        function = getattr(obj, "py_func", obj)
        if function in self.program.deferred:  # the step needs the full code: say so
            self.root.reads.add("pr_defer")
            self.emit("*pr_defer = PR_C(1.0);")
            return Val(Py(None), const=None)
        try:
            bound = inspect.signature(function).bind(
                *node.args, **{k.arg: k.value for k in node.keywords}
            )
        except TypeError as exc:
            self.fail(node, f"the call of {function.__qualname__}: {exc}")
        args = []
        for p in inspect.signature(function).parameters.values():
            if p.name in bound.arguments:
                args.append(self.expr(bound.arguments[p.name]))
            elif p.default is not inspect.Parameter.empty:
                args.append(self.python_value(p.default, node))
        if not any(isinstance(a.type, Arr) and a.type.local for a in args):
            saved = (
                dict(self.program.functions),
                list(self.program.definitions),
                dict(self.program.helpers),
                set(self.program.names),
            )
            try:
                name, ret = self.program.specialise(function, args, node)
                return self.static_call(name, ret, args)
            except _InlineError:
                (
                    self.program.functions,
                    self.program.definitions,
                    self.program.helpers,
                    self.program.names,
                ) = saved
        return FunctionTranslator(self.program, function, args, self).expand()

    def expr_boolop(self, node):
        """``and`` / ``or`` of conditions. Written ``&`` / ``|`` (every operand evaluated)
        where that cannot differ from ``&&`` / ``||``: all operands are booleans and those
        after the first are :func:`_plain` (no calls; no element the first could be
        guarding). Short-circuits leave boolean selects after if-conversion, which GCC 12
        does not vectorise. Only in the lanes: the exported C keeps ``&&`` / ``||``, which
        a flight controller's build with floating-point traps, or a bool field set to 2,
        needs."""
        if not self.program.lanes:
            return super().expr_boolop(node)
        parts = [self.scalar(v, "a condition") for v in node.values]
        if any(v.type != BOOL_T for v in parts):
            return self.operand_boolop(node, parts)
        guarded = _always_read(node.values[0])
        eager = all(v.type == BOOL_T for v in parts) and all(
            _plain(operand, guarded) for operand in node.values[1:]
        )
        joiner = {ast.And: ("&&", "&"), ast.Or: ("||", "|")}[type(node.op)][eager]
        return Val(BOOL_T, f"({f' {joiner} '.join(v.c for v in parts)})")

    def power(self, a, b, node):
        """``a ** b``; an integer exponent known here is squared out in straight-line code
        (``pr_powi``'s operations, so the same bits, with no loop left for GCC to unroll).
        Only in the lanes; the exported C calls ``pr_powi``."""
        if not (self.program.lanes and b.known and b.type == INT_T and a.type == REAL_T):
            return super().power(a, b, node)
        name = f"pr_powi_{'m' if b.const < 0 else ''}{abs(b.const)}"
        self.program.helper(name, _unrolled_power(name, b.const))
        return Val(REAL_T, f"{name}({a.c})")

    def static_call(self, name, ret, args):
        cargs = []
        for a in args:
            t = a.type
            if isinstance(t, Scalar):
                cargs.append(a.c)
            elif isinstance(t, Tup):
                cargs.append(self.tuple_pointer(a))
            elif isinstance(t, Arr | Record):
                cargs.append(a.c)
                if isinstance(t, Arr) and a.dims and not t.local:
                    cargs.append(a.dims[0])
        if self.program.deferred:
            self.root.reads.add("pr_defer")
            cargs.append("pr_defer")
        if isinstance(ret, Tup):
            out = self.temp(REAL, ret.size)
            self.emit(f"{name}({', '.join([*cargs, out])});")
            return Val(ret, out)
        call = f"{name}({', '.join(cargs)})"
        if isinstance(ret, Scalar):
            return Val(ret, call)
        self.emit(f"{call};")
        return Val(Py(None), const=None)

    def expand(self):
        """Write the function into its caller (it returns an array); returns its value."""
        for pname, v in zip(self.params, self.args, strict=True):
            if isinstance(v.type, Scalar) and not _simple(v.c):
                self.assign_name(pname, v, self.tree)
            else:
                self.scope[pname] = v
                self.own_parameter(pname)
        for k, stmt in enumerate(self.body):
            if isinstance(stmt, ast.Return):
                if k != len(self.body) - 1:
                    self.fail(stmt, "a return before the end of a function that returns an array")
                self.result = self.expr(stmt.value) if stmt.value else Val(Py(None), const=None)
            else:
                self.statement(stmt)
        for node in ast.walk(ast.Module(self.body[:-1], [])):
            if isinstance(node, ast.Return):
                self.fail(node, "a return inside a block of a function that returns an array")
        return self.result if self.result is not None else Val(Py(None), const=None)

    def own_parameter(self, pname):
        """Give a parameter the body assigns a variable of its own, holding the argument.

        Python rebinds the parameter's name: every later read, in whichever branch
        the assignment sits, sees the argument where it was not reassigned (``if s:
        e = min(e, 0.0)``). A number or a tuple is copied into a local first, which
        every assignment then writes; an array, the record or a Python object
        bound to a parameter cannot be rebound (:meth:`assign_name` says so).
        """
        if pname not in self.assigned or pname in self.owned:
            return
        v = self.scope[pname]
        if isinstance(v.type, Scalar | Tup):
            for leaf in self.leaves(v) if isinstance(v.type, Tup) else [v.c]:
                self.root.reads.update(_names(leaf))
            self.assign_name(pname, v, self.tree)

    # -- statements ----------------------------------------------------------------------
    def statements(self, body):
        for stmt in body:
            self.statement(stmt)

    def statement(self, stmt):
        self.node = stmt
        try:
            method = getattr(self, f"stmt_{type(stmt).__name__.lower()}", None)
            if method is None:
                raise SubsetError(stmt, _statement_name(stmt))
            method(stmt)
        except SubsetError as exc:
            self.fail(exc.node, exc.what)

    def block(self, body):
        self.root.temps += 1
        self.blocks.append(self.root.temps)
        try:
            self.statements(body)
        finally:
            self.blocks.pop()

    def stmt_pass(self, stmt):
        pass

    def stmt_break(self, stmt):
        self.emit("break;")

    def stmt_continue(self, stmt):
        self.emit("continue;")

    def stmt_expr(self, stmt):
        if isinstance(stmt.value, ast.Constant) and isinstance(stmt.value.value, str):
            return
        if not isinstance(stmt.value, ast.Call):
            raise SubsetError(stmt, "an expression statement that is not a call")
        v = self.expr(stmt.value)
        if isinstance(v.type, Scalar) and "(" in v.c:
            self.emit(f"(void){v.c};")

    def stmt_if(self, stmt):
        test = self.scalar(stmt.test, "a condition")
        if test.known:  # decided here, as Numba prunes it: only the branch taken is written
            taken = stmt.body if test.const else stmt.orelse
            if taken:
                self.emit("{")
                self.block(taken)
                self.emit("}")
            return
        self.emit(f"if ({test.c}) {{")
        self.block(stmt.body)
        if stmt.orelse:
            self.emit("} else {")
            self.block(stmt.orelse)
        self.emit("}")

    def stmt_while(self, stmt):
        if stmt.orelse:
            raise SubsetError(stmt, "a while ... else")
        test = self.scalar(stmt.test, "a condition")
        self.root.has_while = True
        self.emit(f"while ({test.c}) {{")
        self.block(stmt.body)
        self.emit("}")

    def stmt_for(self, stmt):
        call = stmt.iter
        if not (
            isinstance(call, ast.Call)
            and isinstance(call.func, ast.Name)
            and self.expr(call.func).const is range
            and not call.keywords
            and 1 <= len(call.args) <= 3
        ):
            raise SubsetError(stmt, "a for loop over anything but range(...)")
        if stmt.orelse:
            raise SubsetError(stmt, "a for ... else")
        if not isinstance(stmt.target, ast.Name):
            raise SubsetError(stmt, "a for loop with a target that is not a name")
        if stmt.target.id in _stored(stmt.body):
            raise SubsetError(stmt, "a for loop whose body assigns its variable")
        bounds = [self.index_bound(a) for a in call.args]
        start, stop, step = (
            (literal(0), bounds[0], literal(1))
            if len(bounds) == 1
            else (bounds[0], bounds[1], bounds[2] if len(bounds) == 3 else literal(1))
        )
        if not step.known or step.const == 0:
            raise SubsetError(stmt, "a range whose step is not a constant other than 0")
        if not _simple(stop.c) or _names(stop.c) & _stored(stmt.body):
            fixed = self.temp("long")
            self.emit(f"{fixed} = {stop.c};")
            stop = Val(INT_T, fixed)
        name = stmt.target.id
        var = self.assign_name(name, Val(INT_T, start.c), stmt, emit=False)
        loop_var = self.scope[name]
        loop_var.bounds = _range_bounds(start, stop, step.const)  # in the body (never assigned)
        cmp = "<" if step.const > 0 else ">"
        if _read_outside(self.tree, stmt, name):
            # Python's loop variable keeps the last value it took (none: its value before)
            counter = self.temp("long")
            self.emit(
                f"{self.unroll}for ({counter} = {start.c}; {counter} {cmp} {stop.c}; "
                f"{counter} += {step.c}) {{"
            )
            self.emit(f"    {var} = {counter};")
        else:
            self.emit(
                f"{self.unroll}for ({var} = {start.c}; {var} {cmp} {stop.c}; {var} += {step.c}) {{"
            )
        self.block(stmt.body)
        self.emit("}")
        if self.stores.get(name) != 1 or name in self.params:  # after: maybe an older value
            loop_var.bounds = None

    def index_bound(self, node):
        v = self.scalar(node, "an integer")
        if v.type == REAL_T:
            raise SubsetError(node, "a real number as a range bound")
        return v

    def stmt_return(self, stmt):
        if self.parent is not None:
            raise SubsetError(stmt, "a return inside a block of a function that returns an array")
        if stmt.value is None:
            self.check_return(None, stmt)
            self.emit("return;")
            return
        v = self.expr(stmt.value)
        if isinstance(v.type, Arr) or (v.items and any(isinstance(i.type, Arr) for i in v.items)):
            raise _InlineError
        if isinstance(v.type, Scalar):
            self.check_return(v.type, stmt)
            self.emit(f"return {v.c};")
        elif isinstance(v.type, Tup):
            self.check_return(tuple_of(v.type), stmt)
            for k, leaf in enumerate(self.leaves(v)):
                self.emit(f"pr_ret[{k}] = {leaf};")
            self.emit("return;")
        else:
            raise SubsetError(stmt, f"returning {kind_name(v)}")

    def check_return(self, t, stmt):
        if self.returns is None:
            self.returns = t
            return
        joined = unify(self.returns, t) if t is not None else None
        if joined is None or (isinstance(t, Tup) and t.size != self.returns.size):
            raise SubsetError(stmt, "returns of different kinds in one function")
        self.returns = joined

    def stmt_assign(self, stmt):
        value_node = stmt.value
        if _allocation(self, value_node):
            if len(stmt.targets) != 1 or not isinstance(stmt.targets[0], ast.Name):
                raise SubsetError(stmt, "an array created other than into one name")
            self.allocate(stmt.targets[0].id, value_node)
            return
        target0 = stmt.targets[0]
        if isinstance(target0, ast.Name) and self.is_local_array(target0.id):
            self.array_assign(target0.id, value_node, None)
            return
        value = self.expr(value_node)
        if len(stmt.targets) > 1 and isinstance(value.type, Scalar) and not value.known:
            fixed = self.temp(value.type.c_type)
            self.emit(f"{fixed} = {value.c};")
            value = Val(value.type, fixed)
        self.fresh_ok = (
            len(stmt.targets) == 1
            and isinstance(target0, ast.Name)
            and isinstance(value_node, ast.Call)
        )
        try:
            for target in stmt.targets:
                self.assign(target, value, stmt)
        finally:
            self.fresh_ok = False

    def stmt_augassign(self, stmt):
        op = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/"}.get(type(stmt.op))
        if op is None:
            raise SubsetError(stmt, f"the augmented assignment {type(stmt.op).__name__}=")
        target = stmt.target
        if isinstance(target, ast.Name) and self.is_local_array(target.id):
            self.array_assign(target.id, stmt.value, op)
            return
        value = self.scalar(stmt.value)
        if isinstance(target, ast.Name):
            current = self.lookup(target.id, target)
            if current is None or target.id not in self.owned:
                raise SubsetError(stmt, f"{target.id} {op}= … before {target.id} is assigned")
            if not isinstance(current.type, Scalar):
                raise SubsetError(stmt, f"{target.id} {op}= … on {kind_name(current)}")
            result = REAL_T if op == "/" else unify(current.type, value.type)
            if result == BOOL_T:
                result = INT_T  # True + True is 2
            self.widen(target.id, current, result)
            current.bounds = None
            if op == "/" and value.type != REAL_T:
                value = Val(REAL_T, f"(({REAL})({value.c}))")
            self.emit(f"{current.c} {op}= {value.c};")
        elif isinstance(target, ast.Subscript):
            self.emit(f"{self.store_element(target)} {op}= {value.c};")
        else:
            raise SubsetError(stmt, "an augmented assignment to an attribute")

    def assign(self, target, value, stmt):
        if isinstance(target, ast.Name):
            self.assign_name(target.id, value, stmt)
        elif isinstance(target, ast.Tuple):
            if not isinstance(value.type, Tup) or len(value.type.items) != len(target.elts):
                raise SubsetError(
                    stmt, f"unpacking {kind_name(value)} into {len(target.elts)} names"
                )
            items = [self.tuple_item(value, ast.Constant(k), stmt) for k in range(len(target.elts))]
            targets = {n.id for t in target.elts for n in ast.walk(t) if isinstance(n, ast.Name)}
            written = {self.scope[n].c for n in targets if n in self.scope}
            for k, item in enumerate(items):  # read every value before writing any target
                if isinstance(item.type, Scalar) and _names(item.c) & written:
                    fixed = self.temp(item.type.c_type)
                    self.emit(f"{fixed} = {item.c};")
                    items[k] = Val(item.type, fixed)
            for elt, item in zip(target.elts, items, strict=True):
                self.assign(elt, item, stmt)
        elif isinstance(target, ast.Subscript):
            if not isinstance(value.type, Scalar):
                raise SubsetError(stmt, f"storing {kind_name(value)} into an array element")
            self.emit(f"{self.store_element(target)} = {value.c};")
        else:
            raise SubsetError(stmt, "an assignment to an attribute")

    def store_element(self, target) -> str:
        base = self.expr(target.value)
        if isinstance(base.type, Tup):
            raise SubsetError(target, "an assignment into a tuple")
        if not isinstance(base.type, Arr):
            raise SubsetError(target, f"an assignment into {kind_name(base)}")
        if not base.type.writable:
            raise SubsetError(target, "an assignment into an array the law may only read")
        if isinstance(target.slice, ast.Slice):
            raise SubsetError(target, "an assignment to a slice")
        return self.element(base, target.slice, target)

    def assign_name(self, name, value, stmt, emit=True) -> str:
        t = value.type
        current = self.scope.get(name)
        if isinstance(t, Scalar | Tup) and current is not None and name in self.owned:
            joined = unify(current.type, t)
            if joined is None or (isinstance(t, Tup) and t.size != current.type.size):
                raise SubsetError(
                    stmt, f"{name} given {kind_name(value)} after {kind_name(current)}"
                )
            if isinstance(joined, Scalar):
                self.widen(name, current, t)
            current.bounds = None
            c = current.c
        elif isinstance(t, Scalar | Tup):
            c = self.cname(name)
            if isinstance(t, Tup):
                t = tuple_of(t)
                if self.fresh_result(value, c):
                    self.scope[name] = Val(t, c)
                    self.owned[name] = list(self.blocks)
                    return c
                self.declare(c, REAL, t.size)
            else:
                hint = self.hint(name)
                t = unify(t, hint) if hint is not None else t
                self.declare(c, t.c_type)
            single = self.stores.get(name) == 1 and name not in self.params and t == INT_T
            self.scope[name] = Val(t, c, bounds=value.bounds if single else None)
            self.owned[name] = list(self.blocks)
        else:  # arrays, the record, Python objects: the name stands for the value
            if name in self.params and name not in self.owned and current is not None:
                raise SubsetError(
                    stmt, f"an assignment to the parameter {name}, {kind_name(current)}"
                )
            if name in self.owned or name in self.aliases or self.stores.get(name, 0) > 1:
                raise SubsetError(stmt, f"{name} bound to {kind_name(value)} more than once")
            self.aliases.add(name)
            self.scope[name] = value
            if isinstance(t, Arr) and t.local:
                self.owned[name] = list(self.blocks)
            return value.c
        if emit:
            if isinstance(t, Tup):
                leaves = self.leaves(value)
                if any(c in _names(leaf) for leaf in leaves):  # z = (z[1], z[0])
                    fixed = self.temp(REAL, len(leaves))
                    for k, leaf in enumerate(leaves):
                        self.emit(f"{fixed}[{k}] = {leaf};")
                    leaves = [f"{fixed}[{k}]" for k in range(len(leaves))]
                for k, leaf in enumerate(leaves):
                    self.emit(f"{c}[{k}] = {leaf};")
            else:
                self.emit(f"{c} = {value.c};")
        return c

    def fresh_result(self, value, c) -> bool:
        """Rename the out-array of the call just written to ``c`` (``s = f(...)``)."""
        root = self.root
        if not self.fresh_ok or value.items is not None or value.c not in root.decls:
            return False
        last = root.lines[-1] if root.lines else None
        if last is None or not last[1].endswith(f", {value.c});"):
            return False
        last[1] = last[1][: -len(f"{value.c});")] + f"{c});"
        root.decls[c] = root.decls.pop(value.c).replace(f" {value.c}[", f" {c}[")
        root.reads.add(c)
        return True

    # -- local arrays --------------------------------------------------------------------
    def is_local_array(self, name) -> bool:
        v = self.scope.get(name)
        return v is not None and isinstance(v.type, Arr) and v.type.local

    def allocate(self, name, call):
        if name in self.scope:
            raise SubsetError(call, f"a second array created under the name {name!r}")
        fn = self.expr(call.func).const
        if call.keywords or len(call.args) != 1:
            raise SubsetError(call, f"{fn.__name__}() with arguments other than one shape")
        shape = call.args[0]
        parts = shape.elts if isinstance(shape, ast.Tuple) else [shape]
        if fn is np_eye():
            parts = [shape, shape]
        c = self.cname(name)
        dims = []
        for k, part in enumerate(parts):
            d = self.index_bound(part)
            dims.append(self.fresh(f"{c}_n{k}"))
            self.emit(f"const long {dims[-1]} = {d.c};")
        size = " * ".join(dims)
        line = self.emit(f"{REAL} {c}[{size} > 0 ? {size} : 1];")
        self.root.arrays.append((line, c))
        fill = "PR_C(1.0)" if fn.__name__ == "ones" else "PR_C(0.0)"
        k = self.temp("long")
        self.emit(f"{self.unroll}for ({k} = 0; {k} < {size}; ++{k}) {{ {c}[{k}] = {fill}; }}")
        if fn is np_eye():
            self.emit(
                f"{self.unroll}for ({k} = 0; {k} < {dims[0]}; ++{k}) {{ "
                f"{c}[{k} * {dims[1]} + {k}] = PR_C(1.0); }}"
            )
        self.scope[name] = Val(Arr(len(dims), (None,) * len(dims), True, True), c, dims=tuple(dims))
        self.owned[name] = list(self.blocks)

    def array_assign(self, name, value_node, op):
        target = self.scope[name]
        size = " * ".join(target.dims)
        if op is None and isinstance(value_node, ast.Call):  # a = f(...): copy the result
            value = self.expr(value_node)
            if not (isinstance(value.type, Arr) and value.type.local):
                raise SubsetError(value_node, f"{kind_name(value)} assigned to the array {name}")
            k = self.temp("long")
            self.emit(
                f"{self.unroll}for ({k} = 0; {k} < {size}; ++{k}) {{ "
                f"{target.c}[{k}] = {value.c}[{k}]; }}"
            )
            return
        k = self.temp("long")
        self.elementwise = k
        try:
            value = self.scalar(value_node)
        finally:
            self.elementwise = None
        self.emit(
            f"{self.unroll}for ({k} = 0; {k} < {size}; ++{k}) {{ "
            f"{target.c}[{k}] {op or ''}= {value.c}; }}"
        )


_PLAIN = (
    ast.Compare,
    ast.BoolOp,
    ast.Name,
    ast.Constant,
    ast.Attribute,
    ast.Subscript,
    ast.expr_context,
    ast.cmpop,
    ast.boolop,
    ast.Not,
    ast.USub,
    ast.UAdd,
    ast.Add,
    ast.Sub,
    ast.Mult,
    ast.Div,
    ast.UnaryOp,
    ast.BinOp,
)


def _always_read(node) -> set:
    """The array elements (``ast.dump`` of their subscripts) that evaluating ``node``
    always reads: those of its first operand, down to one without a branch."""
    while isinstance(node, ast.BoolOp):
        node = node.values[0]
    nodes = list(ast.walk(node))
    if not all(isinstance(n, _PLAIN) and not isinstance(n, ast.BoolOp) for n in nodes):
        return set()
    return _reads(node)


def _reads(node) -> set:
    """The subscripts evaluating ``node`` reads whatever the values: a chained comparison
    ``a < b < c`` reads ``c`` only when ``a < b``, so only its first two terms count."""
    if isinstance(node, ast.Compare):
        children = [node.left, node.comparators[0]]
    else:
        children = list(ast.iter_child_nodes(node))
    found = {ast.dump(node)} if isinstance(node, ast.Subscript) else set()
    for child in children:
        found |= _reads(child)
    return found


def _plain(node, guarded: set) -> bool:
    """Whether evaluating ``node`` unconditionally is safe: names, numbers, attributes,
    + − × /, comparisons and ``not``, and only the array elements in ``guarded``."""
    return all(
        isinstance(n, _PLAIN) and (not isinstance(n, ast.Subscript) or ast.dump(n) in guarded)
        for n in ast.walk(node)
    )


def _range_bounds(start, stop, step: int):
    """The least and largest value of ``range(start, stop, step)``'s variable (None where a
    bound is not known)."""
    unknown = (-math.inf, math.inf)
    first, last = start.bounds or unknown, stop.bounds or unknown
    if step > 0:
        found = first[0], last[1] - 1
    else:
        found = last[0] + 1, first[1]
    return None if found == unknown else found


def _read_outside(tree, loop, name: str) -> bool:
    """Whether function ``tree`` reads ``name`` anywhere but in the body of ``loop``."""
    inside = {id(n) for stmt in loop.body for n in ast.walk(stmt)}
    return any(
        isinstance(n, ast.Name)
        and n.id == name
        and isinstance(n.ctx, ast.Load)
        and id(n) not in inside
        for n in ast.walk(tree)
    )


def _unrolled_power(name: str, exponent: int) -> str:
    """The C function ``name(x)`` = x ** ``exponent`` by ``pr_powi``'s repeated squaring."""
    lines, e = [f"    {REAL} r = PR_C(1.0);"], abs(exponent)
    if e == 0:
        lines.append("    (void)x;")
    while True:
        if e & 1:
            lines.append("    r *= x;")
        e >>= 1
        if e == 0:
            break
        lines.append("    x *= x;")
    lines.append(f"    return {'PR_C(1.0) / r' if exponent < 0 else 'r'};")
    body = "\n".join(lines)
    return f"{REAL} {name}({REAL} x)\n{{\n{body}\n}}"


def _wrap(head: str, params: list, width: int = 100) -> str:
    """A C signature ``head`` + params, wrapped under the opening parenthesis."""
    lines, current = [], head
    for k, param in enumerate(params):
        text = param + (", " if k < len(params) - 1 else ")")
        if len(current) + len(text.rstrip()) > width and current.strip() != head.strip():
            lines.append(current.rstrip())
            current = " " * len(head) + text
        else:
            current += text
    lines.append(current.rstrip())
    return "\n".join(lines)


def np_eye():
    import numpy as np

    return np.eye


def _allocation(translator, node) -> bool:
    if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute | ast.Name)):
        return False
    try:
        fn = translator.expr(node.func)
    except SubsetError:
        return False
    import numpy as np

    return isinstance(fn.type, Py) and any(fn.const is getattr(np, n) for n in _ALLOC_NAMES)


def _simple(c: str) -> bool:
    return re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*|-?[0-9]+L?|PR_C\([^()]*\)", c) is not None


def _names(c: str) -> set:
    return set(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", c))


def _statement_name(stmt) -> str:
    names = {
        "With": "a with statement",
        "Try": "a try statement",
        "Raise": "a raise statement",
        "Assert": "an assert statement",
        "Global": "a global statement",
        "Nonlocal": "a nonlocal statement",
        "FunctionDef": "a nested function",
        "ClassDef": "a class definition",
        "Import": "an import",
        "ImportFrom": "an import",
        "Delete": "a del statement",
        "AnnAssign": "an annotated assignment",
        "Match": "a match statement",
    }
    return names.get(type(stmt).__name__, f"a Python {type(stmt).__name__} statement")
