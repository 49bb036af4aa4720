"""Law fields that read the vehicle a law runs on: ``from_plant(quantity)``.

A field declared ``inertia: ArrayField = from_plant("inertia")`` takes the
plant's inertia when the law is bound to a plant and actuator (a scenario, a
simulation, a sweep, a comparison), on every path alike; a value given
explicitly is kept. A law that is not bound (checked, evaluated or exported on
its own) reads the default vehicle: ``Plant()`` and ``RotorParams()``. No field
name means anything by itself; only this marker does.
"""

from __future__ import annotations

import dataclasses
import functools
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

#: What a field can read, and from where.
QUANTITIES = {
    "inertia": "the plant's inertia J, kg·m², shape (3, 3)",
    "actuator_lag": "the motors' time constant, s (0 with the ideal actuator)",
    "arm_length": "the rotors' arm length, m",
    "lift_coefficient": "the rotors' lift coefficient, N·s²",
    "drag_coefficient": "the rotors' drag coefficient, N·m·s²",
    "speed_min": "the rotors' least speed, rad/s",
    "speed_max": "the rotors' greatest speed, rad/s",
    "mass": "the vehicle's mass, kg",
}


@dataclass(frozen=True)
class FromPlant:
    """A law field's default that reads ``quantity`` of the vehicle (see :data:`QUANTITIES`).

    Read as a number or an array where the law is not bound (a C export of the
    law alone, say), it is the default vehicle's value, as in the law's record.
    """

    quantity: str

    def __repr__(self) -> str:
        return f"from_plant({self.quantity!r})"

    def __float__(self) -> float:  # read as a number by a law not bound (an export, a form)
        return float(self.value())

    def __array__(self, dtype=None, copy=None):  # read as an array, likewise
        return np.array(self.value(), dtype=dtype)

    def value(self, plant=None, actuator=None):
        """The quantity of ``plant`` and ``actuator`` (None: the default vehicle's)."""
        if plant is None and actuator is None:
            return _default_value(self.quantity)
        if self.quantity == "inertia":
            return plant.inertia if plant is not None else _default_value("inertia")
        if self.quantity == "actuator_lag":
            return float(getattr(actuator, "time_constant", 0.0))
        rotors = getattr(actuator, "rotors", None)
        if rotors is None:  # the ideal actuator: the default rotors
            return _default_value(self.quantity)
        return float(getattr(rotors, self.quantity))


def from_plant(quantity: str) -> Any:
    """A field default that takes ``quantity`` of the vehicle the law is bound to.

    Parameters
    ----------
    quantity : str
        One of :data:`QUANTITIES`: ``"inertia"`` (kg·m², 3×3), ``"actuator_lag"``
        (s), or a rotor parameter of :class:`~prescribed.RotorParams`
        (``"arm_length"``, ``"lift_coefficient"``, ``"drag_coefficient"``,
        ``"speed_min"``, ``"speed_max"``, ``"mass"``).
    """
    if quantity not in QUANTITIES:
        known = ", ".join(repr(q) for q in QUANTITIES)
        raise ValueError(f"from_plant takes one of {known}, got {quantity!r}")
    return FromPlant(quantity)


def is_from_plant(value) -> bool:
    """Whether ``value`` is a :func:`from_plant` marker."""
    return isinstance(value, FromPlant)


def resolved(value, plant=None, actuator=None):
    """``value``, or the quantity it marks of ``plant`` and ``actuator`` (default vehicle)."""
    return value.value(plant, actuator) if isinstance(value, FromPlant) else value


def marked_fields(cls) -> dict:
    """The quantity each field of ``cls`` whose default is a :func:`from_plant` marker reads,
    by field name (for a study that varies the vehicle but keeps the law's model nominal)."""
    return {
        f.name: f.default.quantity
        for f in dataclasses.fields(cls)
        if f.init and isinstance(f.default, FromPlant)
    }


#: The scenario key each quantity is read from, for the quantities whose law fields keep the
#: nominal vehicle where a study varies that key (:func:`nominal_fields`); the others
#: follow the vehicle each run flies.
VARIED_BY = {"inertia": "plant.inertia", "actuator_lag": "actuator.time_constant"}


def nominal_fields(cls, varied, nominal: Callable[[str], Any]) -> dict:
    """The fields of ``cls`` that keep the nominal vehicle while a study varies it.

    Parameters
    ----------
    cls : type
        A law class.
    varied : collection of str
        The scenario keys the study varies (``"plant.inertia"``, …).
    nominal : callable
        ``quantity → value`` of the nominal vehicle, or None where it has none (then the
        field reads each run's vehicle).

    Returns
    -------
    dict
        Field name → the nominal value, for each field whose default is a
        :func:`from_plant` marker of a quantity that a key in ``varied`` changes
        (see :data:`VARIED_BY`): the law keeps its model while the vehicle it flies changes.
    """
    out = {}
    for f in dataclasses.fields(cls):
        if (
            f.init
            and isinstance(f.default, FromPlant)
            and VARIED_BY.get(f.default.quantity) in varied
        ):
            value = nominal(f.default.quantity)
            if value is not None:
                out[f.name] = value
    return out


def vehicle_values(cls, plant=None, actuator=None) -> dict:
    """The values of ``plant`` and ``actuator`` for the fields of ``cls`` whose default is a
    :func:`from_plant` marker, by field name."""
    return {
        f.name: f.default.value(plant, actuator)
        for f in dataclasses.fields(cls)
        if f.init and isinstance(f.default, FromPlant)
    }


def bind(law, plant=None, actuator=None):
    """``law`` with every field still holding a marker set from ``plant`` and ``actuator``.

    A law without markers is returned as it is; the others are rebuilt, so
    that their ``__post_init__`` checks the vehicle's values (its warnings were
    given when the law was first built, and are not repeated).
    """
    if not dataclasses.is_dataclass(law) or isinstance(law, type):
        return law
    values = {
        f.name: getattr(law, f.name).value(plant, actuator)
        for f in dataclasses.fields(law)
        if f.init and isinstance(getattr(law, f.name, None), FromPlant)
    }
    if not values:
        return law
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return dataclasses.replace(law, **values)


#: How to make the default vehicle's value of each quantity (the model modules add theirs).
_DEFAULTS: dict[str, Callable[[], Any]] = {"actuator_lag": lambda: 0.0}


def define_default(quantity: str, make: Callable[[], Any]) -> None:
    """Declare how to make the default vehicle's ``quantity`` (for the model modules)."""
    _DEFAULTS[quantity] = make
    _default_value.cache_clear()


@functools.cache
def _default_value(quantity: str):
    return _DEFAULTS[quantity]()


__all__ = [
    "QUANTITIES",
    "VARIED_BY",
    "FromPlant",
    "bind",
    "define_default",
    "from_plant",
    "is_from_plant",
    "marked_fields",
    "nominal_fields",
    "resolved",
    "vehicle_values",
]
