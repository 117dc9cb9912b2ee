"""Typed experiment options: one frozen dataclass per experiment, checked when it is made.

Every field is declared with :func:`option`, which carries its documentation (the CLI's
``--help`` is generated from it, see :mod:`workbench.cli.options`), its unit and its admissible
values. Checks happen at construction, before any computation:

* the type of every field (``int`` fields take integers, never ``True``; ``float`` fields take
  numbers and, unless ``finite=False``, only finite ones — ``nan`` and ``inf`` are refused);
* ``choices`` and the bounds ``low``/``high`` (``low_open``/``high_open`` for strict ones);
* the class's own :meth:`Options.check` for relations between fields.

:meth:`Options.create` is the keyword entry point of the API: an unknown name is a
``ValueError`` naming it and listing the known ones; ``no_NAME=True`` is accepted for a bool
field ``NAME`` (the spelling of the CLI flag ``--no-NAME`` and of older sweep files).
"""
from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
import types
import typing
from typing import Any, ClassVar, Mapping, Sequence

__all__ = ["Options", "option", "OptionInfo", "describe_options", "command_line"]

_MISSING = dataclasses.MISSING


def option(default: Any = _MISSING, doc: str = "", *, unit: str = "", choices: Sequence[Any] | None = None,
           low: float | None = None, high: float | None = None, low_open: bool = False, high_open: bool = False,
           finite: bool = True, flag: str | None = None, metavar: str | None = None, cli: bool = True,
           const_flags: Mapping[str, Any] | None = None) -> Any:
    """A documented option field. ``doc`` is required (the meta-test checks every field has one).

    default: the thesis' value (mutable defaults are copied per instance); unit: printed in the
    help; choices: the admissible values; low/high: bounds (inclusive unless *_open); finite:
    refuse nan/inf for numbers; flag: the CLI flag when it is not ``--name-with-dashes``;
    cli: False keeps the field out of the command line (API only); const_flags: further CLI
    flags that set a constant (e.g. ``{"--no-jit": "off"}``).
    """
    meta = {"doc": doc, "unit": unit, "choices": tuple(choices) if choices is not None else None, "low": low,
            "high": high, "low_open": low_open, "high_open": high_open, "finite": finite, "flag": flag,
            "metavar": metavar, "cli": cli,
            "const_flags": dict(const_flags or {})}
    if isinstance(default, (list, dict, set)):
        value = default
        return dataclasses.field(default_factory=lambda: type(value)(value), metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


@dataclasses.dataclass(frozen=True)
class OptionInfo:
    """What the CLI and the docs need to know about one field."""

    name: str
    type: Any
    default: Any
    doc: str
    unit: str
    choices: tuple | None
    low: float | None
    high: float | None
    low_open: bool
    high_open: bool
    finite: bool
    flag: str | None
    metavar: str | None
    cli: bool
    const_flags: dict

    @property
    def base_type(self) -> Any:
        return _strip_optional(self.type)[0]

    @property
    def cli_flag(self) -> str:
        """The command-line flag: ``--name-with-dashes`` (``--no-name`` for a bool that is on by
        default), unless the field names its own."""
        if self.flag:
            return self.flag
        if self.base_type is bool and self.default is True:
            return "--no-" + self.name.replace("_", "-")
        return "--" + self.name.replace("_", "-")

    @property
    def optional(self) -> bool:
        return _strip_optional(self.type)[1]


def _strip_optional(tp: Any) -> tuple[Any, bool]:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1 and len(typing.get_args(tp)) == 2:
            return args[0], True
        return tp, type(None) in typing.get_args(tp)
    return tp, False


class Options:
    """Base of every experiment's options dataclass (subclasses are ``@dataclass(frozen=True)``).

    Subclasses may override :meth:`check` for cross-field rules; it runs after the field checks.
    """

    #: the experiment's name, for messages (set by subclasses)
    experiment: ClassVar[str] = ""
    #: what a field is called in messages ("an option"; a study's typed case says "a case key")
    noun: ClassVar[str] = "an option"

    def __post_init__(self) -> None:
        for info in self.fields():
            value = getattr(self, info.name)
            object.__setattr__(self, info.name, _checked(self._where(info.name), info, value))
        self.check()

    def check(self) -> None:
        """Relations between fields (override); raise ValueError naming the fields."""

    @classmethod
    def _where(cls, name: str) -> str:
        return name

    @classmethod
    def fields(cls) -> list[OptionInfo]:
        hints = typing.get_type_hints(cls)
        out = []
        for f in dataclasses.fields(cls):
            m = f.metadata
            default = f.default if f.default is not _MISSING else (
                f.default_factory() if f.default_factory is not _MISSING else _MISSING)
            out.append(OptionInfo(f.name, hints[f.name], default, m.get("doc", ""), m.get("unit", ""),
                                  m.get("choices"), m.get("low"), m.get("high"), m.get("low_open", False),
                                  m.get("high_open", False), m.get("finite", True), m.get("flag"),
                                  m.get("metavar"), m.get("cli", True), dict(m.get("const_flags", {}))))
        return out

    @classmethod
    def create(cls, options: Mapping[str, Any] | None = None, /, **kwargs: Any) -> "Options":
        """Options from keywords; unknown names are a ValueError listing the known ones."""
        given = {**dict(options or {}), **kwargs}
        infos = {i.name: i for i in cls.fields()}
        values: dict[str, Any] = {}
        for key, value in given.items():
            name = key.replace("-", "_")
            if name in infos:
                values[name] = value
                continue
            positive = name[3:] if name.startswith("no_") else None
            if positive in infos and infos[positive].base_type is bool:
                if not isinstance(value, bool):
                    raise ValueError(f"{key}: expected true or false, got {value!r}")
                values[positive] = not value
                continue
            close = difflib.get_close_matches(name, list(infos), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            what = f"experiment {cls.experiment!r}" if cls.experiment else cls.__name__
            raise ValueError(f"{key}: not {cls.noun} of {what}{hint}; known: {', '.join(sorted(infos))}")
        missing = [name for name, info in infos.items() if info.default is _MISSING and name not in values]
        if missing:
            raise ValueError(f"{', '.join(missing)}: a value is required")
        return cls(**values)

    def to_dict(self) -> dict[str, Any]:
        """Plain field values (JSON-ready for the usual option types)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def replace(self, **changes: Any) -> "Options":
        return type(self).create({**self.to_dict(), **changes})


def describe_options(cls: type[Options]) -> str:
    """A plain-text table of a class's options: name, default, unit, doc (for docs and notebooks)."""
    lines = []
    for i in cls.fields():
        default = "required" if i.default is _MISSING else repr(i.default)
        unit = f" [{i.unit}]" if i.unit else ""
        lines.append(f"{i.name} = {default}{unit}: {i.doc}")
    return "\n".join(lines)


def _checked(where: str, info: OptionInfo, value: Any) -> Any:
    """``value`` checked (and normalised: ints stay ints, floats become float) against ``info``."""
    base, optional = info.base_type, info.optional
    if value is None:
        if optional:
            return None
        raise ValueError(f"{where}: a value is required")
    if base is bool:
        if not isinstance(value, bool):
            raise ValueError(f"{where}: expected true or false, got {value!r}")
        return value
    if base is int:
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise ValueError(f"{where}: expected an integer, got {value!r}")
        value = int(value)
        _bounds(where, info, value)
        return _choice(where, info, value)
    if base is float:
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ValueError(f"{where}: expected a number, got {value!r}")
        value = float(value)
        if info.finite and not math.isfinite(value):
            raise ValueError(f"{where}: expected a finite number, got {value}")
        if math.isnan(value):
            raise ValueError(f"{where}: expected a number, got nan")
        _bounds(where, info, value)
        return _choice(where, info, value)
    if base is str:
        if not isinstance(value, str):
            raise ValueError(f"{where}: expected a string, got {value!r}")
        return _choice(where, info, value)
    origin = typing.get_origin(base)
    if base is dict or origin is dict:
        if not isinstance(value, Mapping):
            raise ValueError(f"{where}: expected a mapping (JSON object), got {value!r}")
        return dict(value)
    if origin is tuple:
        args = typing.get_args(base)
        if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
            raise ValueError(f"{where}: expected {len(args)} values, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            items = [_checked(where, dataclasses.replace(info, type=args[0]), v) for v in value]
            if info.choices is not None:
                bad = [v for v in items if v not in info.choices]
                if bad:
                    raise ValueError(f"{where}: unknown {bad[0]!r}; expected one of {', '.join(map(str, info.choices))}")
            return tuple(items)
        if len(value) != len(args):
            raise ValueError(f"{where}: expected {len(args)} values, got {len(value)}")
        return tuple(_checked(where, dataclasses.replace(info, type=a, choices=None), v) for a, v in zip(args, value))
    return value


def _bounds(where: str, info: OptionInfo, value: float) -> None:
    lo, hi = info.low, info.high
    if lo is not None and (value < lo or (info.low_open and value == lo)):
        raise ValueError(f"{where}: must be {'>' if info.low_open else '≥'} {lo:g}, got {value:g}")
    if hi is not None and (value > hi or (info.high_open and value == hi)):
        raise ValueError(f"{where}: must be {'<' if info.high_open else '≤'} {hi:g}, got {value:g}")


def _choice(where: str, info: OptionInfo, value: Any) -> Any:
    if info.choices is not None and value not in info.choices:
        raise ValueError(f"{where}: expected one of {', '.join(map(str, info.choices))}, got {value!r}")
    return value


def command_line(prefix: str, cls: type[Options], options: Mapping[str, Any]) -> str:
    """The command that runs ``cls`` with ``options`` (only the ones that differ from the
    defaults), e.g. ``workbench simulate furuta-adaptive-rhc --steps 500 --compare-adaptive``."""
    import json
    import shlex

    infos = {i.name: i for i in cls.fields()}
    parts = [prefix]
    for key, value in cls.create(dict(options)).to_dict().items():
        info = infos[key]
        if value == info.default or not info.cli:
            continue
        if info.base_type is bool and info.default in (True, False):
            parts.append(info.cli_flag)  # the flag flips the default
        elif info.base_type is bool:
            parts.append(f"--{key.replace('_', '-')}" if value else f"--no-{key.replace('_', '-')}")
        elif isinstance(value, dict):
            parts += [info.cli_flag, shlex.quote(json.dumps(value))]
        elif isinstance(value, tuple):
            if value and all(isinstance(v, str) for v in value):
                parts += [info.cli_flag, shlex.quote(",".join(value))]
            else:
                parts += [info.cli_flag, *(f"{v:g}" if isinstance(v, float) else str(v) for v in value)]
        elif isinstance(value, float):
            parts += [info.cli_flag, f"{value:g}"]
        else:
            parts += [info.cli_flag, shlex.quote(str(value))]
    return " ".join(parts)
