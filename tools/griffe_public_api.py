"""Griffe extension: the public names of ``prescribed`` as a user reads them.

Static analysis sees a few public names as the expressions that build them. This
extension (``extensions`` of mkdocstrings' Python handler, mkdocs.yml) looks each name
of ``prescribed.__all__`` up at run time and gives the API reference the object it is:

* a class built by a call (``PTObserver = with_observer(PTScaling, …)``) becomes that
  class, headed by its name and bases;
* a name that static analysis takes for a module of the same name (the function
  ``law``, which shadows the module ``prescribed.control.law``) points at the object;
* a dataclass's *Parameters* table gets a row for each field its docstring leaves out,
  described (with units) by the class of its MRO that documents it, and each row the
  default of its own field (griffe gives ``speed_min, speed_max : float`` one default);
* a constant is annotated with its value's type (``TABLEAUS: dict[str, Tableau]``), and
  a mapping of names to classes (``CONTROLLERS``) lists them in a table;
* an enum lists its members in a table, each value with its ``#:`` comment.

Throughout the package, an attribute without a docstring takes its ``#:`` comment as
one, and Sphinx roles read as code (``:class:`~prescribed.Plant``` as ``Plant``).
"""

from __future__ import annotations

import dataclasses
import enum
import importlib
import inspect
import re
from collections.abc import Iterator
from typing import Any

import griffe

_FIELD_SECTIONS = (griffe.DocstringSectionKind.parameters, griffe.DocstringSectionKind.attributes)
_ROLE = re.compile(r":(?:class|func|meth|mod|data|attr|obj|exc|const):`(~?)\.?([^`]+)`")
_LITERAL_BLOCK = re.compile(r"(\S)::\n")  # reST "text::" before a code block reads "text:"


def _readable(text: str) -> str:
    def code(match: re.Match) -> str:
        shown = match.group(2).rsplit(".", 1)[-1] if match.group(1) else match.group(2)
        return f"``{shown}``"

    return _LITERAL_BLOCK.sub(r"\1:\n", _ROLE.sub(code, text))


def _docstring(text: str, obj: griffe.Object, loader: griffe.GriffeLoader) -> griffe.Docstring:
    return griffe.Docstring(
        _readable(text),
        parser=loader.docstring_parser,
        parser_options=loader.docstring_options,
        parent=obj,
    )


def _own_members(obj: griffe.Object) -> Iterator[griffe.Object]:
    """``obj`` and every object defined under it (aliases are not followed)."""
    yield obj
    for member in obj.members.values():
        if not member.is_alias:
            yield from _own_members(member)


def _comment(attr: griffe.Object) -> str | None:
    """The ``#:`` comment after an attribute's assignment, else the ``#:`` lines above it."""
    if not attr.lineno or attr.filepath not in attr.lines_collection:
        return None
    lines = attr.lines_collection[attr.filepath]
    _, marker, trailing = lines[attr.lineno - 1].partition("#:")
    if marker:
        return trailing.strip()
    above: list[str] = []
    for line in reversed(lines[: attr.lineno - 1]):
        if not line.strip().startswith("#:"):
            break
        above.insert(0, line.strip()[2:].strip())
    return " ".join(above) or None


def _type_name(value: Any) -> str:
    """A short annotation for a constant: ``tuple[str, ...]``, ``dict[str, Tableau]``, …"""
    if isinstance(value, tuple) and value and len({_type_name(v) for v in value}) == 1:
        item = _type_name(value[0])
        return (
            f"tuple[{', '.join([item] * len(value))}]" if len(value) <= 3 else f"tuple[{item}, ...]"
        )
    if isinstance(value, dict) and value:
        keys = {_type_name(k) for k in value}
        items = {"type" if isinstance(v, type) else _type_name(v) for v in value.values()}
        if len(keys) == len(items) == 1:
            return f"dict[{keys.pop()}, {items.pop()}]"
    return type(value).__name__


def _shown(value: Any) -> str:
    """A field's default as a user would write it (``AfterDeadline.KEEP``, ``(21.4872, …)``)."""
    if isinstance(value, enum.Enum):
        return f"{type(value).__name__}.{value.name}"
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, tuple):
        return f"({', '.join(map(_shown, value))}{',' if len(value) == 1 else ''})"
    return repr(value)


def _static(obj: Any, loader: griffe.GriffeLoader) -> griffe.Object | None:
    """The statically loaded object where ``obj`` (a class or function) was defined."""
    try:
        return loader.modules_collection.get_member(f"{obj.__module__}.{obj.__qualname__}")
    except (AttributeError, KeyError):
        return None


def _members_table(cls: griffe.Class, runtime: type[enum.Enum]) -> None:
    """Append a *Members* table to an enum's docstring: each value and its ``#:`` comment."""
    rows = []
    for name, member in runtime.__members__.items():
        comment = _comment(cls.members[name]) if name in cls.members else None
        text = f"``{member.value!r}``" + (f": {comment}" if comment else "")
        kind = type(member.value).__name__
        rows.append(griffe.DocstringAttribute(name, annotation=kind, description=_readable(text)))
    if cls.docstring is not None:
        cls.docstring.parsed.append(griffe.DocstringSectionAttributes(rows, title="Members:"))


