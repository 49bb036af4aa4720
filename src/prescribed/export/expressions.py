"""Expressions of the translated subset: Python AST expression → typed C expression."""

from __future__ import annotations

import ast
import enum
import math
import numbers
import operator
import re

import numpy as np

from .c_types import BOOL_T, INT_T, REAL, REAL_T, Arr, Py, Record, Scalar, Tup, Val, unify
from .library import HELPERS, MATH, PYTHON_BUILTINS


class SubsetError(Exception):
    """A construct outside the translated subset, at ``node``."""

    def __init__(self, node, what: str):
        super().__init__(what)
        self.node = node
        self.what = what


_BINARY = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/"}
_COMPARE = {ast.Eq: "==", ast.NotEq: "!=", ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">="}
_PYTHON_COMPARE = {
    ast.Eq: operator.eq,
    ast.NotEq: operator.ne,
    ast.Lt: operator.lt,
    ast.LtE: operator.le,
    ast.Gt: operator.gt,
    ast.GtE: operator.ge,
}
_FOLD = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
    ast.Pow: lambda a, b: a**b,
}
_ALLOCATE = (np.empty, np.zeros, np.ones, np.eye)
_FOLDABLE_MODULES = ("numpy", "math")


def literal(value) -> Val:
    """A Python number known at translation time, as a C value."""
    if isinstance(value, bool | np.bool_):
        return Val(BOOL_T, "1" if value else "0", const=bool(value), bounds=(int(value),) * 2)
    if isinstance(value, numbers.Integral):
        v = int(value)
        if not -(2**63) <= v < 2**63:
            raise ValueError(f"the integer {v}, beyond 64 bits")
        return Val(INT_T, f"{v}L" if abs(v) > 2**31 - 1 else str(v), const=v, bounds=(v, v))
    if isinstance(value, complex):
        raise ValueError(f"the complex number {value!r}")
    v = float(value)
    if math.isinf(v):
        text = f"(({REAL})HUGE_VAL)" if v > 0 else f"(-({REAL})HUGE_VAL)"
    elif math.isnan(v):
        text = f"(({REAL})NAN)"
    else:
        text = f"PR_C({v!r})"
    return Val(REAL_T, text, const=v)


def object_name(obj) -> str:
    """A short name for a Python object in a message."""
    module = getattr(obj, "__module__", None) or ""
    name = getattr(obj, "__qualname__", None) or getattr(obj, "__name__", None)
    if name is None:
        return f"a {type(obj).__name__} value"
    return f"{module.split('.')[0]}.{name}" if module.startswith(_FOLDABLE_MODULES) else name


