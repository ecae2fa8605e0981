"""Resolve the reference XML's named constructs into a flat indexed function text.

This is ``CIccMpeXmlCalculator::Flatten`` / ``UpdateLocals``:

- ``call{name}`` (or ``#name``) inserts a macro's text (recursion is an error);
- ``in{name}`` / ``out{name}`` use the element's ``InputNames`` / ``OutputNames``
  (``in{Lab[1],2}``: two channels from the second of ``Lab``);
- ``tget{v}`` / ``tput{v}`` / ``tsav{v}`` address declared variables (``<Declare>``,
  with members ``v.member`` and ranges ``v[1,2]``); variables without a ``Position`` are
  placed in order of first use after the positioned ones;
- ``tget{@x}`` in a macro with ``Local="x y[2]"`` uses macro-local memory placed after all
  variables (nested calls stack their locals);
- ``curv{name}``, ``mtx{name}``, ``clut{name}``, ``tint{name}``, ``tJab{name}``,
  ``fJab{name}``, ``calc{name}``, ``elem{name}`` name sub-elements: named sub-elements get
  indices in order of first use, after the unnamed ones (which keep declaration order).

The result is a function text in the plain syntax, parsed by :mod:`.parser`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from appear_cli.errors import AppearError
from appear_cli.iccmax.calc.tokenizer import MAX_TOKENS, Tokenizer

MAX_TEMP_END = 65536
_SUB_OPS = ("elem{", "curv{", "clut{", "mtx{", "fJab{", "tJab{", "calc{", "tint{")


@dataclass
class Declared:
    """A declared variable (``Declare``) or a macro's locals.

    Parameters
    ----------
    name : str
        Its name.
    pos : int
        Its first temporary slot; -1 until placed.
    size : int
        Its slots.
    members : list
        ``(name, offset, size)`` of its members.
    """

    name: str
    pos: int                     # -1 until placed
    size: int
    members: list = field(default_factory=list)   # (name, offset, size)


@dataclass
class Scope:
    """Everything a calculator element declares (its own and imported).

    Parameters
    ----------
    where : str
        The profile's location, for errors.
    n_in, n_out : int
        The element's channels.
    inputs, outputs : dict
        Named channels: name -> ``(first, size)``.
    declared : dict
        Name -> :class:`Declared`.
    macros : dict
        Name -> macro text.
    locals : dict
        Macro name -> its locals (:class:`Declared`, placed at 0).
    unnamed : list
        Sub-elements in declaration order.
    named : dict
        Name -> sub-element.
    used : list
        The final sub-element list (by index).
    index_of : dict
        Sub-element name -> index.
    variables : dict
        Variable name (with members) -> ``(pos, size)``.
    next_var : int
        The next free temporary slot.
    """

    where: str
    n_in: int
    n_out: int
    inputs: dict = field(default_factory=dict)      # name -> (first, size)
    outputs: dict = field(default_factory=dict)
    declared: dict = field(default_factory=dict)    # name -> Declared
    macros: dict = field(default_factory=dict)      # name -> text
    locals: dict = field(default_factory=dict)      # macro name -> Declared (pos 0)
    unnamed: list = field(default_factory=list)     # elements in declaration order
    named: dict = field(default_factory=dict)       # name -> element
    used: list = field(default_factory=list)        # final sub-element list (by index)
    index_of: dict = field(default_factory=dict)    # name -> index
    variables: dict = field(default_factory=dict)   # name (with members) -> (pos, size)
    next_var: int = 0

    def err(self, msg: str) -> AppearError:
        """An :class:`~appear_cli.errors.AppearError` of ``msg`` at this element's profile.

        Parameters
        ----------
        msg : str
            The message.

        Returns
        -------
        AppearError
            For the caller to raise.
        """
        return AppearError(msg, where=self.where)


def valid_name(name: str) -> bool:
    """Whether ``name`` is an ASCII identifier (a letter or ``_``, then letters, digits, ``_``).

    Parameters
    ----------
    name : str
        A variable, member or channel name.

    Returns
    -------
    bool
        True when valid.
    """
    if not name or not (name[0].isascii() and (name[0].isalpha() or name[0] == "_")):
        return False
    return all(c.isascii() and (c.isalnum() or c == "_") for c in name)


def member_list(text: str, scope: Scope, what: str) -> tuple[list, int]:
    """Parse ``"r g b"`` / ``"red[3] green[3]"`` into (members, total size).

    Parameters
    ----------
    text : str
        The member list.
    scope : Scope
        The element's scope, for errors.
    what : str
        What is declared, for errors.

    Returns
    -------
    tuple
        ``([(name, offset, size), ...], total size)``.
    """
    scan = Tokenizer(text, refs=False)
    members = []
    offset = 0
    while scan.next() is not None:
        name = scan.token
        if not valid_name(name):
            raise scope.err(f"invalid member name {name!r} in {what}")
        idx = scan.index(1, 0)
        size = ((idx[0] if idx else 0) + 1) & 0xFFFF
        size = max(size, 1)
        members.append((name, offset, size))
        offset += size
    return members, offset


def channel_map(text: str | None, n: int, scope: Scope, what: str) -> dict:
    """``ParseChanMap``: names of channels, ``"C M Y K Lab[3]"``.

    Parameters
    ----------
    text : str or None
        The names; None or '' gives no names.
    n : int
        The channels there are.
    scope : Scope
        The element's scope, for errors.
    what : str
        Which channels (inputs / outputs), for errors.

    Returns
    -------
    dict
        Name -> ``(first, size)``.
    """
    out = {}
    if not text:
        return out
    i = 0
    for tok in text.split():
        name, size = tok, 1
        for br in "[(":
            if br in tok:
                name = tok[:tok.index(br)]
                try:
                    size = int(tok[tok.index(br) + 1:].rstrip(")]"))
                except ValueError:
                    raise scope.err(f"bad channel size in {what} {text!r}") from None
        if not valid_name(name) or size < 0 or i + size > n:
            raise scope.err(f"invalid channel name {tok!r} in {what}")
        out[name] = (i, size)
        i += size
    return out


def _index_suffix(ref: str, root: str) -> tuple[int, int] | None:
    """``v[1,2]`` -> (offset 1, size 2); ``v[1]`` -> (1, 1); None without a suffix."""
    if ref == root:
        return None
    scan = Tokenizer(ref, refs=False)
    scan.next()
    idx = scan.index(0, 1)
    if idx is None:
        return (0, 1)
    return idx[0], (idx[1] + 1) & 0xFFFF


def flatten(scope: Scope, text: str) -> str:
    """Flatten the main function; places variables, locals and sub-element indices.

    Parameters
    ----------
    scope : Scope
        The element's declarations (updated: slots and indices placed).
    text : str
        The main function's text.

    Returns
    -------
    str
        A plain indexed function text (``CIccMpeXmlCalculator::Flatten``).
    """
    for d in scope.declared.values():
        if d.pos >= 0:
            scope.next_var = max(scope.next_var, d.pos + d.size)
    parts: list[str] = []
    _flatten(scope, parts, "", text, 0, ())
    flat = " ".join(parts)
    if scope.locals:
        flat = _update_locals(scope, flat, scope.next_var)
    return flat


def _flatten(scope: Scope, out: list, macro: str, text: str, local_off: int, stack: tuple) -> None:
    scan = Tokenizer(text, refs=True, where=scope.where)
    while scan.next() is not None:
        tok = scan.token
        if len(out) >= MAX_TOKENS:     # macros expanded while counting (a macro bomb stops here)
            raise scope.err(f"calculator function of more than {MAX_TOKENS:,} tokens once its "
                            f"macros are expanded")
        if tok.startswith("call{") or tok.startswith("#"):
            ref = tok[1:] if tok.startswith("#") else scan.reference()
            name = ""
            for c in ref:
                if c in "[(":
                    break
                name += c
            if name not in scope.macros:
                raise scope.err(f"call to undefined macro {name!r}")
            if name in stack:
                raise scope.err(f"macro recursion in call to {name!r}")
            size = scope.locals[macro].size if macro in scope.locals else 0
            _flatten(scope, out, name, scope.macros[name], local_off + size, stack + (name,))
        elif tok.startswith("in{") or tok.startswith("out{"):
            op = scan.name()
            ref = scan.reference()
            root = ""
            for c in ref:
                if c in ",([":
                    break
                root += c
            table = scope.inputs if op == "in" else scope.outputs
            if root not in table:
                raise scope.err(f"invalid '{op}' channel reference {root!r}")
            first, size = table[root]
            if root != ref:
                sel = ref[len(root):]
                offset, count = 0, 1
                if sel[:1] in "[(":
                    end = 1
                    while end < len(sel) and sel[end] not in ")]":
                        end += 1
                    try:
                        offset = int(sel[1:end] or "0")
                    except ValueError:
                        raise scope.err(f"bad channel selection {ref!r}") from None
                    sel = sel[end + 1:]
                if sel[:1] == ",":
                    try:
                        count = int(sel[1:])
                    except ValueError:
                        raise scope.err(f"bad channel count in {ref!r}") from None
                limit = scope.n_in if op == "in" else scope.n_out
                if count < 0 or offset < 0 or first + offset + count > limit:
                    raise scope.err(f"'{op}' channel reference {ref!r} out of range")
                out.append(f"{op}({first + offset},{count})")
            elif size > 1:
                out.append(f"{op}({first},{size})")
            else:
                out.append(f"{op}({first})")
        elif tok[:5] in ("tget{", "tput{", "tsav{"):
            out.append(_temp_ref(scope, scan.name(), scan.reference(), macro, local_off))
        elif any(tok.startswith(p) for p in _SUB_OPS):
            op = scan.name()
            ref = scan.reference()
            if ref not in scope.index_of:
                if ref not in scope.named:
                    raise scope.err(f"unknown sub-element reference {tok!r}")
                scope.index_of[ref] = len(scope.used)
                scope.used.append(scope.named[ref])
            out.append(f"{op}({scope.index_of[ref]})")
        else:
            out.append(tok)


def _temp_ref(scope: Scope, op: str, ref: str, macro: str, local_off: int) -> str:
    root = ""
    for c in ref:
        if c in "[(":
            break
        root += c
    if macro and root.startswith("@"):
        lname = root[1:]
        loc = scope.locals.get(macro)
        member = None
        if loc is not None:
            member = next((m for m in loc.members if m[0] == lname), None)
        if member is None:
            raise scope.err(f"reference to undeclared local variable {lname!r} in macro {macro!r}")
        sel = _index_suffix(ref, root)
        off, size = sel if sel else (0, member[2])
        if off + size > member[2]:
            raise scope.err(f"out of bounds indexing of local {root!r} in macro {macro!r}")
        first = local_off + member[1] + off
        if first + size > MAX_TEMP_END:
            raise scope.err("temporary variable addressing out of bounds")
        idx = f"[{first}]" if size == 1 else f"[{first},{size}]"
        return "l" + op[1:] + idx
    var = scope.variables.get(root)
    if var is None:
        base = root.split(".")[0]
        decl = scope.declared.get(base)
        if decl is None:
            raise scope.err(f"reference to undeclared variable {ref!r}")
        if decl.pos < 0:
            decl.pos = scope.next_var
            scope.next_var += decl.size
            if scope.next_var > MAX_TEMP_END:
                raise scope.err("temporary variable addressing out of bounds")
        scope.variables[base] = (decl.pos, decl.size)
        for mname, moff, msize in decl.members:
            scope.variables[f"{base}.{mname}"] = (decl.pos + moff, msize)
        var = scope.variables.get(root)
        if var is None:
            raise scope.err(f"reference to undeclared variable {ref!r}")
    pos, vsize = var
    sel = _index_suffix(ref, root)
    off, size = sel if sel else (0, vsize)
    if off + size > vsize:
        raise scope.err(f"out of bounds indexing of {root!r}")
    if pos + off + size > MAX_TEMP_END:
        raise scope.err("temporary variable addressing out of bounds")
    return f"{op}[{pos + off}]" if size == 1 else f"{op}[{pos + off},{size}]"


def _update_locals(scope: Scope, flat: str, offset: int) -> str:
    scan = Tokenizer(flat, refs=True)
    out = []
    while scan.next() is not None:
        tok = scan.token
        if tok[:5] in ("lget[", "lput[", "lsav["):
            sub = Tokenizer(tok[4:], refs=False)
            idx = sub.index(0, 1)
            first = (idx[0] if idx else 0) + offset
            size = ((idx[1] if idx else 0) + 1)
            if first + size > 65535:
                raise scope.err("local variable out of bounds - too many variables")
            out.append(("t" + tok[1:4]) + (f"[{first}]" if size == 1 else f"[{first},{size}]"))
        else:
            out.append(tok)
    return " ".join(out)
