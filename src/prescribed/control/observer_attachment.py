"""A law with a disturbance observer attached: τ = τ_law − f̂ (see :mod:`.disturbance_observers`).

Any law accepts this compensation term, because every law's torque enters
eq. (1) beside the disturbance: with J ω̇ = −ω×Jω + τ + f, subtracting the
observer's f̂ leaves the law only f − f̂ to fight.

:func:`with_observer` makes, from a law class, a subclass with four more
fields (``observer``, ``observer_order``, ``observer_bandwidth``,
``observer_lag``; and ``observer_inertia`` for the observer's model when the
law has no 3×3 ``inertia`` of its own). Its torque is::

    f̂_k = observer(t_k, x_k)                (memory[:OBSERVER_MEMORY])
    τ_k = law.torque(t_k, x_k, …) − f̂_k     (the law's own memory after it)
    observer.record(t_k, x_k, τ_k)

written as an ordinary law (``@law(memory_size=…)``), so it runs, checks,
caches and sweeps like any other. The kinds ``"<kind>+eso"`` and
``"<kind>+ndo"`` name it in scenario files and on the command line.
"""

from __future__ import annotations

import dataclasses
import hashlib
import inspect

import numba
import numpy as np

from .._checks import enum_member, inertia_matrix, positive_scalar
from .._from_plant import from_plant, is_from_plant
from ..blocks.entry import jit_options
from .disturbance_observers import ESO_ORDERS, OBSERVER_MEMORY, ObserverKind, estimate, record
from .law import law, spec_of_class, torque_function

#: The observer's parameters, as fields of every observed law.
OBSERVER_FIELDS = ("observer", "observer_order", "observer_bandwidth", "observer_lag")

_MADE: dict[tuple, type] = {}


def _is_observed(cls) -> bool:
    return "__prescribed_observed__" in cls.__dict__


def inner_law(cls) -> type | None:
    """The law class an observed class was made from (None for other classes)."""
    return cls.__dict__.get("__prescribed_observed__")


def with_observer(
    law_cls: type,
    observer: ObserverKind | str = "eso",
    *,
    name: str | None = None,
    doc: str | None = None,
    defaults: dict | None = None,
) -> type:
    """The law class ``law_cls`` with a disturbance observer attached (made once per arguments).

    Parameters
    ----------
    law_cls : type
        A class registered with :func:`~prescribed.law`.
    observer : ObserverKind or str
        The default of the ``observer`` field, ``"eso"`` or ``"ndo"``.
    name : str, optional
        The new class's name (in the law's module). Default: a name made from
        the law's, the observer's and the defaults.
    doc : str, optional
        Its docstring.
    defaults : dict, optional
        New defaults for fields, the law's or the observer's, by name.

    Returns
    -------
    type
        A law class (a subclass of ``law_cls``) whose instances take the law's
        fields and ``observer`` (``"eso"`` or ``"ndo"``), ``observer_order``
        (ESO order 2-4, default 3), ``observer_bandwidth`` (rad/s, default 50)
        and ``observer_lag`` (s, the actuator lag the observer models, default
        the actuator's, see :func:`~prescribed.from_plant`). The observer's
        inertia model is the law's ``inertia`` when that is a 3×3 matrix, else
        a field ``observer_inertia`` (kg·m², default the plant's) of its own.
    """
    spec = spec_of_class(law_cls)
    if _is_observed(law_cls):
        raise TypeError(f"{law_cls.__qualname__} already has an observer")
    kind = enum_member(ObserverKind, observer, "observer")
    given = dict(defaults or {})
    key = (law_cls, kind, name, repr(sorted(given.items())))
    if key in _MADE:
        return _MADE[key]
    fields = {f.name for f in dataclasses.fields(law_cls)}
    clash = fields & set(OBSERVER_FIELDS)
    if clash:
        raise TypeError(f"{law_cls.__qualname__} already has fields {sorted(clash)}")
    model = "inertia" if _has_matrix_inertia(law_cls, fields) else "observer_inertia"
    unknown = set(given) - fields - set(OBSERVER_FIELDS) - {model}
    if unknown:
        raise TypeError(f"{law_cls.__qualname__} has no field {sorted(unknown)[0]!r}")
    own = {
        "observer": (ObserverKind, kind),
        "observer_order": (int, 3),
        "observer_bandwidth": (float, 50.0),
        "observer_lag": (float, from_plant("actuator_lag")),
    }
    if model not in fields:
        own[model] = (np.ndarray, from_plant("inertia"))
    types = {f.name: f.type for f in dataclasses.fields(law_cls)}
    metadata = {f.name: f.metadata for f in dataclasses.fields(law_cls)}  # tune ranges, …
    extra: list = [
        (field, kind_, dataclasses.field(default=given.pop(field, value)))
        for field, (kind_, value) in own.items()
    ]
    extra += [
        (field, types[field], dataclasses.field(default=value, metadata=metadata[field]))
        for field, value in given.items()
    ]
    torque = _torque(law_cls, spec.compiled, model == "inertia")
    added = model if model not in fields else None

    def post_init(self):
        parent = getattr(law_cls, "__post_init__", None)
        if parent is not None:
            parent(self)
        check_observer(self, added)

    def reduce(self):  # rebuilt through with_observer, so it unpickles in any process
        values = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.init}
        return _rebuild, (law_cls, kind.value, name, defaults, values)

    title = name or f"{law_cls.__name__}WithObserver"
    namespace = {
        "torque": staticmethod(torque),
        "__post_init__": post_init,
        "__reduce__": reduce,
        "__doc__": (
            doc or f"{law_cls.__name__} with a disturbance observer (see prescribed.with_observer)."
        )
        + _observer_parameters(law_cls, added),
    }
    made = dataclasses.make_dataclass(
        title, extra, bases=(law_cls,), frozen=True, eq=False, namespace=namespace
    )
    setattr(made, "__prescribed_observed__", law_cls)  # noqa: B010  (read by inner_law)
    setattr(made, "__prescribed_depends__", (law_cls,))  # noqa: B010  (read by prescribed.blocks.compile)
    _place(made, law_cls, name, kind, key[3])
    registered = law(
        made,
        memory_size=OBSERVER_MEMORY + spec.memory_size,
        compiled=spec.compiled,
        euler_singular=spec.euler_singular,
    )
    _MADE[key] = registered
    return registered


