"""Failures that end a command in one sentence: the errors whose message is that sentence, and
the exits that print it on stderr and end with exit code 2.

A base module: it imports nothing of the package, so every subpackage may use it.
"""

import os
import sys
import typing
from pathlib import Path


class ConfigError(ValueError):
    """A bad command-line value; its message is one sentence meant for the user."""


class ModelError(ValueError):
    """The robot model can't be built (its XML missing, invalid or not this robot, or its
    physics implementation unavailable here); the message is one sentence."""


class ImplError(ModelError):
    """The physics implementation asked for cannot run here; the message is one sentence."""


def error_line(problem: str | Exception) -> str:
    """How a command prints a bad-input error: "error: " and the message as a sentence."""
    text = str(problem).rstrip()
    return f"error: {text}" if text.endswith((".", "?", "!")) else f"error: {text}."


def exit_bad_input(problem: str | Exception) -> typing.NoReturn:
    """End a script on bad input: its `error_line` on stderr, exit code 2."""
    print(error_line(problem), file=sys.stderr)
    sys.exit(2)


def check_path_kind(name: str, path, want: str = "folder") -> None:
    """A ConfigError where the user's path `name` exists as the wrong kind: a file where `want`
    (say "folder" or "run folder") ends in "folder", a folder where it does not, or a path
    inside a file ("out_dir '/tmp/x' is a file, not a folder"). A missing path passes."""
    path = Path(path)
    label = f"{name} {os.fspath(path)!r}" if name else repr(os.fspath(path))
    existing = next((p for p in (path, *path.parents) if p.exists()), path)
    if existing != path and not existing.is_dir():
        raise ConfigError(f"{label} is inside {os.fspath(existing)!r}, which is a file")
    if path.exists() and path.is_dir() != want.endswith("folder"):
        raise ConfigError(f"{label} is {'a folder' if path.is_dir() else 'a file'}, not a {want}")


def exit_unless_path_kind(name: str, path, want: str = "folder") -> None:
    """`check_path_kind`, ending the program with its sentence and exit code 2."""
    try:
        check_path_kind(name, path, want)
    except ConfigError as err:
        exit_bad_input(err)
