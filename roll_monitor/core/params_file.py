"""Read a ROS 2 params YAML file without trusting it: bounded size, depth and numbers, no aliases.

A params file is a few kilobytes of nested mappings. Before PyYAML builds anything, the text
is checked event by event (PyYAML's parser, which allocates nothing per alias): the file must
be UTF-8 and at most `MAX_BYTES`, nest at most `MAX_DEPTH` deep, hold no anchor or alias
(`&name`, `*name`: one alias to a nested mapping is how a 1 kB "billion laughs" file expands to
gigabytes, and an anchor inside itself is a cycle) and no number longer than
`MAX_NUMBER_CHARS`. ROS 2 itself refuses aliases in parameter files (rcl_yaml_param_parser:
"Will not support aliasing"). Every refusal is a `ParamsFileError` with a one-line message.
"""

from __future__ import annotations

import re
from pathlib import Path

import yaml

MAX_BYTES = 1 << 20
MAX_DEPTH = 32
MAX_NUMBER_CHARS = 64
_NUMBER = re.compile(r"[-+]?(\.?[0-9])[0-9_.eE+\-xXoObB:a-fA-F]*$")
_MCAP_MAGIC = b"\x89MCAP"


class ParamsFileError(yaml.YAMLError):
    """The file is not a params file this program will read; the message says why, on one line.
    A YAMLError, so a caller that handles PyYAML's errors handles these too."""


def _text(path: Path) -> str:
    with open(path, "rb") as file:  # OSError (no such file, a folder, no permission) is the caller's
        data = file.read(MAX_BYTES + 1)
    if data.startswith(_MCAP_MAGIC):
        raise ParamsFileError("is an MCAP bag, not a params YAML (give the bag as BAG, the YAML with --params)")
    if len(data) > MAX_BYTES:
        raise ParamsFileError(f"larger than {MAX_BYTES >> 20} MiB: not a params file")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ParamsFileError(f"not UTF-8 text (byte {error.start}: {data[error.start]:#04x})") from None


class _Place:
    """Where the event walk is: the stack of open collections and the key of each mapping."""

    def __init__(self):
        self.stack: list[list] = []  # [is_mapping, current key, expecting a key]

    def name(self) -> str:
        return ".".join(str(entry[1]) for entry in self.stack if entry[0] and entry[1] is not None)

    def value_done(self):
        if self.stack and self.stack[-1][0]:
            self.stack[-1][2] = True

    def scalar(self, value: str) -> bool:
        """Record a scalar; True if it is a value (not a mapping key)."""
        top = self.stack[-1] if self.stack else None
        if top is not None and top[0] and top[2]:
            top[1], top[2] = value, False
            return False
        return True


def _check_events(text: str) -> None:
    place = _Place()
    for event in yaml.parse(text, Loader=yaml.SafeLoader):
        mark = event.start_mark  # the parser marks every event; a missing mark names no line
        where = f"line {mark.line + 1}" if mark is not None else "a YAML event"
        if isinstance(event, yaml.AliasEvent):
            raise ParamsFileError(f"{where}: YAML alias *{event.anchor}: aliases are not accepted in a params file")
        anchor = getattr(event, "anchor", None)
        if anchor:
            raise ParamsFileError(f"{where}: YAML anchor &{anchor}: anchors are not accepted in a params file")
        if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            place.stack.append([isinstance(event, yaml.MappingStartEvent), None, True])
            if len(place.stack) > MAX_DEPTH:
                raise ParamsFileError(f"{where}: nested more than {MAX_DEPTH} levels deep")
        elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            place.stack.pop()
            place.value_done()
        elif isinstance(event, yaml.ScalarEvent) and place.scalar(event.value):
            if event.style is None and len(event.value) > MAX_NUMBER_CHARS and _NUMBER.match(event.value):
                raise ParamsFileError(f"{where}: {place.name()}: a number of {len(event.value):,} characters")
            place.value_done()


def _one_line(error: Exception) -> str:
    return " ".join(str(error).split())


def read_document(path) -> object:
    """The YAML document of a params file: ParamsFileError (one line) when it is refused,
    OSError when it cannot be opened."""
    text = _text(Path(path))
    try:
        _check_events(text)
        return yaml.safe_load(text)
    except ParamsFileError:
        raise
    except yaml.YAMLError as error:
        raise ParamsFileError(f"not valid YAML: {_one_line(error)}") from None
    except (ValueError, RecursionError) as error:  # e.g. an integer Python will not convert
        raise ParamsFileError(_one_line(error)) from None