class ExpressionMixin:
    """Expression translation; the statement translator provides the scope and the output."""

    # -- names ---------------------------------------------------------------------------
    def resolve_global(self, name, node) -> Val:
        """A name that is not local: a closure variable, a global or a builtin."""
        env = self.env
        if name in env:
            value = env[name]
        elif name in PYTHON_BUILTINS:
            value = PYTHON_BUILTINS[name]
        else:
            raise SubsetError(node, f"the name {name!r}, which is not defined")
        return self.python_value(value, node)

    def python_value(self, value, node) -> Val:
        if isinstance(value, enum.Enum):
            raise SubsetError(
                node,
                f"the enum member {value!r} (compare with its code, "
                "prescribed.blocks.layout.enum_code)",
            )
        if isinstance(value, numbers.Real | np.bool_) and not isinstance(value, np.ndarray):
            try:
                return literal(value)
            except ValueError as exc:
                raise SubsetError(node, str(exc)) from None
        return Val(Py(value), const=value)

    # -- dispatch ------------------------------------------------------------------------
    def expr(self, node) -> Val:
        method = getattr(self, f"expr_{type(node).__name__.lower()}", None)
        if method is None:
            raise SubsetError(node, _construct(node))
        return method(node)

    def scalar(self, node, what="a number") -> Val:
        v = self.expr(node)
        if isinstance(v.type, Py) and isinstance(v.const, numbers.Real | np.bool_):
            return self.python_value(v.const, node)  # a number known here, as a C literal
        if not isinstance(v.type, Scalar):
            raise SubsetError(node, f"{_kind(v)} where {what} is needed")
        return v

    def expr_constant(self, node):
        if isinstance(node.value, bool | int | float) and node.value is not None:
            return literal(node.value)
        raise SubsetError(node, f"the constant {node.value!r}")

    def expr_name(self, node):
        found = self.lookup(node.id, node)
        if found is not None:
            return found
        return self.resolve_global(node.id, node)

    def expr_attribute(self, node):
        base = self.expr(node.value)
        if isinstance(base.type, Record):
            return self.field(base, node.attr, node)
        if isinstance(base.type, Py):
            try:
                value = getattr(base.const, node.attr)
            except AttributeError:
                raise SubsetError(
                    node, f"{object_name(base.const)}.{node.attr}, which does not exist"
                ) from None
            return self.python_value(value, node)
        raise SubsetError(node, f"the attribute .{node.attr} of {_kind(base)}")

    def field(self, record, name, node):
        for field_name, fmt, shape in record.type.fields:
            if field_name == name:
                c = f"{record.c}->{self.program.member(name)}"
                if shape:
                    return Val(Arr(len(shape), tuple(shape)), c)
                return Val({"?": BOOL_T, "i8": INT_T}.get(fmt, REAL_T), c)
        raise SubsetError(node, f"the parameter p.{name}, which the law's record does not have")

    def expr_tuple(self, node):
        items = [self.expr(e) for e in node.elts]
        types = []
        for item, elt in zip(items, node.elts, strict=True):
            if isinstance(item.type, Py):
                raise SubsetError(elt, f"{_kind(item)} inside a tuple")
            types.append(item.type)
        return Val(Tup(tuple(types)), items=items)

    # -- arithmetic ----------------------------------------------------------------------
    def expr_binop(self, node):
        a, b = self.expr(node.left), self.expr(node.right)
        if self.elementwise is not None and (isinstance(a.type, Arr) or isinstance(b.type, Arr)):
            raise SubsetError(node, "arithmetic on an array that is not a local array")
        for v, n in ((a, node.left), (b, node.right)):
            if not isinstance(v.type, Scalar):
                raise SubsetError(n, f"arithmetic on {_kind(v)}")
        op = type(node.op)
        if a.known and b.known and op in _FOLD:
            try:
                folded = _FOLD[op](a.const, b.const)
            except (ArithmeticError, ValueError):
                folded = None
            if isinstance(folded, complex):
                raise SubsetError(
                    node, f"({a.const!r}) ** ({b.const!r}), a complex number in Python"
                )
            if folded is not None:
                try:
                    return literal(folded)
                except ValueError as exc:
                    raise SubsetError(node, str(exc)) from None
        if op is ast.Pow:
            return self.power(a, b, node)
        if op not in _BINARY:
            raise SubsetError(node, f"the operator {type(node.op).__name__}")
        if op is ast.Div:
            left = a.c if a.type == REAL_T else f"({REAL})({a.c})"
            right = b.c if b.type == REAL_T else f"({REAL})({b.c})"
            return Val(REAL_T, f"({left} / {right})")
        kind = REAL_T if REAL_T in (a.type, b.type) else INT_T
        bounds = _interval(op, _bounds(a), _bounds(b)) if kind == INT_T else None
        return Val(kind, f"({a.c} {_BINARY[op]} {b.c})", bounds=bounds)

    def power(self, a, b, node):
        if b.type != REAL_T:  # an integer exponent: repeated squaring, as the simulator does
            if a.type != REAL_T:
                if not (b.known and b.const >= 0):
                    raise SubsetError(
                        node,
                        "an integer raised to an integer power other than a constant of at least 0",
                    )
                return Val(INT_T, self.helper_call("ipow", [a.c, b.c]))  # Python: an integer
            self.program.helper("powi")
            return Val(REAL_T, f"pr_powi({a.c}, {b.c})")
        return Val(REAL_T, f"PR_POW({a.c}, {b.c})")

    def expr_unaryop(self, node):
        v = self.expr(node.operand)
        if isinstance(v.type, Arr) and self.elementwise is not None:
            raise SubsetError(node, "arithmetic on an array that is not a local array")
        if not isinstance(v.type, Scalar):
            raise SubsetError(node, f"an operator on {_kind(v)}")
        if isinstance(node.op, ast.Not):
            return Val(BOOL_T, f"(!{v.c})", const=(not v.const) if v.known else v.const)
        if isinstance(node.op, ast.USub):
            if v.known:
                return literal(-v.const)
            b = _bounds(v)
            return Val(
                INT_T if v.type == BOOL_T else v.type,
                f"(-{v.c})",
                bounds=(-b[1], -b[0]) if b is not None else None,
            )
        if isinstance(node.op, ast.UAdd):
            return v
        raise SubsetError(node, "the operator ~")

    def expr_boolop(self, node):
        values = [self.scalar(v, "a condition") for v in node.values]
        if any(v.type != BOOL_T for v in values):
            return self.operand_boolop(node, values)
        joiner = " && " if isinstance(node.op, ast.And) else " || "
        return Val(BOOL_T, f"({joiner.join(v.c for v in values)})")

    def operand_boolop(self, node, values):
        """``a or b`` is ``a`` if ``a`` is true, else ``b``; ``a and b`` is ``a`` if ``a`` is
        false, else ``b``: a value of the operands' joined type, not a boolean (Python's
        and Numba's meaning, e.g. ``p.kp or 1.0``). Each operand but the last is read twice
        (tested, then taken), so it may not be a call."""
        kind = values[0].type
        for v in values[1:]:
            kind = unify(kind, v.type)
        for operand in node.values[:-1]:
            if any(
                isinstance(n, ast.Call) and _translated_function(self.expr(n.func).const)
                for n in ast.walk(operand)
            ):
                raise SubsetError(
                    operand,
                    "a call of a function as an operand of and / or "
                    "whose value is not a boolean (assign it to a name first)",
                )
        result = values[-1].c
        for v in reversed(values[:-1]):
            if isinstance(node.op, ast.Or):
                result = f"({v.c} ? {v.c} : {result})"
            else:
                result = f"({v.c} ? {result} : {v.c})"
        if kind == REAL_T:
            result = f"(({REAL}){result})"
        return Val(kind, result)

    def expr_compare(self, node):
        terms = [self.scalar(node.left)]
        parts = []
        for right in node.comparators[:-1]:  # each is read twice: (a < b) && (b < c)
            if any(
                isinstance(n, ast.Call) and _translated_function(self.expr(n.func).const)
                for n in ast.walk(right)
            ):
                raise SubsetError(
                    right,
                    "a call of a function inside a chained comparison "
                    "(Python evaluates it once; assign it to a name first)",
                )
        for op, right in zip(node.ops, node.comparators, strict=True):
            if type(op) not in _COMPARE:
                raise SubsetError(node, f"the comparison {type(op).__name__}")
            terms.append(self.scalar(right))
            parts.append(f"({terms[-2].c} {_COMPARE[type(op)]} {terms[-1].c})")
        if all(t.known for t in terms):  # decided here, as Numba decides it when compiling
            return literal(
                all(
                    _PYTHON_COMPARE[type(op)](a.const, b.const)
                    for op, a, b in zip(node.ops, terms, terms[1:], strict=False)
                )
            )
        return Val(BOOL_T, parts[0] if len(parts) == 1 else f"({' && '.join(parts)})")

    def expr_ifexp(self, node):
        test = self.scalar(node.test, "a condition")
        a, b = self.expr(node.body), self.expr(node.orelse)
        kind = unify(a.type, b.type)
        if isinstance(kind, Scalar):
            return Val(kind, f"({test.c} ? {a.c} : {b.c})")
        if isinstance(kind, Tup) and a.items is not None and b.items is not None:
            items = [
                Val(unify(x.type, y.type), f"({test.c} ? {x.c} : {y.c})")
                for x, y in zip(a.items, b.items, strict=True)
            ]
            return Val(kind, items=items)
        raise SubsetError(
            node, f"a conditional expression choosing between {_kind(a)} and {_kind(b)}"
        )

    # -- indexing ------------------------------------------------------------------------
    def expr_subscript(self, node):
        if isinstance(node.value, ast.Attribute) and node.value.attr == "shape":
            return self.shape_of(node)
        saved, self.elementwise = self.elementwise, None  # a[i] is a number in a[:] = …
        try:
            base = self.expr(node.value)
            if isinstance(base.type, Tup):
                return self.tuple_item(base, node.slice, node)
            if isinstance(base.type, Arr):
                if isinstance(node.slice, ast.Slice):
                    return self.array_slice(base, node.slice, node)
                return Val(REAL_T, self.element(base, node.slice, node))
        finally:
            self.elementwise = saved
        raise SubsetError(node, f"indexing {_kind(base)}")

    def shape_of(self, node):
        base = self.expr(node.value.value)
        index = self.expr(node.slice)
        if not (isinstance(base.type, Arr) and index.known and isinstance(index.const, int)):
            raise SubsetError(node, "a .shape that is not an array's, with a constant index")
        k = index.const
        if base.type.local or (base.dims and k == 0):
            return Val(INT_T, base.dims[k], bounds=(0, math.inf))
        if k < len(base.type.shape) and base.type.shape[k] is not None:
            return literal(base.type.shape[k])
        raise SubsetError(node, "the shape of an array whose length only the caller knows")

    def index(self, node) -> Val:
        v = self.expr(node)
        if not (isinstance(v.type, Scalar) and v.type != REAL_T):
            raise SubsetError(node, f"{_kind(v)} used as an index")
        return v

    def wrapped(self, v: Val, n, node) -> str:
        """Index ``v`` into an axis of length ``n`` (an int, a C expression, or None when
        unknown) as Python reads it: a negative index counts from the end. Where the
        index's bounds are known this is decided here (an index out of the axis either
        way is refused); where not, in the C (``i < 0 ? i + n : i``)."""
        b = _bounds(v)
        if isinstance(n, str):
            self.root.reads.update(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", n))
        if isinstance(n, int) and b is not None and (b[0] >= n or b[1] < -n):
            what = f"index {b[0]}" if b[0] == b[1] else f"an index from {b[0]} to {b[1]}"
            raise SubsetError(node, f"{what} into an axis of length {n}")
        if b is not None and b[0] >= 0:
            return v.c
        if n is None:
            raise SubsetError(
                node, "an index that may be negative into an array whose length is not known here"
            )
        if b is not None and b[1] < 0:
            return str(v.const + n) if v.known and isinstance(n, int) else f"({v.c} + {n})"
        if _CALL.search(v.c):
            raise SubsetError(
                node,
                "an index that may be negative, computed by a call (assign it to a name first)",
            )
        return f"({v.c} < 0 ? {v.c} + {n} : {v.c})"

    def tuple_item(self, base, index_node, node):
        index = self.index(index_node)
        t = base.type
        if index.known:
            k = int(index.const)
            k = k + len(t.items) if k < 0 else k
            if not 0 <= k < len(t.items):
                raise SubsetError(node, f"index {index.const} of a tuple of {len(t.items)}")
            if base.items is not None:
                return base.items[k]
            item = t.items[k]
            offset = base.offset + t.offset(k)
            if isinstance(item, Tup):
                return Val(item, base.c, offset=offset)
            return Val(REAL_T, f"{base.c}[{offset}]")
        if not t.flat:
            raise SubsetError(node, "a tuple of tuples indexed by a variable")
        pointer = self.tuple_pointer(base)
        return Val(REAL_T, f"{pointer}[{self.wrapped(index, len(t.items), index_node)}]")

    def array_slice(self, base, s, node):
        """``a[start:stop]`` of a 1-d argument array: a pointer into it, with the slice's
        length where it is known (a number here, else a C variable set where the slice is
        taken), so that an index into the slice can be read as Python reads it."""
        if s.step is not None or base.type.ndim != 1 or base.type.local:
            raise SubsetError(node, "a slice other than a[start:stop] of a 1-d argument array")
        start = self.index(s.lower) if s.lower is not None else literal(0)
        if _bounds(start) is None or _bounds(start)[0] < 0:
            raise SubsetError(node, "a slice whose start may be negative")
        stop = self.index(s.upper) if s.upper is not None else None
        c = base.c if start.known and start.const == 0 else f"({base.c} + {start.c})"
        shape = base.type.shape
        n = shape[0] if shape and isinstance(shape[0], int) else (base.dims or (None,))[0]
        writable = base.type.writable
        if isinstance(n, int) and start.known and (stop is None or stop.known):
            end = n if stop is None else stop.const + n if stop.const < 0 else stop.const
            length = max(0, max(0, min(end, n)) - min(start.const, n))
            return Val(Arr(1, (length,), writable), c)
        if n is None:
            return Val(Arr(1, (), writable), c)
        length = self.temp("long")
        end = stop.c if stop is not None else str(n)
        self.emit(
            f"{length} = {self.helper_call('slice_length', [start.c, end, str(n)])}; "
            f"(void){length};"
        )  # read only by an index that may be negative
        return Val(Arr(1, (), writable), c, dims=(length,))

    def element(self, base, index_node, node) -> str:
        t = base.type
        parts = index_node.elts if isinstance(index_node, ast.Tuple) else [index_node]
        if len(parts) != t.ndim:
            raise SubsetError(node, f"{len(parts)} indices into a {t.ndim}-d array")
        if t.local or base.dims:
            lengths = list(base.dims)
        else:
            lengths = [d if isinstance(d, int) else None for d in t.shape]
            lengths += [None] * (len(parts) - len(lengths))
        idx = [self.wrapped(self.index(p), n, p) for p, n in zip(parts, lengths, strict=False)]
        if t.local:
            flat = idx[0]
            for dim, i in zip(base.dims[1:], idx[1:], strict=True):
                flat = f"({flat}) * {dim} + {i}"
            return f"{base.c}[{flat}]"
        return base.c + "".join(f"[{i}]" for i in idx)

    # -- calls ---------------------------------------------------------------------------
    def expr_call(self, node):
        fn = self.expr(node.func)
        if not isinstance(fn.type, Py):
            raise SubsetError(node, f"a call of {_kind(fn)}")
        obj = fn.const
        if obj in _ALLOCATE:
            raise SubsetError(
                node, f"{object_name(obj)}() other than as the value of an assignment"
            )
        if _translated_function(obj):
            return self.call_function(obj, node)
        if node.keywords:
            raise SubsetError(node, f"keyword arguments to {object_name(obj)}")
        args = [self.expr(a) for a in node.args]
        if all(a.known for a in args) and _foldable(obj):
            try:
                return literal(obj(*(a.const for a in args)))
            except (TypeError, ValueError, ArithmeticError):
                pass
        return self.builtin_call(obj, args, node)

    def builtin_call(self, obj, args, node):
        for a, n in zip(args, node.args, strict=True):
            if not isinstance(a.type, Scalar):
                raise SubsetError(n, f"{_kind(a)} passed to {object_name(obj)}")
        name = object_name(obj)
        reals = [a.c for a in args]
        if isinstance(obj, np.ufunc) and any(a.type == BOOL_T for a in args):
            raise SubsetError(
                node,
                f"{name} of a boolean (NumPy computes it in reduced "
                "precision; write 1.0 if c else 0.0)",
            )
        if obj is np.fmod and any(a.type != REAL_T for a in args):
            raise SubsetError(  # Numba's integer fmod is an integer, C's fmod a double
                node, "numpy.fmod of an integer (write it with reals, e.g. fmod(a, 3.0))"
            )
        if obj in MATH:
            return Val(REAL_T, f"PR_{MATH[obj].upper()}({', '.join(reals)})")
        if obj is abs:
            kind = args[0].type
            if kind == REAL_T:
                return Val(kind, f"PR_FABS({reals[0]})")
            return Val(INT_T, self.helper_call("iabs", reals))
        if obj in (min, max) and len(args) >= 2:
            return self.min_max(obj is min, args)
        if obj in (np.minimum, np.maximum) and len(args) == 2:
            return Val(REAL_T, self.helper_call(obj.__name__, reals))
        if obj is np.clip and len(args) == 3:
            inner = self.helper_call("maximum", reals[:2])
            return Val(REAL_T, self.helper_call("minimum", [inner, reals[2]]))
        if obj is np.sign and len(args) == 1:
            return Val(REAL_T, self.helper_call("sign", reals))
        if obj in (np.isfinite, math.isfinite) and len(args) == 1:
            return Val(BOOL_T, f"(isfinite({reals[0]}) != 0)")
        if obj in (np.isnan, math.isnan) and len(args) == 1:
            return Val(BOOL_T, f"(isnan({reals[0]}) != 0)")
        if obj in (float, np.float64) and len(args) == 1:
            return Val(REAL_T, f"(({REAL})({reals[0]}))")
        if obj in (np.radians, np.deg2rad, math.radians) and len(args) == 1:
            return Val(REAL_T, f"({reals[0]} * {literal(math.pi / 180.0).c})")
        raise SubsetError(node, f"a call to {name}")

    def min_max(self, is_min, args):
        kind = REAL_T if any(a.type == REAL_T for a in args) else INT_T
        op = "<" if is_min else ">"
        acc = args[0].c
        for a in args[1:]:  # Python's algorithm: the later value replaces if strictly better
            name = f"pr_{'min' if is_min else 'max'}_{'r' if kind == REAL_T else 'i'}"
            ctype = kind.c_type
            self.program.helper(
                name,
                f"{ctype} {name}({ctype} acc, {ctype} v)\n{{\n    return v {op} acc ? v : acc;\n}}",
            )
            acc = f"{name}({acc}, {a.c})"
        return Val(kind, acc)

    def helper_call(self, name, args):
        self.program.helper(name, HELPERS[name])
        return f"pr_{name}({', '.join(args)})"

    def tuple_pointer(self, v: Val) -> str:
        """A C pointer to a tuple's leaves (a compound literal for a tuple written out)."""
        if v.items is None:
            return v.c if v.offset == 0 else f"({v.c} + {v.offset})"
        leaves = self.leaves(v)
        return f"(const {REAL}[{len(leaves)}]){{{', '.join(leaves)}}}"

    def leaves(self, v: Val) -> list:
        """C expressions of a tuple's real leaves, flattened."""
        if isinstance(v.type, Scalar):
            return [v.c]
        if not isinstance(v.type, Tup):
            raise SubsetError(self.node, f"{_kind(v)} inside a tuple of numbers")
        if v.items is None:
            return [f"{v.c}[{v.offset + k}]" for k in range(v.type.size)]
        out = []
        for item in v.items:
            out.extend(self.leaves(item))
        return out


_CALL = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\s*\(")


def _bounds(v: Val):
    """The least and largest value of integer ``v`` where known (booleans are 0 or 1)."""
    if v.bounds is not None:
        return v.bounds
    return (0, 1) if v.type == BOOL_T else None


def _interval(op, a, b):
    """The bounds of ``a op b`` for + − × of integers with bounds ``a`` and ``b``."""
    if a is None or b is None:
        return None
    if op is ast.Add:
        return a[0] + b[0], a[1] + b[1]
    if op is ast.Sub:
        return a[0] - b[1], a[1] - b[0]
    if op is ast.Mult:
        products = [x * y for x in a for y in b]
        if any(math.isnan(x) for x in products):
            return None
        return min(products), max(products)
    return None


def _translated_function(obj) -> bool:
    """Whether a call of ``obj`` is translated from its Python source (a user's function,
    which may write into arrays) rather than written as a C function of numbers."""
    return callable(getattr(obj, "py_func", None)) or (
        hasattr(obj, "__code__")
        and not hasattr(obj, "__self__")
        and getattr(obj, "__module__", "") not in _FOLDABLE_MODULES
    )


def _foldable(obj) -> bool:
    module = getattr(obj, "__module__", None) or type(obj).__module__ or ""
    return module.startswith(_FOLDABLE_MODULES) or obj in (abs, min, max, float, int)


def _kind(v: Val) -> str:
    t = v.type
    if isinstance(t, Scalar):
        return {"real": "a real number", "int": "an integer", "bool": "a boolean"}[t.kind]
    if isinstance(t, Tup):
        return f"a tuple of {len(t.items)}"
    if isinstance(t, Arr):
        return f"a {t.ndim}-d array"
    if isinstance(t, Record):
        return "the parameter record"
    return object_name(v.const)


_NAMES = {
    "List": "a list",
    "Dict": "a dict",
    "Set": "a set",
    "ListComp": "a list comprehension",
    "DictComp": "a dict comprehension",
    "SetComp": "a set comprehension",
    "GeneratorExp": "a generator expression",
    "Lambda": "a lambda",
    "JoinedStr": "an f-string",
    "Starred": "a starred expression",
    "NamedExpr": "an assignment expression (:=)",
    "Await": "await",
    "Yield": "yield",
    "YieldFrom": "yield from",
}


def _construct(node) -> str:
    name = type(node).__name__
    return _NAMES.get(name, f"a Python {name} expression")


def kind_name(v: Val) -> str:
    """How a message names a value's kind."""
    return _kind(v)
