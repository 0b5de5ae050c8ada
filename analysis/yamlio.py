"""The one YAML loader of the project: every YAML file it reads (campaign configs, ``--scene`` files,
schemas, the quasi-2D study's configs) and every YAML text (a ``--scene`` text, ``--config``
values) goes through :func:`read_yaml` or :func:`load_yaml`.

It reads strictly, and refuses in one line naming the file and the place (line, column):

* a path that is not a regular file (a folder, a FIFO, ``/dev/zero``), or a file over
  :data:`MAX_BYTES` (read with that bound: a FIFO never blocks, a sparse 3 GB file is not read);
* a file that is not UTF-8 (UTF-16, a Latin-1 byte);
* a key given twice in one mapping (YAML would keep the last one without a word);
* YAML 1.1 forms that read as something else than they look, or that YAML 1.1 and YAML 1.2 read
  differently: octal ``010`` (8 in 1.1, 10 in 1.2) and ``0o10`` (a string in 1.1, 8 in 1.2),
  binary ``0b11``, sexagesimal ``1:30`` (90), the booleans ``yes``/``no``/``on``/``off`` (1.2:
  strings; only ``true`` and ``false`` are booleans), and digit separators ``1_000`` (1.2: a
  string);
* and it reads the YAML 1.2 floats that YAML 1.1 leaves as strings: ``1e5`` and ``1.0e5`` are
  100000.0 (not the text ``'1e5'``, which a later check would report as a misleading wrong type);
* an integer of more than :data:`MAX_INT_DIGITS` digits;
* more than :data:`MAX_ALIASES` aliases, a recursive alias, or aliases that expand to more than
  :data:`MAX_NODES` nodes (an alias bomb is refused as soon as it is composed, before any value
  is built from it).

Errors are :class:`YamlError` (a :class:`~analysis.errors.SceneError`), so every command line
that refuses a bad scene or config refuses these in the same one line.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from .errors import SceneError
from .io import UnsafeFile, read_bytes_bounded

#: Largest YAML file read (the project's largest, the config schema, is ~30 kB).
MAX_BYTES = 4 * 2**20
#: Most aliases (``*name``) in one document (the config schema uses 4).
MAX_ALIASES = 64
#: Most nodes a document may expand to, aliases expanded.
MAX_NODES = 200_000
#: Longest integer literal (no value of the project needs more than 19 digits).
MAX_INT_DIGITS = 20

_OCTAL = re.compile(r"[-+]?0[0-7_]+\Z")
_BINARY = re.compile(r"[-+]?0b[01_]+\Z")
#: YAML 1.2 octal (a string to YAML 1.1, 8 to YAML 1.2): refused, so no reader guesses.
_OCTAL12 = re.compile(r"[-+]?0o[0-7]+\Z")
#: YAML 1.2 floats with an exponent that YAML 1.1 (PyYAML) reads as strings: 1e5, 1.0e5, .5E-3.
_FLOAT12 = re.compile(r"[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)[eE][-+]?[0-9]+\Z")
#: The YAML 1.1 booleans that YAML 1.2 reads as strings.
_BOOL11 = ("yes", "no", "on", "off")


class YamlError(SceneError):
    """A YAML file or text refused: ``kind`` says why (``missing``, ``not_file``, ``too_big``,
    ``unreadable``, ``not_utf8``, ``syntax``, ``strict``), ``problem`` what, ``line`` and
    ``column`` where (1-based; None when it is the whole file)."""

    def __init__(self, name: str, kind: str, problem: str, line: int | None = None,
                 column: int | None = None):
        where = f" at line {line}, column {column}" if line is not None else ""
        self.kind, self.problem, self.line, self.column, self.name = kind, problem, line, column, name
        # a syntax error says where first, as PyYAML's own messages do
        self.problem_at = (f"syntax error{where}: {problem}" if kind == "syntax" else f"{problem}{where}")
        super().__init__(name, name, self.problem_at)
        self.args = (f"{name}: {self.problem_at}",)

    def __str__(self):
        return self.args[0]


class _Refused(Exception):
    def __init__(self, problem: str, mark):
        super().__init__(problem)
        self.problem, self.mark = problem, mark


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader (pure Python, so that composing can be bounded) with the refusals above."""

    def __init__(self, stream):
        super().__init__(stream)
        self._aliases = 0
        self._size: dict[int, int] = {}  # id(node) -> nodes it expands to

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            node = super().compose_node(parent, index)
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                raise _Refused(f"more than {MAX_ALIASES} aliases (an alias bomb?)", event.start_mark)
            if id(node) not in self._size:
                raise _Refused(f"a recursive alias *{event.anchor}", event.start_mark)
            return node
        node = super().compose_node(parent, index)
        if isinstance(node, yaml.MappingNode):
            size = 1 + sum(self._size.get(id(k), 1) + self._size.get(id(v), 1) for k, v in node.value)
        elif isinstance(node, yaml.SequenceNode):
            size = 1 + sum(self._size.get(id(v), 1) for v in node.value)
        else:
            size = 1
        if size > MAX_NODES:
            raise _Refused(f"a value that expands to more than {MAX_NODES} nodes (an alias bomb?)",
                           node.start_mark)
        self._size[id(node)] = size
        return node

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen: dict = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    hash(key)
                except TypeError:
                    raise _Refused("a key that is not a scalar", key_node.start_mark) from None
                if key in seen:
                    first = seen[key]
                    raise _Refused(f"duplicate key {key!r} (given first at line {first.line + 1}, column "
                                   f"{first.column + 1}; YAML would keep the last one silently)", key_node.start_mark)
                seen[key] = key_node.start_mark
        return super().construct_mapping(node, deep=deep)

    def construct_yaml_int(self, node):
        text = str(self.construct_scalar(node))
        if ":" in text:
            raise _Refused(f"{text!r} is a YAML 1.1 sexagesimal (base 60) number; quote it, or write "
                           "the number in decimal", node.start_mark)
        if _OCTAL.match(text):
            raise _Refused(f"{text!r} is a YAML 1.1 octal number ({text} would be read as "
                           f"{int(text.replace('_', ''), 8)}); write it without the leading 0, or quote it",
                           node.start_mark)
        if _BINARY.match(text):
            raise _Refused(f"{text!r} is a YAML 1.1 binary number; write it in decimal", node.start_mark)
        if sum(c.isdigit() for c in text) > MAX_INT_DIGITS:
            raise _Refused(f"an integer of {sum(c.isdigit() for c in text)} digits (at most "
                           f"{MAX_INT_DIGITS})", node.start_mark)
        if "_" in text:
            raise _Refused(f"{text!r} uses a YAML 1.1 digit separator (YAML 1.2 reads it as text); write "
                           f"{text.replace('_', '')}, or quote it", node.start_mark)
        return super().construct_yaml_int(node)

    def construct_yaml_float(self, node):
        text = str(self.construct_scalar(node))
        if ":" in text:
            raise _Refused(f"{text!r} is a YAML 1.1 sexagesimal (base 60) number; quote it, or write "
                           "the number in decimal", node.start_mark)
        if "_" in text:
            raise _Refused(f"{text!r} uses a YAML 1.1 digit separator (YAML 1.2 reads it as text); write "
                           f"{text.replace('_', '')}, or quote it", node.start_mark)
        return super().construct_yaml_float(node)

    def construct_yaml_bool(self, node):
        text = str(self.construct_scalar(node))
        if text.lower() in _BOOL11:
            word = "true" if text.lower() in ("yes", "on") else "false"
            raise _Refused(f"{text!r} is a YAML 1.1 boolean ({word}; YAML 1.2 reads it as text); write "
                           f"{word}, or quote it for the text", node.start_mark)
        return super().construct_yaml_bool(node)

    def construct_yaml_str(self, node):
        text = self.construct_scalar(node)
        if node.style is None and _OCTAL12.match(text):
            raise _Refused(f"{text!r} is a YAML 1.2 octal number ({int(text.replace('0o', ''), 8)}; YAML 1.1 "
                           "reads it as text); write it in decimal, or quote it", node.start_mark)
        return super().construct_yaml_str(node)


