"""Options dataclasses → argparse, and back: ``--help`` of every experiment comes from the
fields' documentation, and the parsed values are checked by the dataclass itself."""
from __future__ import annotations

import argparse
import json
import typing
from typing import Any

from workbench import Options

__all__ = ["add_options", "options_from_namespace", "flag_of", "HelpFormatter"]

_MISSING = object()


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Plain text: descriptions as written (no reflowing), wide enough for the option help."""

    def __init__(self, prog: str) -> None:
        super().__init__(prog, max_help_position=32, width=100)


def flag_of(info: Any) -> str:
    """The command-line flag of an option field (an entry of ``Options.fields()``)."""
    return info.cli_flag


def _json_object(text: str) -> dict:
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"not valid JSON ({exc.msg} at character {exc.pos})") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"expected a JSON object such as '{{\"max_iter\": 3}}', got {text!r}")
    return value


def _number(kind: type):
    name = "an integer" if kind is int else "a number"

    def parse(text: str):
        try:
            return kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {name}, got {text!r}") from None
    parse.__name__ = kind.__name__
    return parse


def _names(text: str) -> tuple[str, ...]:
    sep = ";" if ";" in text else ","
    items = tuple(t.strip() for t in text.split(sep))
    if not items or any(not t for t in items):
        raise argparse.ArgumentTypeError(f"expected a comma-separated list of names, got {text!r}")
    return items


def _help(info: Any) -> str:
    text = info.doc
    if info.unit:
        text += f" [{info.unit}]"
    default = info.default
    if info.base_type is not bool:
        shown = "none" if default is None else (" ".join(map(str, default)) if isinstance(default, tuple)
                                                 else json.dumps(default) if isinstance(default, dict) else default)
        text += f" (default: {shown})"
    return text.replace("%", "%%")


def add_options(parser: argparse.ArgumentParser, cls: type[Options], group: str | None = None) -> None:
    """One CLI flag per CLI field of ``cls``; argparse only collects strings, the dataclass checks."""
    target = parser.add_argument_group(group) if group else parser
    for info in cls.fields():
        if not info.cli:
            continue
        flag, base = flag_of(info), info.base_type
        kwargs: dict[str, Any] = {"dest": info.name, "default": _MISSING, "help": _help(info)}
        if base is bool and info.default is False and not info.flag:
            kwargs["action"] = "store_true"
        elif base is bool and info.default is True and not info.flag:
            kwargs["action"] = "store_false"
            kwargs["help"] = f"switch off: {kwargs['help']}"
        elif base is bool:
            kwargs["action"] = argparse.BooleanOptionalAction
        elif base in (int, float):
            kwargs["type"] = _number(base)
            kwargs["metavar"] = info.metavar or ("N" if base is int else "X")
        elif base is str:
            if info.choices:
                kwargs["choices"] = info.choices
            else:
                kwargs["metavar"] = info.metavar or "TEXT"
        elif base is dict or typing.get_origin(base) is dict:
            kwargs["type"] = _json_object
            kwargs["metavar"] = "JSON"
        elif typing.get_origin(base) is tuple:
            args = typing.get_args(base)
            if len(args) == 2 and args[1] is Ellipsis:
                if args[0] is str:
                    kwargs["type"] = _names
                    kwargs["metavar"] = info.metavar or "A,B,…"
                else:
                    kwargs["type"] = _number(args[0])
                    kwargs["nargs"] = "+"
                    kwargs["metavar"] = info.metavar or "N"
            else:
                kwargs["type"] = _number(args[0])
                kwargs["nargs"] = len(args)
                if info.metavar:
                    kwargs["metavar"] = info.metavar
        else:  # pragma: no cover - a field type the CLI cannot spell
            raise TypeError(f"{cls.__name__}.{info.name}: no command-line form for {base!r}")
        if info.choices and base in (int, float):
            kwargs["choices"] = info.choices
            kwargs.pop("metavar", None)
        target.add_argument(flag, **kwargs)
        for extra, const in info.const_flags.items():
            target.add_argument(extra, dest=info.name, action="store_const", const=const, default=_MISSING,
                                help=f"same as {flag} {const}")


def options_from_namespace(cls: type[Options], namespace: argparse.Namespace) -> Options:
    """The options the user gave (the rest keep their defaults), checked by ``cls``."""
    given = {}
    for info in cls.fields():
        value = getattr(namespace, info.name, _MISSING)
        if value is _MISSING:
            continue
        if typing.get_origin(info.base_type) is tuple and isinstance(value, list):
            value = tuple(value)
        given[info.name] = value
    return cls.create(given)
