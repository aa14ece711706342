r"""Read a RAPID module (ABB) into a :class:`~joulepath.program.model.Program`.

A hand-written lexer and recursive-descent parser for the subset cell programs use:
``MODULE``/``ENDMODULE`` (a ``%%%`` header and module attributes allowed), data
declarations (``[LOCAL | TASK] CONST | PERS | VAR``) of robtarget, jointtarget, tooldata,
wobjdata, speeddata, zonedata, loaddata, num and bool, ``PROC``\s without parameters
(the entry routine, ``main`` by default, with every PROC it calls inlined), and the
instructions ``MoveL``, ``MoveC``, ``MoveJ``, ``MoveAbsJ`` (``\V``, ``\T``, ``\Z``,
``\WObj``; ``\Conc`` ignored with a note), ``WaitTime``, ``GripLoad``, ``SetDO``,
``PulseDO``, ``Set``, ``Reset``; expressions ``Offs()``, ``RelTool()``, aggregates and
``+ - * /`` on numbers; ``!`` comments. RAPID is case-insensitive, and so is the reader.

Anything else (``IF``, ``FOR``, assignments, other instructions and functions, arrays,
routine parameters, recursion) is a :class:`~joulepath.errors.ProgramSourceError` naming
the file, line and column and the construct. RAPID's mm, deg and quaternions
(q1..q4 = w, x, y, z; a norm off 1 by more than :data:`~joulepath.program.rapid_data.QUAT_TOL`
is refused, otherwise normalised) become SI units; work objects are applied, so every
target is a TCP pose in the robot's base frame.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from joulepath._textfile import read_text
from joulepath.errors import ProgramSourceError
from joulepath.program.model import (
    Air,
    Event,
    JointTarget,
    Load,
    PoseTarget,
    Process,
    Program,
    Source,
    Step,
    Wait,
)
from joulepath.program.rapid_data import (
    NO_AXIS,
    PREDEFINED,
    QUAT_TOL,
    TOOL0,
    WOBJ0,
    LoadData,
    RJointTarget,
    RobTarget,
    RPose,
    SpeedData,
    ToolData,
    WobjData,
    ZoneData,
    matrix_from_quaternion,
)

#: Largest RAPID module read [bytes] (cell modules are tens of kilobytes).
MAX_MODULE_BYTES = 10_000_000
#: Deepest nesting of expressions, data defined through data, and PROC calls (far
#: beyond cell programs; keeps Python's recursion limit out of reach).
MAX_NESTING = 100

# --------------------------------------------------------------------------- lexer


@dataclass(frozen=True)
class Token:
    """A lexical token: kind (``id``, ``num``, ``str``, ``op``, ``eof``), text, where."""

    kind: str
    text: str
    line: int
    col: int
    pos: int
    end: int


_TOKEN = re.compile(r"""
    (?P<ws>[ \t\r\f\v]+)
  | (?P<nl>\n)
  | (?P<comment>![^\n]*)
  | (?P<header>%%%)
  | (?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)
  | (?P<id>[A-Za-z][A-Za-z0-9_]*)
  | (?P<str>"(?:[^"\n]|"")*")
  | (?P<op>:=|<>|<=|>=|[,;()\[\]{}\\+\-*/:=<>.])
  | (?P<bad>.)