_StrictLoader.add_constructor("tag:yaml.org,2002:int", _StrictLoader.construct_yaml_int)
_StrictLoader.add_constructor("tag:yaml.org,2002:float", _StrictLoader.construct_yaml_float)
_StrictLoader.add_constructor("tag:yaml.org,2002:bool", _StrictLoader.construct_yaml_bool)
_StrictLoader.add_constructor("tag:yaml.org,2002:str", _StrictLoader.construct_yaml_str)
_StrictLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT12, list("-+.0123456789"))


def load_yaml(text: str, name: str = "<text>") -> Any:
    """The value of a YAML text, read strictly (see the module docstring); YamlError otherwise."""
    loader = None
    try:
        loader = _StrictLoader(text)  # its reader refuses unprintable characters already
        return loader.get_single_data()
    except _Refused as exc:
        m = exc.mark
        raise YamlError(name, "strict", exc.problem, m.line + 1, m.column + 1) from None
    except yaml.YAMLError as exc:
        m = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc).split("\n")[0]
        if m is None:
            raise YamlError(name, "syntax", problem) from None
        raise YamlError(name, "syntax", problem, m.line + 1, m.column + 1) from None
    except RecursionError:
        raise YamlError(name, "strict", "nested too deeply") from None
    finally:
        if loader is not None:
            loader.dispose()


def decode_utf8(raw: bytes, name: str) -> str:
    """``raw`` as UTF-8 text (a leading BOM dropped); YamlError naming the first bad byte."""
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        column = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        hint = " (UTF-16?)" if raw[:2] in (b"\xff\xfe", b"\xfe\xff") else ""
        raise YamlError(name, "not_utf8", f"not UTF-8 text{hint}: byte 0x{raw[exc.start]:02x}",
                        line, column) from None


def read_yaml(path: str | Path, *, max_bytes: int = MAX_BYTES) -> Any:
    """The value of the YAML file ``path``, read strictly and with bounds; YamlError otherwise."""
    name = str(path)
    try:
        raw = read_bytes_bounded(path, max_bytes)
    except FileNotFoundError:
        raise YamlError(name, "missing", "No such file or directory") from None
    except UnsafeFile as exc:
        raise YamlError(name, "too_big" if exc.too_big else "not_file", str(exc)) from None
    except OSError as exc:
        raise YamlError(name, "unreadable", str(exc.strerror or exc)) from None
    return load_yaml(decode_utf8(raw, name), name)


def read_yaml_mapping(path: str | Path, what: str = "a mapping") -> dict:
    """The mapping in the YAML file ``path`` (empty file: {}); YamlError for anything else."""
    data = read_yaml(path)
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise YamlError(str(path), "not_mapping", f"the file holds a {type(data).__name__}, not {what}")
    return data
