"""Reading a user's YAML file and checking its fields against a typed dataclass schema, before
`yaml_load_typed` reads it: a syntax error, an unknown field or a wrong type is one
ParameterError naming the file, the line or the field's full path."""

import dataclasses
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_load

from locosoil.models.errors import ParameterError


def yaml_error(e) -> str:
    """One line of a YAML error: the line and column, and the problem."""
    mark = getattr(e, "problem_mark", None)
    problem = getattr(e, "problem", None) or str(e).splitlines()[0]
    return f"line {mark.line + 1}, column {mark.column + 1}: {problem}" if mark is not None else problem


def read_yaml_file(path: str, what: str):
    """The YAML data of a user's file; ParameterError naming it (and the line) when it does not
    exist or does not parse."""
    if not Path(path).is_file():
        raise ParameterError(f"{what} {path!r} does not exist")
    try:
        return yaml_load(filename=path)
    except (RuntimeError, yaml.YAMLError) as e:
        raise ParameterError(f"{what} {path}: does not parse as YAML: {yaml_error(e)}") from None


def check_yaml_fields(data, schema, path: str = "", label: str = "", kind: str = "scenario"):
    """Raises ParameterError for a YAML key that `schema` (a dataclass) does not have, naming
    its full path (e.g. `soil.bogus`), and for a mapping where a number or a list is expected.
    `label` prefixes the message (e.g. the file's name)."""
    if not isinstance(data, dict):
        return
    fields = {f.name: f for f in dataclasses.fields(schema)}
    for key, value in data.items():
        where = f"{path}{key}"
        if key not in fields:
            raise ParameterError(f"{label}{where} is an unknown {kind} field: allowed {', '.join(fields)}"
                                 + (f" under {path[:-1]}" if path else ""))
        ftype = _Resolved(schema, fields[key])
        container = _Container(ftype)
        if container is not None:
            _CheckContainer(label, where, value, *container, kind)
            continue
        sub = next((t for t in (ftype, *getattr(ftype, "__args__", ())) if dataclasses.is_dataclass(t)), None)
        if sub is not None:
            if not isinstance(value, dict) and value is not None:
                raise ParameterError(f"{label}{where} = {value!r} is out of range: allowed a mapping of "
                                     f"{', '.join(f.name for f in dataclasses.fields(sub))}")
            check_yaml_fields(value or {}, sub, where + ".", label, kind)
        elif isinstance(value, dict):
            raise ParameterError(f"{label}{where} = {value!r} is out of range: allowed a value, not a mapping")
        elif value is not None:
            try:
                check_yaml_type(where, value, ftype)
            except ParameterError as e:
                raise ParameterError(f"{label}{e}") from None


def _Resolved(schema, field):
    """The field's type, evaluated when the schema's module uses postponed annotations."""
    if isinstance(field.type, str):
        import typing

        return typing.get_type_hints(schema)[field.name]
    return field.type


def _Container(ftype):
    """("list" | "dict", element type) of a List[...] / Dict[str, ...] field (Optional or not) whose
    elements are dataclasses, strings or numbers; None otherwise (a list of numbers is a scalar's)."""
    for t in (ftype, *getattr(ftype, "__args__", ())):
        origin = getattr(t, "__origin__", None)
        if origin in (list, dict):
            element = t.__args__[-1]
            if origin is dict or dataclasses.is_dataclass(element) or element is str:
                return ("list" if origin is list else "dict"), element
    return None


def _CheckContainer(label, where, value, shape, element, kind):
    if value is None:
        return
    if shape == "list" and not isinstance(value, list):
        raise ParameterError(f"{label}{where} = {value!r} is out of range: allowed a list")
    if shape == "dict" and not isinstance(value, dict):
        raise ParameterError(f"{label}{where} = {value!r} is out of range: allowed a mapping")
    items = enumerate(value) if shape == "list" else value.items()
    for k, item in items:
        at = f"{where}[{k}]" if shape == "list" else f"{where}.{k}"
        if dataclasses.is_dataclass(element):
            if not isinstance(item, dict):
                raise ParameterError(f"{label}{at} = {item!r} is out of range: allowed a mapping of "
                                     f"{', '.join(f.name for f in dataclasses.fields(element))}")
            check_yaml_fields(item, element, at + ".", label, kind)
        else:
            try:
                check_yaml_type(at, item, element)
            except ParameterError as e:
                raise ParameterError(f"{label}{e}") from None


def check_yaml_type(where: str, value, ftype):
    """A YAML scalar or list against a field type (float, int, str, bool, list[float], Optional)."""
    args = [a for a in getattr(ftype, "__args__", ()) if a is not type(None)]
    base = args[0] if getattr(ftype, "__origin__", None) is not list and args else ftype
    origin = getattr(base, "__origin__", None)
    def is_num(x):  # YAML 1.1 reads 5.0e6 (no exponent sign) as a string; Drake converts it
        if isinstance(x, str):
            try:
                float(x)
                return True
            except ValueError:
                return False
        return isinstance(x, (int, float)) and not isinstance(x, bool)

    if base is float and not is_num(value):
        raise ParameterError(f"{where} = {value!r} is out of range: allowed a number")
    if base is int and not (isinstance(value, int) and not isinstance(value, bool)):
        raise ParameterError(f"{where} = {value!r} is out of range: allowed an integer")
    if base is str and not isinstance(value, str):
        raise ParameterError(f"{where} = {value!r} is out of range: allowed a string")
    if base is bool and not isinstance(value, bool):
        raise ParameterError(f"{where} = {value!r} is out of range: allowed true or false")
    if origin is list and not (isinstance(value, list) and all(is_num(x) for x in value)):
        raise ParameterError(f"{where} = {value!r} is out of range: allowed a list of numbers")