def _classes_table(attr: griffe.Object, classes: dict, public: set[str]) -> None:
    """Append a table to a constant mapping names to classes: each name, class and summary."""
    rows = []
    for key, cls in classes.items():
        summary = _readable(inspect.getdoc(cls) or "").split("\n\n")[0].rstrip(":")
        where = attr.package.name if cls.__name__ in public else cls.__module__
        name = griffe.ExprName(cls.__name__, parent=where)
        rows.append(griffe.DocstringAttribute(key, annotation=name, description=summary))
    if attr.docstring is not None:
        attr.docstring.parsed.append(griffe.DocstringSectionAttributes(rows, title="Entries:"))


def _field_docs(cls: type, loader: griffe.GriffeLoader) -> dict[str, Any]:
    """Each documented field's docstring entry, from the nearest class of the MRO."""
    found: dict[str, Any] = {}
    for base in cls.__mro__:
        static = _static(base, loader)
        for section in static.docstring.parsed if static and static.docstring else ():
            if section.kind in _FIELD_SECTIONS:
                for entry in section.value:
                    found.setdefault(entry.name, entry)
    return found


def _fields_table(obj: griffe.Class, cls: type, loader: griffe.GriffeLoader) -> None:
    """Give a dataclass's *Parameters* a row for each field its docstring leaves out,
    described by the class of its MRO that documents it, with its default."""
    if obj.docstring is None:
        obj.docstring = _docstring("", obj, loader)
    sections = obj.docstring.parsed
    listed = {e.name for s in sections if s.kind in _FIELD_SECTIONS for e in s.value}
    documented = _field_docs(cls, loader)
    rows = []
    for field in dataclasses.fields(cls):
        if not field.init or field.name in listed:
            continue
        doc = documented.get(field.name)
        kind = field.type if isinstance(field.type, str) else field.type.__name__
        rows.append(
            griffe.DocstringParameter(
                field.name,
                description=doc.description if doc else "",
                annotation=doc.annotation if doc and doc.annotation else kind,
                value=None if field.default is dataclasses.MISSING else _shown(field.default),
            )
        )
    parameters = next((s for s in sections if s.kind is _FIELD_SECTIONS[0]), None)
    if parameters is None and rows:
        sections.append(griffe.DocstringSectionParameters(rows))
    elif rows:
        parameters.value.extend(rows)


def _made_class(attr: griffe.Object, cls: type, loader: griffe.GriffeLoader) -> griffe.Class:
    """The class ``cls`` that the expression of ``attr`` built, for the attribute's place."""
    bases = [
        griffe.ExprName(b.__qualname__, parent=b.__module__)
        for b in cls.__bases__
        if b is not object
    ]
    made = griffe.Class(attr.name, bases=bases, lineno=attr.lineno, endlineno=attr.endlineno)
    made.docstring = _docstring(inspect.cleandoc(cls.__doc__ or ""), made, loader)
    if dataclasses.is_dataclass(cls):
        made.labels.add("dataclass")
    return made


def _signature_defaults(obj: griffe.Object) -> None:
    """Each documented parameter's default from the signature (griffe gives the parameters
    of a shared entry, ``speed_min, speed_max : float``, the default of the first)."""
    function = obj.members.get("__init__") if obj.is_class else obj
    if not obj.docstring or function is None or not function.is_function:
        return
    for section in obj.docstring.parsed:
        if section.kind is griffe.DocstringSectionKind.parameters:
            for parameter in section.value:
                if parameter.name in function.parameters:
                    parameter.value = function.parameters[parameter.name].default


class PublicAPI(griffe.Extension):
    """Give each name of a package's ``__all__`` the object it is at run time."""

    def __init__(self, package: str = "prescribed") -> None:
        self.package = package

    def on_module(self, *, mod: griffe.Module, loader: griffe.GriffeLoader, **kwargs) -> None:
        """Run once the package is loaded and its dataclasses have their ``__init__``."""
        if mod.path != self.package:
            return
        for obj in _own_members(mod):
            if obj.docstring:
                obj.docstring.value = _readable(obj.docstring.value)
            elif obj.is_attribute and not obj.parent.is_class and (comment := _comment(obj)):
                obj.docstring = _docstring(comment, obj, loader)
        runtime = importlib.import_module(self.package)
        public = set(runtime.__all__)
        for name in runtime.__all__:
            value = getattr(runtime, name)
            target = self._fix(mod, name, value, loader)
            if isinstance(value, enum.EnumMeta):
                _members_table(target, value)
            elif isinstance(value, dict) and value and all(map(inspect.isclass, value.values())):
                _classes_table(target, value, public)
            _signature_defaults(target)
            if inspect.isclass(value) and dataclasses.is_dataclass(value):
                _fields_table(target, value, loader)

    def _fix(self, pkg: griffe.Module, name: str, value: Any, loader: griffe.GriffeLoader):
        """The object ``name`` is, in place of the expression that made it."""
        member = pkg.members[name]
        target = member.final_target if member.is_alias else member
        if not (inspect.isclass(value) or inspect.isfunction(value)):
            if target.is_attribute and target.annotation is None:
                target.annotation = _type_name(value)
            return target
        static = _static(value, loader)
        if static is not None and static.path != target.path:
            pkg.set_member(name, griffe.Alias(name, static.path))
            return static
        if static is None and target.is_attribute and inspect.isclass(value):
            made = _made_class(target, value, loader)
            target.parent.set_member(target.name, made)
            return made
        return target
