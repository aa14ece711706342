"""Reading user files: UTF-8 text and strict YAML, with errors that name the file.

Every file a user hands joulepath (scenario, sidecar, friction YAML, path CSV, friction
log) is read through :func:`read_text` or :func:`load_yaml`, so a missing file, a folder,
a binary or non-UTF-8 file, or a YAML mapping with a key given twice is an
:class:`~joulepath.errors.InvalidInput` naming the file, never a ``UnicodeDecodeError``
or a silently dropped value.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import Any

import yaml

from joulepath.errors import InvalidInput

#: Largest text file read [bytes] (a friction log of hours at 250 Hz fits).
MAX_TEXT_BYTES = 256_000_000
#: Largest YAML file read [bytes]: scenarios and sidecars are kilobytes; a 37 MB,
#: 1e6-point spline scenario took 169 s of parsing before it was refused.
MAX_YAML_BYTES = 4_000_000
#: Largest YAML document after aliases are expanded [nodes], and deepest nesting: an
#: 800-byte alias bomb expands to 10^10 nodes (MemoryError after 61 s), a scenario
#: nested 5000 levels deep overflowed the recursion.
MAX_YAML_NODES = 1_000_000
MAX_YAML_DEPTH = 200


def read_text(path: str | os.PathLike[str], what: str, expected: str = "a text file",
              max_bytes: int = MAX_TEXT_BYTES) -> str:
    """The file's text, decoded as UTF-8 (a byte-order mark is dropped).

    Args:
        path: the file.
        what: what the file is for, e.g. ``"scenario"`` (starts the message).
        expected: what it should be, in words.
        max_bytes: largest size read.

    Raises:
        InvalidInput: missing, a folder, not a regular file (a pipe, a device),
            larger than ``max_bytes``, unreadable, binary (NUL bytes) or not UTF-8.
    """
    p = Path(path)
    if not p.exists():
        raise InvalidInput(what, f"an existing {expected.removeprefix('a ')}",
                           f"'{p}' (not found)")
    if p.is_dir():
        raise InvalidInput(what, expected, f"'{p}' (a folder)")
    try:
        st = os.stat(p)
    except OSError as e:
        raise InvalidInput(what, f"a readable {expected.removeprefix('a ')}",
                           f"'{p}' ({e.strerror})") from e
    if not stat.S_ISREG(st.st_mode):
        # A FIFO would block the read forever, /dev/zero never end.
        raise InvalidInput(what, f"a regular {expected.removeprefix('a ')}",
                           f"'{p}' (a pipe, device or socket)")
    if st.st_size > max_bytes:
        raise InvalidInput(what, f"{expected} of at most {max_bytes / 1e6:g} MB",
                           f"'{p}' ({st.st_size / 1e6:.1f} MB)")
    try:
        with p.open("rb") as f:
            data = f.read(max_bytes + 1)
    except OSError as e:
        raise InvalidInput(what, f"a readable {expected.removeprefix('a ')}",
                           f"'{p}' ({e.strerror})") from e
    if len(data) > max_bytes:
        raise InvalidInput(what, f"{expected} of at most {max_bytes / 1e6:g} MB",
                           f"'{p}' (more)")
    if b"\0" in data:
        raise InvalidInput(what, expected, f"'{p}' (a binary file: NUL bytes)")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise InvalidInput(what, f"{expected} in UTF-8",
                           f"'{p}' (byte 0x{data[e.start]:02x} at offset {e.start} is not "
                           "UTF-8)") from e


class _UniqueKeyLoader(yaml.SafeLoader):
    """yaml.SafeLoader that refuses a mapping key given twice (PyYAML keeps the last)."""

    def construct_mapping(self, node: yaml.MappingNode,
                          deep: bool = False) -> dict[Any, Any]:
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                hash(key)
            except TypeError:
                continue  # SafeLoader reports unhashable keys itself
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    "while constructing a mapping", node.start_mark,
                    f"found duplicate key {key!r} (first on line {seen[key] + 1})",
                    key_node.start_mark)
            seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)


def parse_yaml(text: str, where: str) -> Any:
    """Parse YAML text strictly (duplicate keys are errors).

    Raises:
        InvalidInput: malformed YAML or a duplicate key; the message names ``where`` and
            the line.
    """
    loader = _UniqueKeyLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _check_size(node, where)
        return loader.construct_document(node)
    except RecursionError as e:
        raise InvalidInput(where, f"YAML nested at most {MAX_YAML_DEPTH} levels deep",
                           "deeper nesting") from e
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        what = " ".join(str(e.problem or e.context or "").split())
        raise InvalidInput(where, "valid YAML", f"{what}{at}") from e
    except yaml.YAMLError as e:
        raise InvalidInput(where, "valid YAML", " ".join(str(e).split())) from e
    finally:
        loader.dispose()


def _check_size(root: yaml.Node, where: str) -> None:
    """Refuse a document that aliases expand beyond MAX_YAML_NODES or nests too deep.

    Sizes are counted with aliases expanded (a shared node counts each time it is
    used), in time linear in the distinct nodes (memoised, iterative).
    """
    size: dict[int, int] = {}
    depth: dict[int, int] = {}
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if key in size:
            continue
        kids: list[yaml.Node] = []
        if isinstance(node, yaml.SequenceNode):
            kids = list(node.value)
        elif isinstance(node, yaml.MappingNode):
            kids = [n for pair in node.value for n in pair]
        if not done:
            stack.append((node, True))
            stack.extend((k, False) for k in kids if id(k) not in size)
            if len(stack) > 10 * MAX_YAML_NODES:
                break
            continue
        size[key] = 1 + sum(size.get(id(k), 1) for k in kids)
        depth[key] = 1 + max((depth.get(id(k), 1) for k in kids), default=0)
        if size[key] > MAX_YAML_NODES:
            raise InvalidInput(where, f"YAML of at most {MAX_YAML_NODES:g} values with its "
                               "aliases (&/*) expanded", "more (an alias bomb?)")
        if depth[key] > MAX_YAML_DEPTH:
            raise InvalidInput(where, f"YAML nested at most {MAX_YAML_DEPTH} levels deep",
                               "deeper nesting")


def load_yaml(path: str | os.PathLike[str], what: str) -> Any:
    """Read and strictly parse a YAML file (see :func:`read_text`, :func:`parse_yaml`).

    Args:
        path: the file.
        what: what the file is for (names it when it is missing or not text).
    """
    return parse_yaml(read_text(path, what, "a YAML file", max_bytes=MAX_YAML_BYTES),
                      Path(path).name)