""", re.VERBOSE | re.DOTALL)


def tokenize(text: str, file: str) -> list[Token]:
    """The tokens of a RAPID text (comments, blanks and the ``%%%`` header dropped).

    Raises:
        ProgramSourceError: a character that starts no token, an unterminated string
            or ``%%%`` header.
    """
    out: list[Token] = []
    line, line_start = 1, 0
    skip_to = 0
    for m in _TOKEN.finditer(text):
        pos = m.start()
        if pos < skip_to:  # inside a %%% header
            if m.lastgroup == "nl":
                line += 1
                line_start = m.end()
            continue
        kind = m.lastgroup or ""
        if kind == "nl":
            line += 1
            line_start = m.end()
        elif kind == "header":
            close = text.find("%%%", m.end())
            if close < 0:
                raise ProgramSourceError(file, line, pos - line_start + 1, "%%%", "a '%%%' "
                                         "header that is never closed (expected a second "
                                         "'%%%' line)")
            skip_to = close + 3
        elif kind == "bad":
            ch = text[pos]
            what = "an unterminated string" if ch == '"' else f"the character {ch!r}"
            raise ProgramSourceError(file, line, pos - line_start + 1,
                                     text[pos:pos + 20].split("\n")[0],
                                     f"{what} is not RAPID joulepath reads")
        elif kind not in ("ws", "comment"):
            out.append(Token(kind, m.group(), line, pos - line_start + 1, pos, m.end()))
    n = len(text)
    out.append(Token("eof", "end of file", line, n - line_start + 1, n, n))
    return out


# --------------------------------------------------------------------------- syntax tree


@dataclass(frozen=True)
class Expr:
    """An expression node: ``kind`` (num, str, bool, name, agg, call, neg, bin), its token."""

    kind: str
    tok: Token
    value: Any = None
    items: tuple[Any, ...] = ()


@dataclass(frozen=True)
class Arg:
    r"""An argument: positional (``name`` None) or optional ``\name[:= expr]``."""

    tok: Token
    name: str | None
    expr: Expr | None


@dataclass(frozen=True)
class Decl:
    """A data declaration ``CONST type name := expr;``."""

    tok: Token
    type: str
    name: str
    expr: Expr | None


@dataclass(frozen=True)
class Stmt:
    """An instruction or procedure call with its arguments; ``end`` is the offset after ``;``."""

    tok: Token
    args: tuple[Arg, ...]
    end: int


@dataclass(frozen=True)
class Proc:
    """An argument-free ``PROC``: its local data and its statements."""

    tok: Token
    name: str
    decls: dict[str, Decl]
    body: tuple[Stmt, ...]


@dataclass(frozen=True)
class Module:
    """A parsed ``MODULE``."""

    tok: Token
    name: str
    decls: dict[str, Decl]
    procs: dict[str, Proc]


#: Data types the reader knows (declarations and aggregates).
DATA_TYPES = ("robtarget", "jointtarget", "tooldata", "wobjdata", "speeddata", "zonedata",
              "loaddata", "num", "bool")
_UNSUPPORTED_STATEMENTS = {
    "IF", "ELSE", "ELSEIF", "ENDIF", "WHILE", "ENDWHILE", "FOR", "ENDFOR", "TEST", "CASE",
    "ENDTEST", "GOTO", "RETURN", "EXIT", "RAISE", "RETRY", "TRYNEXT", "ERROR", "UNDO",
    "BACKWARD", "CONNECT", "STOP", "BREAK", "DEFAULT", "THEN", "DO",
}
_UNSUPPORTED_ROUTINES = {"FUNC": "FUNC routines", "TRAP": "TRAP routines",
                         "RECORD": "RECORD definitions", "ALIAS": "ALIAS definitions"}
_SUBSET = ("joulepath reads straight-line programs: moves, WaitTime, GripLoad, "
           "SetDO/PulseDO/Set/Reset and calls of argument-free PROCs")


class _Parser:
    def __init__(self, tokens: list[Token], file: str) -> None:
        self.toks = tokens
        self.i = 0
        self.file = file
        self.depth = 0

    # -- helpers
    def err(self, tok: Token, reason: str) -> ProgramSourceError:
        return ProgramSourceError(self.file, tok.line, tok.col, tok.text, reason)

    @property
    def peek(self) -> Token:
        return self.toks[self.i]

    def next(self) -> Token:
        tok = self.toks[self.i]
        if tok.kind != "eof":
            self.i += 1
        return tok

    def is_op(self, text: str) -> bool:
        tok = self.toks[self.i]
        return tok.kind == "op" and tok.text == text

    def is_kw(self, *words: str) -> bool:
        return self.peek.kind == "id" and self.peek.text.upper() in words

    def expect_op(self, text: str, what: str = "") -> Token:
        if not self.is_op(text):
            raise self.err(self.peek, f"expected '{text}'{what}")
        return self.next()

    def expect_id(self, what: str) -> Token:
        if self.peek.kind != "id":
            raise self.err(self.peek, f"expected {what}")
        return self.next()

    # -- module
    def module(self) -> Module:
        if not self.is_kw("MODULE"):
            raise self.err(self.peek, "expected 'MODULE name' (a RAPID module)")
        mod_tok = self.next()
        name = self.expect_id("the module's name").text
        if self.is_op("("):  # attributes: SYSMODULE, NOSTEPIN, ...
            self.next()
            while not self.is_op(")"):
                self.expect_id("a module attribute")
                if self.is_op(","):
                    self.next()
            self.next()
        decls: dict[str, Decl] = {}
        procs: dict[str, Proc] = {}
        while not self.is_kw("ENDMODULE"):
            tok = self.peek
            if tok.kind == "eof":
                raise self.err(tok, f"module '{name}' has no ENDMODULE")
            local = False
            if self.is_kw("LOCAL"):
                self.next()
                local = True
            if self.is_kw("PROC"):
                proc = self.proc()
                if proc.name.lower() in procs:
                    raise self.err(proc.tok, f"PROC {proc.name} is declared twice")
                procs[proc.name.lower()] = proc
            elif self.is_kw("CONST", "PERS", "VAR", "TASK"):
                d = self.decl()
                _add(decls, d, self)
            elif self.peek.kind == "id" and self.peek.text.upper() in _UNSUPPORTED_ROUTINES:
                raise self.err(self.peek, f"{_UNSUPPORTED_ROUTINES[self.peek.text.upper()]} "
                               "are not supported (only PROCs without parameters)")
            else:
                what = "PROC or data declaration" + (" after LOCAL" if local else "")
                raise self.err(self.peek, f"expected a {what} (CONST, PERS, VAR, PROC) "
                               "or ENDMODULE")
        self.next()
        if self.peek.kind != "eof":
            raise self.err(self.peek, "text after ENDMODULE (one module per file)")
        return Module(mod_tok, name, decls, procs)

    def decl(self) -> Decl:
        if self.is_kw("TASK"):
            self.next()
            if not self.is_kw("PERS"):
                raise self.err(self.peek, "expected PERS after TASK")
        storage = self.next()
        type_tok = self.expect_id("a data type")
        ty = type_tok.text.lower()
        if ty not in DATA_TYPES:
            raise self.err(type_tok, f"data type '{type_tok.text}' is not supported "
                           f"(supported: {', '.join(DATA_TYPES)})")
        name_tok = self.expect_id("the data's name")
        if self.is_op("{"):
            raise self.err(self.peek, "arrays are not supported (declare each value by name)")
        expr = None
        if self.is_op(":="):
            self.next()
            expr = self.expr()
        elif ty not in ("num", "bool"):
            raise self.err(name_tok, f"{storage.text.upper()} {ty} {name_tok.text} needs a "
                           "value (':= [...]'); joulepath does not read values left to "
                           "the controller")
        self.expect_op(";", " after the declaration")
        return Decl(name_tok, ty, name_tok.text, expr)

    def proc(self) -> Proc:
        self.next()  # PROC
        name_tok = self.expect_id("the PROC's name")
        self.expect_op("(", " after the PROC's name")
        if not self.is_op(")"):
            raise self.err(self.peek, f"PROC {name_tok.text} has parameters; only "
                           "argument-free PROCs are read (they are inlined)")
        self.next()
        decls: dict[str, Decl] = {}
        body: list[Stmt] = []
        while not self.is_kw("ENDPROC"):
            tok = self.peek
            if tok.kind == "eof":
                raise self.err(tok, f"PROC {name_tok.text} has no ENDPROC")
            if self.is_kw("CONST", "PERS", "VAR", "TASK", "LOCAL"):
                if self.is_kw("LOCAL"):
                    raise self.err(tok, "LOCAL inside a PROC (routine data are local "
                                   "already)")
                _add(decls, self.decl(), self)
                continue
            body.append(self.statement())
        self.next()
        return Proc(name_tok, name_tok.text, decls, tuple(body))

    def statement(self) -> Stmt:
        tok = self.peek
        if tok.kind != "id":
            raise self.err(tok, f"expected an instruction; {_SUBSET}")
        word = tok.text.upper()
        if word in _UNSUPPORTED_STATEMENTS:
            raise self.err(tok, f"unsupported construct '{tok.text}'; {_SUBSET}")
        if word in ("PROC", "ENDMODULE", "MODULE"):
            raise self.err(tok, "expected ENDPROC before this")
        self.next()
        if self.is_op(":="):
            raise self.err(tok, f"assignment to '{tok.text}' is not supported; {_SUBSET}")
        if self.is_op("."):
            raise self.err(self.peek, "component access and assignment are not supported")
        args = self.args(";")
        end = self.expect_op(";", " at the end of the instruction").end
        return Stmt(tok, tuple(args), end)

    def args(self, closing: str) -> list[Arg]:
        out: list[Arg] = []
        if self.is_op(closing):
            return out
        while True:
            if self.is_op("\\"):
                self.next()
                name = self.expect_id("an optional argument's name after '\\'")
                expr = None
                if self.is_op(":="):
                    self.next()
                    expr = self.expr()
                out.append(Arg(name, name.text, expr))
            else:
                start = self.peek
                e = self.expr()
                if e.kind == "name" and self.is_op(":="):
                    raise self.err(start, "named arguments ('Name := value') are not "
                                   "supported; give the arguments in order")
                out.append(Arg(start, None, e))
            if self.is_op(","):
                self.next()
                continue
            if self.is_op("\\"):
                continue
            if self.is_op(closing):
                return out
            raise self.err(self.peek, f"expected ',' or '{closing}' between arguments")

    # -- expressions
    def expr(self) -> Expr:
        self.depth += 1
        if self.depth > MAX_NESTING:
            raise self.err(self.peek, f"expression nested more than {MAX_NESTING} deep")
        left = self.term()
        while self.is_op("+") or self.is_op("-"):
            op = self.next()
            left = Expr("bin", op, op.text, (left, self.term()))
        self.depth -= 1
        return left

    def term(self) -> Expr:
        left = self.factor()
        while self.is_op("*") or self.is_op("/"):
            op = self.next()
            left = Expr("bin", op, op.text, (left, self.factor()))
        return left

    def factor(self) -> Expr:
        tok = self.peek
        if self.is_op("-") or self.is_op("+"):
            self.next()
            inner = self.factor()
            return inner if tok.text == "+" else Expr("neg", tok, None, (inner,))
        if tok.kind == "num":
            self.next()
            return Expr("num", tok, float(tok.text))
        if tok.kind == "str":
            self.next()
            return Expr("str", tok, tok.text[1:-1].replace('""', '"'))
        if tok.kind == "id":
            self.next()
            if tok.text.upper() in ("TRUE", "FALSE"):
                return Expr("bool", tok, tok.text.upper() == "TRUE")
            if self.is_op("("):
                self.next()
                args = self.args(")")
                self.next()
                return Expr("call", tok, tok.text, tuple(args))
            if self.is_op("{"):
                raise self.err(self.peek, "arrays are not supported")
            if self.is_op("."):
                raise self.err(self.peek, "component access ('p.trans') is not supported")
            return Expr("name", tok, tok.text)
        if self.is_op("["):
            self.next()
            items = [self.expr()]
            while self.is_op(","):
                self.next()
                items.append(self.expr())
            self.expect_op("]", " to close the aggregate")
            return Expr("agg", tok, None, tuple(items))
        if self.is_op("("):
            self.next()
            inner = self.expr()
            self.expect_op(")")
            return inner
        if self.is_op("*"):
            raise self.err(tok, "'*' (a target stored in the instruction) is not supported; "
                           "declare the target by name")
        raise self.err(tok, "expected an expression (a number, a name, an aggregate "
                       "[...], Offs() or RelTool())")


def _add(decls: dict[str, Decl], d: Decl, p: _Parser) -> None:
    key = d.name.lower()
    if key in decls:
        raise p.err(d.tok, f"'{d.name}' is declared twice")
    if key in PREDEFINED:
        raise p.err(d.tok, f"'{d.name}' redeclares ABB's predefined {PREDEFINED[key][0]}; "
                    "give it another name")
    decls[key] = d


def parse_module(text: str, file: str = "<rapid>") -> Module:
    """The syntax tree of one RAPID module.

    Raises:
        ProgramSourceError: a construct outside the subset, or malformed text.
    """
    return _Parser(tokenize(text, file), file).module()


# --------------------------------------------------------------------------- values

#: Aggregate layouts: type -> component types.
_RECORDS: dict[str, tuple[str, ...]] = {
    "pos": ("num",) * 3,
    "orient": ("num",) * 4,
    "pose": ("pos", "orient"),
    "confdata": ("num",) * 4,
    "extjoint": ("num",) * 6,
    "robjoint": ("num",) * 6,
    "robtarget": ("pos", "orient", "confdata", "extjoint"),
    "jointtarget": ("robjoint", "extjoint"),
    "loaddata": ("num", "pos", "orient", "num", "num", "num"),
    "tooldata": ("bool", "pose", "loaddata"),
    "wobjdata": ("bool", "bool", "string", "pose", "pose"),
    "speeddata": ("num",) * 4,
    "zonedata": ("bool",) + ("num",) * 6,
}
_LAYOUT_WORDS = {
    "robtarget": "[trans, rot, robconf, extax]",
    "jointtarget": "[robax, extax]",
    "loaddata": "[mass, cog, aom, ix, iy, iz]",
    "tooldata": "[robhold, tframe, tload]",
    "wobjdata": "[robhold, ufprog, ufmec, uframe, oframe]",
    "speeddata": "[v_tcp, v_ori, v_leax, v_reax]",
    "zonedata": "[finep, pzone_tcp, pzone_ori, pzone_eax, zone_ori, zone_leax, zone_reax]",
    "pose": "[[x, y, z], [q1, q2, q3, q4]]",
    "orient": "[q1, q2, q3, q4]",
    "pos": "[x, y, z]",
    "confdata": "[cf1, cf4, cf6, cfx]",
    "extjoint": "[eax_a, ..., eax_f]",
    "robjoint": "[rax_1, ..., rax_6]",
}


def _quaternion_from_matrix(r: np.ndarray) -> np.ndarray:
    x, y, z, w = Rotation.from_matrix(r).as_quat()
    q = np.array([w, x, y, z])
    return -q if q[0] < 0 else q


def _rotation_xyz(rx: float, ry: float, rz: float) -> np.ndarray:
    """Rx·Ry·Rz of angles [deg]: about x, then the new y, then the new z (RelTool)."""
    return np.asarray(Rotation.from_euler("XYZ", [rx, ry, rz], degrees=True).as_matrix())


@dataclass(frozen=True)
class _Instr:
    """One instruction: positional argument types and names, optional arguments."""

    positional: tuple[tuple[str, str], ...]
    options: dict[str, str | None]  # name (lower) -> type, or None for a switch
    ignored: tuple[str, ...] = ()


_MOVE_OPTS: dict[str, str | None] = {"conc": None, "v": "num", "t": "num", "z": "num",
                                     "wobj": "wobjdata"}
_INSTRUCTIONS: dict[str, _Instr] = {
    "movel": _Instr((("ToPoint", "robtarget"), ("Speed", "speeddata"), ("Zone", "zonedata"),
                     ("Tool", "tooldata")), _MOVE_OPTS, ("conc",)),
    "movej": _Instr((("ToPoint", "robtarget"), ("Speed", "speeddata"), ("Zone", "zonedata"),
                     ("Tool", "tooldata")), _MOVE_OPTS, ("conc",)),
    "movec": _Instr((("CirPoint", "robtarget"), ("ToPoint", "robtarget"),
                     ("Speed", "speeddata"), ("Zone", "zonedata"), ("Tool", "tooldata")),
                    _MOVE_OPTS, ("conc",)),
    "moveabsj": _Instr((("ToJointPos", "jointtarget"), ("Speed", "speeddata"),
                        ("Zone", "zonedata"), ("Tool", "tooldata")),
                       {**_MOVE_OPTS, "noeoffs": None}, ("conc", "noeoffs")),
    "waittime": _Instr((("Time", "num"),), {"inpos": None}),
    "gripload": _Instr((("Load", "loaddata"),), {}),
    "setdo": _Instr((("Signal", "signal"), ("Value", "num")), {"sdelay": "num", "sync": None},
                    ("sdelay", "sync")),
    "pulsedo": _Instr((("Signal", "signal"),), {"high": None, "plength": "num"},
                      ("high", "plength")),
    "set": _Instr((("Signal", "signal"),), {}),
    "reset": _Instr((("Signal", "signal"),), {}),
}
_FUNCTIONS = ("Offs", "RelTool")
_OPTION_NAMES = {"conc": "Conc", "v": "V", "t": "T", "z": "Z", "wobj": "WObj",
                 "noeoffs": "NoEOffs", "inpos": "InPos", "sdelay": "SDelay", "sync": "Sync",
                 "high": "High", "plength": "PLength"}


class _Reader:
    """Evaluates declarations and runs the entry routine into steps."""

    def __init__(self, module: Module, file: str, text: str) -> None:
        self.mod = module
        self.file = file
        self.text = text
        self.cache: dict[int, Any] = {}
        self.busy: set[int] = set()
        self.steps: list[Step] = []
        self.notes: list[str] = []

    def err(self, tok: Token, reason: str) -> ProgramSourceError:
        return ProgramSourceError(self.file, tok.line, tok.col, tok.text, reason)

    def where(self, tok: Token) -> str:
        return f"{self.file}:{tok.line}:{tok.col}"

    # -- data
    def lookup(self, tok: Token, scope: dict[str, Decl]) -> tuple[str, Any]:
        key = tok.text.lower()
        decl = scope.get(key) or self.mod.decls.get(key)
        if decl is not None:
            return decl.type, self.value_of(decl, scope if key in scope else {})
        if key in PREDEFINED:
            return PREDEFINED[key]
        if key in self.mod.procs:
            raise self.err(tok, f"'{tok.text}' is a PROC, not data")
        raise self.err(tok, f"unknown name '{tok.text}' (not declared in module "
                       f"{self.mod.name} and not ABB predefined data)")

    def value_of(self, decl: Decl, scope: dict[str, Decl]) -> Any:
        k = id(decl)
        if k in self.cache:
            return self.cache[k]
        if k in self.busy:
            raise self.err(decl.tok, f"'{decl.name}' is defined through itself")
        if len(self.busy) >= MAX_NESTING:
            raise self.err(decl.tok, f"'{decl.name}' is defined through a chain of more "
                           f"than {MAX_NESTING} other data")
        self.busy.add(k)
        if decl.expr is None:
            v: Any = 0.0 if decl.type == "num" else False
        else:
            v = self.ev(decl.expr, decl.type, scope)
        self.busy.discard(k)
        self.cache[k] = v
        return v

    def ev(self, e: Expr, ty: str, scope: dict[str, Decl]) -> Any:
        """The value of ``e`` as RAPID type ``ty`` (a number, bool, str or a record)."""
        if e.kind == "name":
            got, v = self.lookup(e.tok, scope)
            if got != ty:
                raise self.err(e.tok, f"expected {_a(ty)}, but '{e.tok.text}' is {_a(got)}")
            return v
        if e.kind in ("num", "neg", "bin"):
            if ty != "num":
                shape = f" {_LAYOUT_WORDS[ty]}" if ty in _LAYOUT_WORDS else ""
                raise self.err(e.tok, f"expected {_a(ty)}{shape}, got a number")
            return self.num(e, scope)
        if e.kind == "bool":
            if ty != "bool":
                raise self.err(e.tok, f"expected {_a(ty)}, got {e.tok.text.upper()}")
            return e.value
        if e.kind == "str":
            if ty != "string":
                raise self.err(e.tok, f"expected {_a(ty)}, got a string")
            return e.value
        if e.kind == "call":
            return self.call(e, ty, scope)
        # aggregate
        if ty not in _RECORDS:
            raise self.err(e.tok, f"expected {_a(ty)}, got an aggregate [...]")
        layout = _RECORDS[ty]
        if len(e.items) != len(layout):
            raise self.err(e.tok, f"{ty} has {len(layout)} components "
                           f"{_LAYOUT_WORDS[ty]}, got {len(e.items)}")
        parts = [self.ev(item, t, scope) for item, t in zip(e.items, layout, strict=True)]
        return self.build(ty, parts, e)

    def num(self, e: Expr, scope: dict[str, Decl]) -> float:
        x = self._num(e, scope)
        if not math.isfinite(x):
            raise self.err(e.tok, f"a number out of range ({x}); RAPID numbers are finite")
        return x

    def _num(self, e: Expr, scope: dict[str, Decl]) -> float:
        if e.kind == "num":
            return float(e.value)
        if e.kind == "name":
            return float(self.ev(e, "num", scope))
        if e.kind == "neg":
            return -self.num(e.items[0], scope)
        if e.kind == "bin":
            a, b = (self.num(x, scope) for x in e.items)
            if e.value == "/" and b == 0.0:
                raise self.err(e.tok, "division by zero")
            ops: dict[str, Callable[[float, float], float]] = {
                "+": lambda x, y: x + y, "-": lambda x, y: x - y,
                "*": lambda x, y: x * y, "/": lambda x, y: x / y}
            return ops[e.value](a, b)
        return float(self.ev(e, "num", scope))

    def build(self, ty: str, p: list[Any], e: Expr) -> Any:
        items = e.items
        if ty in ("pos", "extjoint", "robjoint", "speeddata"):
            if ty == "speeddata":
                if p[0] <= 0 or p[1] <= 0:
                    raise self.err(e.tok, f"speeddata v_tcp and v_ori must be positive, got "
                                   f"{p[0]:g} mm/s and {p[1]:g} deg/s")
                return SpeedData(*p)
            return np.array(p, dtype=float)
        if ty == "orient":
            q = np.array(p, dtype=float)
            norm = float(np.linalg.norm(q))
            if abs(norm - 1.0) > QUAT_TOL:
                raise self.err(e.tok, f"quaternion [q1, q2, q3, q4] of norm {norm:.6g}; "
                               f"expected a unit quaternion (within {QUAT_TOL:g})")
            return q / norm
        if ty == "confdata":
            if any(abs(x - round(x)) > 1e-9 for x in p):
                raise self.err(e.tok, "confdata [cf1, cf4, cf6, cfx] are integers")
            return tuple(int(round(x)) for x in p)
        if ty == "pose":
            return RPose(p[0], p[1])
        if ty == "robtarget":
            self.no_external_axes(p[3], items[3])
            return RobTarget(RPose(p[0], p[1]), p[2], p[3])
        if ty == "jointtarget":
            self.no_external_axes(p[1], items[1])
            return RJointTarget(p[0], p[1])
        if ty == "loaddata":
            if p[0] < 0 or min(p[3:]) < 0:
                raise self.err(e.tok, "loaddata mass and moments of inertia must not be "
                               "negative")
            return LoadData(p[0], p[1], p[2], p[3], p[4], p[5])
        if ty == "tooldata":
            return ToolData(p[0], p[1], p[2])
        if ty == "wobjdata":
            return WobjData(p[0], p[1], p[2], p[3], p[4])
        # zonedata
        if min(p[1:]) < 0:
            raise self.err(e.tok, "zonedata sizes must not be negative")
        return ZoneData(*p)

    def no_external_axes(self, ax: np.ndarray, e: Expr) -> None:
        if np.any(np.abs(ax) < NO_AXIS):
            raise self.err(e.tok, "external axes are not supported (write 9E9 for each "
                           "unused axis)")

    def call(self, e: Expr, ty: str, scope: dict[str, Decl]) -> Any:
        name = str(e.value)
        if name.lower() not in ("offs", "reltool"):
            raise self.err(e.tok, f"function '{name}' is not supported (only "
                           f"{', '.join(_FUNCTIONS)})")
        if ty != "robtarget":
            raise self.err(e.tok, f"expected {_a(ty)}, but {name}() gives a robtarget")
        pos = [a for a in e.items if a.name is None]
        opts = {a.name.lower(): a for a in e.items if a.name is not None}
        if len(pos) != 4:
            raise self.err(e.tok, f"{name}(Point, X, Y, Z) takes 4 arguments, got {len(pos)}")
        p: RobTarget = self.ev(pos[0].expr, "robtarget", scope)
        d = np.array([self.num(a.expr, scope) for a in pos[1:]])
        if name.lower() == "offs":
            if opts:
                a = next(iter(opts.values()))
                raise self.err(a.tok, "Offs() takes no optional arguments")
            return dataclasses.replace(p, pose=RPose(p.pose.trans + d, p.pose.rot))
        rot = {"rx": 0.0, "ry": 0.0, "rz": 0.0}
        for k, a in opts.items():
            if k not in rot:
                raise self.err(a.tok, f"RelTool() has no optional argument \\{a.name} "
                               "(\\Rx, \\Ry, \\Rz [deg])")
            if a.expr is None:
                raise self.err(a.tok, f"\\{a.name} needs a value (\\{a.name}:=30)")
            rot[k] = self.num(a.expr, scope)
        r0 = matrix_from_quaternion(p.pose.rot)
        r1 = r0 @ _rotation_xyz(rot["rx"], rot["ry"], rot["rz"])
        return dataclasses.replace(p, pose=RPose(p.pose.trans + r0 @ d,
                                                 _quaternion_from_matrix(r1)))

    # -- execution
    def run(self, routine: str) -> None:
        proc = self.mod.procs.get(routine.lower())
        if proc is None:
            have = ", ".join(p.name for p in self.mod.procs.values()) or "none"
            raise self.err(self.mod.tok, f"module {self.mod.name} has no PROC {routine} "
                           f"(its PROCs: {have})")
        for d in self.mod.decls.values():  # every declaration is checked, used or not
            self.value_of(d, {})
        self.call_proc(proc, [])

    def call_proc(self, proc: Proc, stack: list[str]) -> None:
        for d in proc.decls.values():
            self.value_of(d, proc.decls)
        stack = [*stack, proc.name]
        for st in proc.body:
            key = st.tok.text.lower()
            if key in _INSTRUCTIONS:
                self.instruction(st, key, proc.decls)
            elif key in self.mod.procs:
                if st.args:
                    raise self.err(st.args[0].tok, f"PROC {st.tok.text} takes no arguments")
                callee = self.mod.procs[key]
                if len(stack) >= MAX_NESTING:
                    raise self.err(st.tok, f"PROC calls nested more than {MAX_NESTING} deep")
                if callee.name in stack:
                    chain = " → ".join([*stack, callee.name])
                    raise self.err(st.tok, f"recursion ({chain}): joulepath inlines PROC "
                                   "calls, so a PROC must not call itself")
                self.call_proc(callee, stack)
            else:
                raise self.err(st.tok, f"unsupported instruction '{st.tok.text}' (not a PROC "
                               f"of module {self.mod.name}); {_SUBSET}")

    def source(self, st: Stmt) -> Source:
        text = " ".join(self.text[st.tok.pos:st.end].split())
        return Source(self.file, st.tok.line, st.tok.col, text)

    def instruction(self, st: Stmt, key: str, scope: dict[str, Decl]) -> None:
        spec = _INSTRUCTIONS[key]
        name = st.tok.text
        pos = [a for a in st.args if a.name is None]
        opts: dict[str, Arg] = {}
        for a in st.args:
            if a.name is None:
                continue
            k = a.name.lower()
            if k not in spec.options:
                known = ", ".join("\\" + _OPTION_NAMES[o] for o in spec.options) or "none"
                raise self.err(a.tok, f"optional argument \\{a.name} of {name} is not "
                               f"supported (accepted: {known})")
            if k in opts:
                raise self.err(a.tok, f"\\{a.name} is given twice")
            if spec.options[k] is None and a.expr is not None:
                raise self.err(a.tok, f"\\{a.name} is a switch and takes no value")
            if spec.options[k] is not None and a.expr is None:
                raise self.err(a.tok, f"\\{a.name} needs a value (\\{a.name}:=...)")
            opts[k] = a
        if len(pos) != len(spec.positional):
            names = ", ".join(n for n, _ in spec.positional)
            raise self.err(st.tok, f"{name} takes {len(spec.positional)} argument"
                           f"{'s' if len(spec.positional) > 1 else ''} ({names}), "
                           f"got {len(pos)}")
        for k in spec.ignored:
            if k in opts:
                self.notes.append(f"{self.where(opts[k].tok)}: \\{opts[k].name} of {name} "
                                  "ignored")
        src = self.source(st)
        vals: list[Any] = []
        for a, (_, ty) in zip(pos, spec.positional, strict=True):
            assert a.expr is not None
            if ty == "signal":
                if a.expr.kind != "name":
                    raise self.err(a.tok, f"expected a signal name, got {a.tok.text}")
                vals.append(a.expr.tok.text)
            else:
                vals.append(self.ev(a.expr, ty, scope))
        ov = {k: (None if a.expr is None else self.ev(a.expr, spec.options[k] or "", scope))
              for k, a in opts.items()}
        if key.startswith("move"):
            self.move(key, st, pos, vals, ov, opts, src)
        elif key == "waittime":
            t = float(vals[0])
            if t < 0:
                raise self.err(pos[0].tok, f"WaitTime of negative time ({t:g} s)")
            if "inpos" in ov:
                self.notes.append(f"{self.where(opts['inpos'].tok)}: \\InPos: the wait "
                                  "starts at standstill, as every wait here does")
            self.stop_before(src, "WaitTime")
            self.steps.append(Wait(t, src))
        elif key == "gripload":
            self.steps.append(Load(vals[0].payload(), src))
        else:
            self.steps.append(Event(" ".join([name, *(_fmt(v) for v in vals)]), src))

    def move(self, key: str, st: Stmt, pos: list[Arg], vals: list[Any],
             ov: dict[str, Any], opts: dict[str, Arg], src: Source) -> None:
        speed: SpeedData
        zone: ZoneData
        tool: ToolData
        *targets, speed, zone, tool = vals
        wobj: WobjData = ov.get("wobj", WOBJ0)
        if "wobj" in opts:
            self.check_wobj(wobj, opts["wobj"])
        if not tool.robhold:
            raise self.err(pos[-1].tok, "a stationary tool (tooldata robhold FALSE) is not "
                           "supported; joulepath plans robot-held tools")
        v_tcp = speed.v_tcp
        if "v" in ov:
            if ov["v"] <= 0:
                raise self.err(opts["v"].tok, f"\\V must be positive, got {ov['v']:g} mm/s")
            v_tcp = ov["v"]
        duration = None
        if "t" in ov:
            if ov["t"] <= 0:
                raise self.err(opts["t"].tok, f"\\T must be positive, got {ov['t']:g} s")
            duration = float(ov["t"])
        radius = zone.pzone_tcp
        if "z" in ov:
            if ov["z"] < 0:
                raise self.err(opts["z"].tok, f"\\Z must not be negative, got {ov['z']:g} mm")
            radius = ov["z"]
        zone_m = 0.0 if zone.finep else float(radius) * 1e-3
        tool_m = tool.tframe.matrix()
        tool_load = None if tool is TOOL0 else tool.tload.payload()
        base = wobj.matrix()
        if key == "moveabsj":
            jt: RJointTarget = targets[0]
            target: PoseTarget | JointTarget = JointTarget(np.radians(jt.robax),
                                                           name=_target_name(pos[0]))
        else:
            poses = [self.pose(t, base, pos[i]) for i, t in enumerate(targets)]
            target = poses[-1]
        if key in ("movej", "moveabsj"):
            self.steps.append(Air(target, src, speed=None if math.isinf(v_tcp) else
                                  v_tcp * 1e-3, zone=zone_m, tool=tool_m, tool_load=tool_load,
                                  duration=duration))
            return
        assert isinstance(target, PoseTarget)
        self.steps.append(Process(None, target, v_tcp * 1e-3, src,
                                  via=poses[0] if key == "movec" else None,
                                  orientation_speed=math.radians(speed.v_ori), zone=zone_m,
                                  tool=tool_m, tool_load=tool_load, duration=duration))

    def pose(self, t: RobTarget, base: np.ndarray, arg: Arg) -> PoseTarget:
        T = base @ t.pose.matrix()
        return PoseTarget(T[:3, 3].copy(), T[:3, :3].copy(), config=t.robconf,
                          name=_target_name(arg))

    def check_wobj(self, w: WobjData, arg: Arg) -> None:
        if w.robhold:
            raise self.err(arg.tok, "a work object held by the robot (wobjdata robhold TRUE, "
                           "a stationary tool) is not supported")
        if not w.ufprog:
            raise self.err(arg.tok, "a moving user frame (wobjdata ufprog FALSE, coordinated "
                           "with a mechanical unit) is not supported")

    def stop_before(self, src: Source, what: str) -> None:
        """The move before a wait ends at rest: the controller cannot blend across it.

        The zone stays as written (it is written back as such); the planner stops there
        and says why (:attr:`joulepath.program.resolve.ResolvedMove.zone_stop`).
        """
        for i in range(len(self.steps) - 1, -1, -1):
            s = self.steps[i]
            if isinstance(s, Process | Air):
                if s.zone > 0:
                    self.notes.append(f"{s.source}: zone {s.zone * 1e3:g} mm before {what} at "
                                      f"line {src.line} acts as fine (the robot stops there)")
                return


def _a(ty: str) -> str:
    return ("an " if ty[0] in "aeiou" else "a ") + ty


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def _target_name(arg: Arg) -> str:
    e = arg.expr
    if e is not None and e.kind == "name":
        return e.tok.text
    return ""


def parse_rapid(text: str, file: str = "<rapid>", routine: str = "main") -> Program:
    """The program a RAPID module's entry routine runs, in SI units and the base frame.

    Args:
        text: the module's text.
        file: its name, for :class:`~joulepath.program.model.Source` and errors.
        routine: the entry PROC (case-insensitive).

    Raises:
        ProgramSourceError: a construct outside the subset, malformed text, an unknown
            name, a non-unit quaternion, a value of the wrong type, recursion.
    """
    module = parse_module(text, file)
    reader = _Reader(module, file, text)
    reader.run(routine)
    return Program(module.name, tuple(reader.steps), notes=tuple(reader.notes))


def read_rapid(path: str | Path, routine: str = "main") -> Program:
    """Read a RAPID module file (``.mod``) into a Program; see :func:`parse_rapid`.

    Raises:
        InvalidInput: a missing, binary or non-UTF-8 file.
        ProgramSourceError: as :func:`parse_rapid`.
    """
    text = read_text(path, "RAPID module", "a RAPID module (.mod text)",
                     max_bytes=MAX_MODULE_BYTES)
    return parse_rapid(text, str(path), routine)
