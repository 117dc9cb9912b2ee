"""Typed reading of files: every file the workbench reads back (a results folder's config.json,
summary.json, records.csv, a log's configuration, a sweep file, a stored run record) is checked
against a JSON Schema (draft 7, compiled once per schema by ``fastjsonschema`` — a maintained
validator that imports in milliseconds; ``jsonschema`` itself pulls in format checkers that take
seconds to import) before it is used, so a file of the wrong shape is one ValueError naming the
file and the field —

    summary.json: results[0].solve_time_median_s: expected a number, got 'abc'

— never a KeyError or a TypeError from deep inside a renderer. The schemas themselves live
beside the code that writes the files; this module holds the reader and the message.
"""
from __future__ import annotations

import functools
import json
import os
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import fastjsonschema

__all__ = ["validate", "read_json", "read_csv", "schema_error", "NUMBER", "NUMBER_OR_NULL", "STRING", "INTEGER",
           "BOOLEAN", "obj", "array_of"]

NUMBER = {"type": "number"}
NUMBER_OR_NULL = {"type": ["number", "null"]}
STRING = {"type": "string"}
INTEGER = {"type": "integer"}
BOOLEAN = {"type": "boolean"}
_TYPE_WORDS = {"number": "a number", "integer": "an integer", "string": "a string", "boolean": "true or false",
               "object": "an object", "array": "a list", "null": "null"}


def obj(properties: Mapping[str, Any], required: Sequence[str] = (), extra: bool = True) -> dict:
    """An object schema: ``properties``, the ``required`` keys, and whether other keys may appear."""
    schema: dict = {"type": "object", "properties": dict(properties), "required": list(required)}
    if not extra:
        schema["additionalProperties"] = False
    return schema


def array_of(items: Mapping[str, Any], min_items: int = 0) -> dict:
    return {"type": "array", "items": dict(items), "minItems": min_items}


def _field(path: Sequence[Any]) -> str:
    out = ""
    for part in path:
        if isinstance(part, int) or (isinstance(part, str) and part.isdigit()):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "…"


def _describe(schema: Any) -> str:
    """A schema in words ("an integer or a list of integers")."""
    if not isinstance(schema, Mapping):
        return "a value"
    if "anyOf" in schema:
        return " or ".join(_describe(s) for s in schema["anyOf"])
    if "enum" in schema:
        return "one of " + ", ".join(map(str, schema["enum"]))
    if "const" in schema:
        return repr(schema["const"])
    kind = schema.get("type")
    kinds = kind if isinstance(kind, list) else [kind] if kind else []
    if kinds == ["array"] and isinstance(schema.get("items"), Mapping):
        inner = _describe(schema["items"])
        return "a list of " + (inner.split(" ", 1)[1] + "s" if inner.startswith(("a ", "an ")) else inner)
    return " or ".join(_TYPE_WORDS.get(k, k) for k in kinds) or "a value"


@functools.lru_cache(maxsize=None)
def _compiled(text: str) -> Callable[[Any], Any]:
    return fastjsonschema.compile(json.loads(text))


def schema_error(error: "fastjsonschema.JsonSchemaValueException", at: Sequence[Any] = ()) -> str:
    """``field: what was expected, what was found`` for one validation error (``at``: the path of
    the validated value inside its file)."""
    path = list(at) + list(error.path[1:])  # error.path starts with "data"
    rule, definition, value = error.rule, error.rule_definition, error.value
    if rule == "required":
        missing = [k for k in definition if isinstance(value, dict) and k not in value]
        return f"{_field(path + [missing[0] if missing else '?'])}: missing"
    if rule == "additionalProperties":
        allowed = sorted((error.definition or {}).get("properties", {}))
        extra = sorted(k for k in value if k not in allowed) if isinstance(value, dict) else []
        return f"{_field(path + extra[:1]) or 'file'}: unknown key; known: {', '.join(allowed)}"
    where = _field(path) or "the file"
    if isinstance(error.definition, Mapping) and "description" in error.definition:
        return f"{where}: expected {error.definition['description']}, got {_shown(value)}"
    if rule == "type":
        return f"{where}: expected {_describe({'type': definition})}, got {_shown(value)}"
    if rule in ("enum", "const", "anyOf"):
        schema = error.definition if rule == "anyOf" else {rule: definition}
        return f"{where}: expected {_describe(schema)}, got {_shown(value)}"
    if rule in ("minItems", "minLength"):
        return f"{where}: empty (at least {definition} expected)"
    if rule in ("minimum", "exclusiveMinimum", "maximum", "exclusiveMaximum"):
        sign = {"minimum": "≥", "exclusiveMinimum": ">", "maximum": "≤", "exclusiveMaximum": "<"}[rule]
        return f"{where}: must be {sign} {definition}, got {_shown(value)}"
    if rule == "pattern":
        return f"{where}: not a valid value, got {_shown(value)}"
    return f"{where}: {error.message.replace('data', where, 1)}"


def validate(data: Any, schema: Mapping[str, Any], where: str, at: Sequence[Any] = ()) -> Any:
    """``data`` if it matches ``schema``, else ValueError ``where: field: message`` (``at``: the
    path of ``data`` inside its file, prefixed to the field)."""
    try:
        _compiled(json.dumps(schema, sort_keys=True))(data)
    except fastjsonschema.JsonSchemaValueException as error:
        text = schema_error(error, at)
        raise ValueError(f"{where}: {text}" if where else text) from None
    return data


def read_json(path: str | os.PathLike, schema: Mapping[str, Any] | None = None, where: str | None = None) -> Any:
    """The JSON file ``path``, checked against ``schema``: ValueError naming the file when it is
    missing, unreadable, not JSON, or of the wrong shape (and the field)."""
    path = Path(path)
    where = where or str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ValueError(f"{where}: missing") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{where}: cannot be read ({type(exc).__name__}: {exc})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{where} is not valid JSON ({exc.msg} at line {exc.lineno}, column {exc.colno})") from None
    return validate(data, schema, where) if schema is not None else data


def read_csv(path: str | os.PathLike, columns: Mapping[str, str], where: str | None = None) -> Any:
    """The CSV file ``path`` as a pandas DataFrame whose ``columns`` (name → "number" | "string"
    | "boolean") are present and of that kind: ValueError naming the file and the column
    otherwise (a missing file, an empty file, a column of words where numbers belong)."""
    import pandas as pd

    path = Path(path)
    where = where or str(path)
    if not path.is_file():
        raise ValueError(f"{where}: missing")
    try:
        frame = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, OSError) as exc:
        raise ValueError(f"{where}: not a readable CSV table ({type(exc).__name__}: {str(exc).splitlines()[0]})") \
            from None
    for name, kind in columns.items():
        if name not in frame.columns:
            raise ValueError(f"{where}: column {name}: missing (columns: {', '.join(map(str, frame.columns))})")
        col = frame[name]
        if kind == "number" and not (pd.api.types.is_numeric_dtype(col) or pd.api.types.is_bool_dtype(col)):
            bad = next((v for v in col if not _is_number(v)), None)
            raise ValueError(f"{where}: column {name}: expected numbers, got {_shown(bad)}")
        if kind == "boolean" and not pd.api.types.is_bool_dtype(col):
            bad = next((v for v in col if v not in (True, False, "True", "False")), None)
            if bad is not None:
                raise ValueError(f"{where}: column {name}: expected True or False, got {_shown(bad)}")
            frame[name] = col.map(lambda v: v in (True, "True"))
    return frame


def _is_number(value: Any) -> bool:
    try:
        float(value)
    except (TypeError, ValueError):
        return False
    return True
