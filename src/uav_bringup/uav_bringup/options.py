"""Command-line options and launch arguments generated from a dataclass's fields (one source).

A field made with ``option(...)`` carries its help and spelling; ``add_options`` turns the fields
into argparse options, ``launch_arguments`` into ``sim.launch.py``'s arguments, and
``from_namespace`` / ``from_launch_arguments`` read either back into the dataclass, so a default
or a help text is written once, beside the field it belongs to.
"""

from __future__ import annotations

import argparse
from dataclasses import MISSING, Field, dataclass, field, fields

import yaml

KINDS = ("str", "int", "float", "bool", "list", "assignments")
"""``list``: a tuple of strings (a repeated option; comma-separated as a launch argument);
``assignments``: a dict from repeated ``NAME:=VALUE`` options, the values read as YAML."""


class OptionError(ValueError):
    """An option or launch argument that cannot be read (the message names it)."""


@dataclass(frozen=True)
class Option:
    """How one field is spelled on a command line and in a launch file."""

    help: str
    kind: str
    choices: tuple[str, ...] = ()
    metavar: str | None = None
    flag: str | None = None
    """The command-line spelling; default ``--`` and the field's name with dashes."""
    cli: bool = True
    launch: bool = True


def option(default, help: str, *, kind: str | None = None, choices: tuple[str, ...] = (),
           metavar: str | None = None, flag: str | None = None, cli: bool = True,
           launch: bool = True):
    """A dataclass field that is also a command-line option and (unless ``launch=False``) a
    launch argument; ``kind`` is inferred from the default where it is not None."""
    kind = kind or {bool: "bool", int: "int", float: "float", str: "str", tuple: "list",
                    dict: "assignments"}[type(default)]
    if kind not in KINDS:
        raise ValueError(f"unknown option kind {kind!r}")
    meta = {"option": Option(help, kind, tuple(choices), metavar, flag, cli, launch)}
    if isinstance(default, dict):
        return field(default_factory=lambda: dict(default), metadata=meta)
    return field(default=default, metadata=meta)


def options_of(cls) -> list[tuple[Field, Option]]:
    """The fields of ``cls`` made with ``option``, in declaration order."""
    return [(f, f.metadata["option"]) for f in fields(cls) if "option" in f.metadata]


def default_of(f: Field):
    return f.default_factory() if f.default_factory is not MISSING else f.default


def flag_of(f: Field, o: Option) -> str:
    return o.flag or "--" + f.name.replace("_", "-")


def add_options(parser: argparse.ArgumentParser, cls) -> None:
    """Add every command-line option of ``cls`` to ``parser``, with its default and help."""
    for f, o in options_of(cls):
        if not o.cli:
            continue
        default = default_of(f)
        flag = flag_of(f, o)
        if o.kind == "bool":
            parser.add_argument(flag, dest=f.name, action=argparse.BooleanOptionalAction,
                                default=default, help=o.help)
        elif o.kind in ("list", "assignments"):
            parser.add_argument(flag, dest=f.name, action="append", default=[],
                                metavar=o.metavar or ("NAME:=VALUE" if o.kind == "assignments" else None),
                                help=o.help + " (repeatable)")
        else:
            shown = f" (default: {default})" if default not in (None, "") else ""
            parser.add_argument(flag, dest=f.name, type={"int": int, "float": float, "str": str}[o.kind],
                                default=default, choices=o.choices or None, metavar=o.metavar,
                                help=o.help + shown)


def parse_assignment(text: str) -> tuple[str, object]:
    """``NAME:=VALUE`` as (name, typed value), the value read as YAML (as ``-p`` reads it)."""
    name, sep, raw = text.partition(":=")
    if not sep or not name.strip():
        raise OptionError(f"expected NAME:=VALUE, got {text!r}")
    try:
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError:
        value = raw
    return name.strip(), raw if value is None else value


def from_namespace(cls, namespace: argparse.Namespace, **extra):
    """An instance of ``cls`` from parsed command-line options (``extra`` for the other fields)."""
    values = {}
    for f, o in options_of(cls):
        if not o.cli:
            continue
        value = getattr(namespace, f.name)
        if o.kind == "list":
            value = tuple(value)
        elif o.kind == "assignments":
            value = dict(parse_assignment(a) for a in value)
        values[f.name] = value
    return cls(**values, **extra)


def _launch_text(value, kind: str) -> str:
    if kind == "bool":
        return "true" if value else "false"
    if kind == "list":
        return ",".join(value)
    return "" if value is None else str(value)


def launch_arguments(cls) -> dict[str, tuple[str, str]]:
    """The launch arguments of ``cls``: name -> (default as text, description)."""
    return {f.name: (_launch_text(default_of(f), o.kind), o.help)
            for f, o in options_of(cls) if o.launch}


def _read_flag(name: str, text: str) -> bool:
    if text.lower() in ("true", "1", "yes", "on"):
        return True
    if text.lower() in ("false", "0", "no", "off"):
        return False
    raise OptionError(f"launch argument {name}: expected true or false, got {text!r}")


def _read_launch_value(name: str, text: str, o: Option):
    if o.kind == "bool":
        return _read_flag(name, text)
    if o.kind == "list":
        return tuple(part.strip() for part in text.split(",") if part.strip())
    if o.kind == "str":
        if o.choices and text not in o.choices:
            raise OptionError(f"launch argument {name}: expected one of {', '.join(o.choices)}, got {text!r}")
        return text
    if text == "":
        return None
    try:
        return int(text) if o.kind == "int" else float(text)
    except ValueError:
        raise OptionError(f"launch argument {name}: not a number: {text!r}") from None


def from_launch_arguments(cls, values: dict[str, str], **extra):
    """An instance of ``cls`` from launch arguments given as text (missing ones: the defaults)."""
    read = {f.name: _read_launch_value(f.name, values[f.name], o)
            for f, o in options_of(cls) if o.launch and f.name in values}
    return cls(**{name: value for name, value in read.items() if value is not None}, **extra)
