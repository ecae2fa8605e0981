"""The reference's calculator-script tokenizer (``CIccFuncTokenizer``), both modes.

- Reference mode (``refs=True``, used when flattening macros and named references): a
  token is everything up to white space or a comment, so ``call{name}``, ``in(0,3)`` and
  ``tget{v[1,2]}`` are single tokens.
- Plain mode (``refs=False``, used by the function parser): ``{`` and ``}`` are tokens of
  their own; ``(...)`` and ``[...]`` argument lists are separate tokens that follow an
  operation name.

Comments start with ``%``, ``;`` or ``/`` and run to the end of the line, as in the
reference.
"""

from __future__ import annotations

_WHITE = " \n\r\t"
_COMMENT = "%;/"


class Tokenizer:
    """Walk a function text token by token (``next()`` returns the token or ``None``)."""

    def __init__(self, text: str, refs: bool = False):
        self.text = text
        self.pos = 0
        self.refs = refs
        self.token = ""
        self._lpos = 0
        self._lcount = 1

    def line(self) -> int:
        """1-based line number of the current position (for messages)."""
        if self.pos < self._lpos:
            self._lpos, self._lcount = 0, 1
        self._lcount += self.text.count("\n", self._lpos, self.pos)
        self._lpos = self.pos
        return self._lcount

    def _skip_comment(self) -> None:
        t = self.text
        while self.pos < len(t) and t[self.pos] not in "\n\r":
            self.pos += 1

    def next(self, no_refs: bool = False) -> str | None:
        t, n = self.text, len(self.text)
        while True:
            while self.pos < n and t[self.pos] in _WHITE:
                self.pos += 1
            if self.pos >= n:
                self.token = ""
                return None
            tok = ""
            plain = not self.refs or no_refs
            if plain:
                c = t[self.pos]
                if c in "{}":
                    self.pos += 1
                    self.token = c
                    return c
                if c in "[(":
                    close = "]" if c == "[" else ")"
                    end = t.find(close, self.pos)
                    if end < 0:
                        if c == "(":
                            self.token = ""
                            self.pos = n
                            return None
                        end = n
                    tok = t[self.pos:end]
                    self.pos = end
                    if self.pos >= n:
                        self.token = ""
                        return None
            if self.pos < n and t[self.pos] in _COMMENT and not tok:
                self._skip_comment()
                continue
            start = self.pos
            if plain:
                while self.pos < n and t[self.pos] not in _WHITE and t[self.pos] not in "{[(}" \
                        and t[self.pos] not in _COMMENT:
                    self.pos += 1
            else:
                while self.pos < n and t[self.pos] not in _WHITE and t[self.pos] not in _COMMENT:
                    self.pos += 1
            tok += t[start:self.pos]
            self.token = tok
            return tok

    # -- helpers mirroring CIccFuncTokenizer -------------------------------------------

    def name(self) -> str:
        """The operation part of a reference-mode token (before ``{``, ``[`` or ``(``)."""
        out = []
        for c in self.token:
            if c in "{[(":
                break
            out.append(c)
        return "".join(out)

    def reference(self) -> str:
        """The text between ``{`` and ``}`` of a reference-mode token ('' if none)."""
        i = self.token.find("{")
        if not self.refs or i < 0:
            return ""
        j = self.token.find("}", i + 1)
        return self.token[i + 1:] if j < 0 else self.token[i + 1:j]

    def index(self, init1: int = 0, init2: int = 0) -> tuple[int, int] | None:
        """``GetIndex``: read an optional ``(a[,b])`` / ``[a[,b]]`` argument.

        Returns ``(a - init1, b - init2)`` modulo 2**16 as the reference stores them in
        16-bit fields; ``(0, 0)`` when no argument follows. ``None`` at end of text.
        """
        save = self.pos
        tok = self.next(no_refs=True)
        if tok is None:
            return None
        a, b = init1, init2
        if tok[:1] in "[(":
            body = tok[1:]
            if body.endswith(")") or body.endswith("]"):
                body = body[:-1]
            parts = body.split(",")
            a = _scan_uint(parts[0], init1)
            if len(parts) > 1:
                b = _scan_uint(parts[1], init2)
        else:
            self.pos = save
        return ((a - init1) & 0xFFFF, (b - init2) & 0xFFFF)


def _scan_uint(text: str, default: int) -> int:
    """``sscanf("%u")``: leading white space, optional sign, digits; else ``default``."""
    s = text.strip()
    neg = False
    if s[:1] in "+-":
        neg = s[0] == "-"
        s = s[1:]
    digits = ""
    for c in s:
        if c.isdigit():
            digits += c
        else:
            break
    if not digits:
        return default
    v = int(digits) & 0xFFFFFFFF
    if neg:
        v = (-v) & 0xFFFFFFFF
    return v
