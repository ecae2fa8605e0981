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

import re

from appear_cli.errors import AppearError

_WHITE = " \n\r\t"
_COMMENT = "%;/"
_SPACE = re.compile(r"[ \n\r\t]*")
_TO_EOL = re.compile(r"[^\n\r]*")
_PLAIN = re.compile(r"[^ \n\r\t{\[(}%;/]*")      # a token in plain mode
_REF = re.compile(r"[^ \n\r\t%;/]*")              # a token in reference mode

#: Longest calculator function text read (characters), before and after flattening. The
#: largest function of the ICC's test profiles is 210 KB (calcExercizeOps, 40,670
#: operations); a 6 MB text is refused at once instead of being parsed for a minute.
MAX_FUNCTION_CHARS = 2 * 1024 * 1024
#: Longest token (an operation, a reference, a number literal): real ones are < 100;
#: with MAX_TOKENS it bounds a flattened function to 64 MB before it is refused.
MAX_TOKEN_CHARS = 256
#: Most tokens of one function, macros expanded (a macro called 10 times by a macro
#: called 10 times... is refused while it is being expanded).
MAX_TOKENS = 1 << 18


class Tokenizer:
    """Walk a function text token by token (``next()`` returns the token or ``None``).

    The text length and every token's length are checked against
    :data:`MAX_FUNCTION_CHARS` / :data:`MAX_TOKEN_CHARS` (AppearError naming ``where``).

    Parameters
    ----------
    text : str
        The function text.
    refs : bool
        Reference mode: ``call{}`` / ``{name}`` references are single tokens (flattening).
    where : str or None
        The profile's location, for errors.
    """

    def __init__(self, text: str, refs: bool = False, where: str | None = None):
        if len(text) > MAX_FUNCTION_CHARS:
            raise AppearError(f"calculator function of {len(text):,} characters: more than the "
                              f"{MAX_FUNCTION_CHARS:,} read", where=where)
        self.where = where
        self.text = text
        self.ops = 0              # operations read (counted by the parser)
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
        self.pos = _TO_EOL.match(self.text, self.pos).end()

    def next(self, no_refs: bool = False) -> str | None:
        """The next token (``GetNext``), comments skipped; None at the end of the text.

        Parameters
        ----------
        no_refs : bool
            Read as in plain mode even in reference mode.

        Returns
        -------
        str or None
            The token (also kept in ``token``).
        """
        t, n = self.text, len(self.text)
        while True:
            self.pos = _SPACE.match(t, self.pos).end()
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
                    end = t.find(close, self.pos, self.pos + MAX_TOKEN_CHARS + 1)
                    if end < 0 and t.find(close, self.pos) >= 0:
                        raise AppearError(f"an argument list longer than {MAX_TOKEN_CHARS} "
                                          f"characters near line {self.line()}", where=self.where)
                    if end < 0 and n - self.pos > MAX_TOKEN_CHARS:
                        raise AppearError(f"an argument list without its closing {close!r} "
                                          f"near line {self.line()}", where=self.where)
                    if end < 0:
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
            self.pos = (_PLAIN if plain else _REF).match(t, self.pos).end()
            tok += t[start:self.pos]
            if len(tok) > MAX_TOKEN_CHARS:
                raise AppearError(f"a token of {len(tok):,} characters near line {self.line()} "
                                  f"(at most {MAX_TOKEN_CHARS} are read): {tok[:40]!r}...",
                                  where=self.where)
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

        Parameters
        ----------
        init1, init2 : int
            The defaults of ``a`` and ``b`` (the operation's argument form).

        Returns
        -------
        tuple or None
            ``(a - init1, b - init2)`` modulo 2**16 as the reference stores them in
            16-bit fields; ``(0, 0)`` when no argument follows; None at the end of text.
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
    if s and s[0] in "+-":          # ("" in "+-" is True: an empty part, "(0,)")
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
