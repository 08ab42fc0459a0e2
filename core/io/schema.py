"""JSON Schema validation with one-line messages naming the field path.

Schemas are JSON Schema Draft 2020-12 (checked with ``jsonschema``), either a
``dict`` or the name of a bundled schema file ``core/io/schemas/<name>.schema.json``.
Two keywords of our own:

``x-message``
    the text shown when a type, range or enum check of that (sub)schema fails,
    e.g. ``"fps": {"type": "number", "exclusiveMinimum": 0, "x-message": "must be
    a positive number"}`` gives ``clip file: fps: must be a positive number``.
``x-number-matrix``
    ``{"width": n or null, "max_abs": m, "min_rows": k}``: the instance is a list
    of at least ``k`` rows, each a list of ``n`` numbers (not booleans) with
    ``|v| <= m``.  Checked in one pass without a per-number schema walk, so a
    clip of 100,000 values validates in milliseconds.
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import jsonschema
from jsonschema.exceptions import ValidationError, best_match

from ..errors import FormatError

SCHEMA_DIR = Path(__file__).resolve().parent / "schemas"


def _matrix(validator, spec, instance, schema):
    if not isinstance(instance, list):
        return   # the "type" keyword reports it
    if len(instance) < spec.get("min_rows", 0):
        yield ValidationError(f"must hold at least {spec['min_rows']} row(s)")
        return
    width, big = spec.get("width"), spec.get("max_abs", 1e300)
    for i, row in enumerate(instance):
        if type(row) is not list:
            yield _at(ValidationError("must be a list of numbers"), i)
            return
        if width is not None and len(row) != width:
            yield _at(ValidationError(f"must hold {width} numbers, not {len(row)}"), i)
            return
        if i and width is None and len(row) != len(instance[0]):
            yield _at(ValidationError(f"must hold {len(instance[0])} numbers like row 0, "
                                      f"not {len(row)}"), i)
            return
        for j, v in enumerate(row):
            if type(v) not in (int, float) or not -big <= v <= big:
                what = "a number" if type(v) not in (int, float) else f"a number within ±{big:g}"
                yield _at(ValidationError(f"must be {what}, got {_short(v)}"), i, j)
                return


def _at(err: ValidationError, *path) -> ValidationError:
    err.relative_path.extend(path)
    return err


_Validator = jsonschema.validators.extend(jsonschema.Draft202012Validator,
                                          validators={"x-number-matrix": _matrix})


@lru_cache(maxsize=None)
def _bundled(name: str):
    p = SCHEMA_DIR / f"{name}.schema.json"
    s = json.loads(p.read_text(encoding="utf-8"))
    _Validator.check_schema(s)
    return _Validator(s)


def schema(name: str) -> dict:
    """The bundled schema ``name`` as a dict (a copy is not made: do not modify)."""
    return _bundled(name).schema


def _validator(spec):
    if isinstance(spec, str):
        return _bundled(spec)
    _Validator.check_schema(spec)
    return _Validator(spec)


def field_path(parts) -> str:
    """``["joints", "l_elbow", "offset", 1]`` -> ``joints.l_elbow.offset[1]``."""
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (("." if out else "") + str(p))
    return out


def _short(v, n=40) -> str:
    s = json.dumps(v, ensure_ascii=True) if not isinstance(v, str) else repr(v)
    return s if len(s) <= n else s[:n - 3] + "..."


_TYPE_WORDS = {"object": "an object", "array": "a list", "string": "text",
               "number": "a number", "integer": "a whole number", "boolean": "true or false",
               "null": "null"}


def _message(err: ValidationError) -> str:
    v, val, inst = err.validator, err.validator_value, err.instance
    if v == "required":
        missing = [k for k in val if k not in inst]
        return f"missing the field {missing[0]!r}"
    if v == "additionalProperties":
        known = set(err.schema.get("properties", {}))
        extra = sorted(k for k in inst if k not in known)
        return f"unknown field {extra[0]!r}" if extra else err.message
    if v == "x-number-matrix":
        return err.message
    custom = err.schema.get("x-message") if isinstance(err.schema, dict) else None
    if custom:
        return f"{custom}, got {_short(inst)}"
    if v == "type":
        kinds = [val] if isinstance(val, str) else list(val)
        return "must be " + " or ".join(_TYPE_WORDS.get(k, k) for k in kinds) + f", got {_short(inst)}"
    if v == "enum":
        return "must be one of " + ", ".join(_short(x) for x in val) + f", got {_short(inst)}"
    if v == "const":
        return f"must be {_short(val)}, got {_short(inst)}"
    words = {"minimum": "at least", "maximum": "at most", "exclusiveMinimum": "more than",
             "exclusiveMaximum": "less than", "minItems": "at least {} item(s)",
             "maxItems": "at most {} item(s)", "minLength": "at least {} character(s)",
             "maxLength": "at most {} character(s)", "maxProperties": "at most {} field(s)",
             "minProperties": "at least {} field(s)"}
    if v in words:
        w = words[v]
        return ("must be " + (w.format(val) if "{}" in w else f"{w} {val:g}")
                + f", got {_short(inst)}")
    return err.message


def check(doc, spec, path=None, what: str = "file", line: int | None = None):
    """Validate ``doc`` against ``spec`` (bundled name or schema dict); returns ``doc``.

    Raises
    ------
    FormatError
        ``<path>: <what>: <field path>: <problem>`` for the most relevant error.
    """
    err = best_match(_validator(spec).iter_errors(doc))
    if err is None:
        return doc
    where = field_path(err.absolute_path)
    fail(path, what, where, _message(err), line)


def fail(path, what: str, where: str, problem: str, line: int | None = None):
    """Raise the one-line FormatError of a failed check: ``what: where: problem``."""
    raise FormatError(f"{what}: {where + ': ' if where else ''}{problem}", path, line)