def _has_matrix_inertia(law_cls, fields) -> bool:
    """Whether the law's own ``inertia`` is a 3×3 matrix (what the observer's model needs)."""
    if "inertia" not in fields:
        return False
    try:
        inertia = law_cls().inertia
    except Exception:  # the law needs arguments, or rejects its defaults: keep a model apart
        return False
    if is_from_plant(inertia):
        return inertia.quantity == "inertia"
    return np.shape(inertia) == (3, 3)


def _torque(law_cls, compiled: bool, shared_inertia: bool):
    """The observed law's torque: f̂ from the observer, the law's τ, τ − f̂, then record."""
    raw = inspect.getattr_static(law_cls, "torque").__func__
    inner = torque_function(law_cls) if compiled else raw  # plain Python stays Python

    def law_model(p):
        return p.inertia

    def own_model(p):
        return p.observer_inertia

    model = law_model if shared_inertia else own_model
    if compiled:
        model = numba.njit(**jit_options(), inline="always")(model)

    def torque(t, x, ref, p, memory, tau):
        J = model(p)
        f0, f1, f2 = estimate(
            t, x, p.observer, p.observer_order, p.observer_bandwidth, p.observer_lag, J, memory
        )
        inner(t, x, ref, p, memory[OBSERVER_MEMORY:], tau)
        tau[0] -= f0
        tau[1] -= f1
        tau[2] -= f2
        record(t, x, tau, J, memory)

    return torque


def _rebuild(law_cls, kind, name, defaults, values):
    return with_observer(law_cls, kind, name=name, defaults=defaults)(**values)


def _observer_parameters(law_cls, added: str | None) -> str:
    """The numpydoc section of the fields an observer adds to ``law_cls``'s."""
    rows = [
        ("observer : ObserverKind", 'The disturbance observer, ``"eso"`` or ``"ndo"``.'),
        ("observer_order : int", "Order of the extended state observer, 2 to 4."),
        ("observer_bandwidth : float", "Bandwidth of the observer, rad/s."),
        (
            "observer_lag : float",
            "The actuator lag the observer models, s; default the actuator's.",
        ),
    ]
    if added:
        rows.append((f"{added} : array_like, shape (3, 3)", "The observer's model of J, kg·m²."))
    body = "\n".join(f"{head}\n    {text}" for head, text in rows)
    return (
        f"\n\nThe law's own fields are those of "
        f":class:`{law_cls.__module__}.{law_cls.__qualname__}`; the observer adds these.\n\n"
        f"Other Parameters\n----------------\n{body}\n"
    )


def _place(made, law_cls, name, kind, defaults_key):
    """Name the class: ``name`` in the law's module, else a name made from the law's
    module, class, observer and defaults (kept in this module). Nothing imports it by
    this name: its instances pickle through :func:`with_observer` and its entry point is
    cached by its code (:mod:`prescribed.blocks.compile`)."""
    if name is not None:
        made.__module__ = law_cls.__module__
        made.__qualname__ = name
        return
    text = f"{law_cls.__module__}:{law_cls.__qualname__}:{defaults_key}"
    tag = hashlib.sha256(text.encode()).hexdigest()[:12]
    made.__module__ = __name__
    made.__qualname__ = f"_observed_{law_cls.__name__}_{kind.value}_{tag}"


def check_observer(obj, added_model: str | None = "inertia") -> None:
    """Validate and normalise the observer fields of an observed law (for __post_init__).

    ``added_model`` names the inertia field the observer added (normalised to
    3×3 here); a law's own ``inertia`` is left to the law.
    """
    kind = enum_member(ObserverKind, obj.observer, "observer")
    object.__setattr__(obj, "observer", kind)
    order = obj.observer_order
    if (
        isinstance(order, bool)
        or not isinstance(order, int | np.integer)
        or (order not in ESO_ORDERS)
    ):
        raise ValueError(
            f"observer_order must be one of {', '.join(map(str, ESO_ORDERS))}, got {order!r}"
        )
    object.__setattr__(obj, "observer_order", int(order))
    object.__setattr__(
        obj, "observer_bandwidth", positive_scalar(obj.observer_bandwidth, "observer_bandwidth")
    )
    if not is_from_plant(obj.observer_lag):  # a marker is set when the law is bound
        object.__setattr__(
            obj, "observer_lag", positive_scalar(obj.observer_lag, "observer_lag", allow_zero=True)
        )
    if added_model is not None and not is_from_plant(getattr(obj, added_model)):
        object.__setattr__(obj, added_model, inertia_matrix(getattr(obj, added_model), added_model))


__all__ = ["OBSERVER_FIELDS", "check_observer", "inner_law", "with_observer"]
