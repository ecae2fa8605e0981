"""``CalculatorElement``: a calculator program with its sub-elements (seed, Appendix A.3).

Reading follows ``CIccMpeXmlCalculator::ParseXml``: ``InputNames`` / ``OutputNames``,
then ``<Imports>`` (``IccCalcImport`` files, each imported once, resolved relative to the
importing file and never outside the profile's folder), ``<Variables>`` (``<Declare
Name= Position= Size=>members</Declare>``), ``<Macros>`` (``<Macro Name= Local=>``),
``<SubElements>`` (any element, nested calculators included), then ``<MainFunction>`` is
flattened (:mod:`appear_cli.iccmax.calc.flatten`), parsed, validated and compiled once.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.calc.flatten import Declared, Scope, channel_map, flatten, member_list, valid_name
from appear_cli.iccmax.calc.parser import parse_function
from appear_cli.iccmax.calc.runtime import compile_program
from appear_cli.iccmax.mpe.base import DEFAULT_LIMITS, Element, Limits, channels
from appear_cli.iccmax.xmlsafe import parse_xml_file, resolve_inside, where_of

F32 = np.float32


class CalculatorElement(Element):
    """A calculator element: a compiled program over its sub-elements (seed, Appendix A.3).

    Parameters
    ----------
    program : Program
        The compiled main function (:func:`~appear_cli.iccmax.calc.runtime.compile_program`),
        which gives the channel counts.
    subs : list of Element
        The sub-elements the program calls, in the order it numbers them.
    function : str
        The flattened function text (imports, variables and macros resolved).
    name : str or None, optional
        The element's name.
    where : str, optional
        Named in errors.
    """

    kind = "CalculatorElement"

    def __init__(self, program, subs, function: str, name=None, where=""):
        super().__init__(program.n_in, program.n_out, name, where)
        self.program = program
        self.subs = subs
        self.function = function      # the flattened function text

    def set_interpolation(self, mode: str) -> None:
        for e in self.subs:
            e.set_interpolation(mode)

    @property
    def ops(self):
        """The program's operations (for tracing and the tests)."""
        return self.program.ops

    def apply_cf(self, X, env=None, tracer=None):
        return self.program.run(X, env, tracer)

    def _apply_block(self, X, env, out) -> None:
        self.program.run(X, env, None, out=out.T)     # outputs land in place


def read_declarations(node, scope: Scope, imported: bool, base_dir, limits, parse_element) -> None:
    """Read the ``Variables``, ``Macros`` and ``SubElements`` of a calculator or import file.

    They go into ``scope``, checked as ``CIccMpeXmlCalculator::ParseXml`` checks them.

    Parameters
    ----------
    node : lxml element
        The ``CalculatorElement`` or ``IccCalcImport``.
    scope : Scope
        What has been declared so far; extended in place.
    imported : bool
        True for an import file (no ``Position``; sub-elements must be named).
    base_dir : path
        The folder sub-elements' imports resolve in.
    limits : Limits
        The caps of the parse.
    parse_element : callable
        The element parser for the sub-elements.

    Raises
    ------
    AppearError
        A bad declaration, a redefinition, an unnamed imported sub-element.
    """
    vars_node = node.find("Variables")
    if vars_node is not None:
        for d in vars_node:
            if not isinstance(d.tag, str):
                continue
            w = where_of(d)
            if d.tag != "Declare":
                raise AppearError(f"invalid variable declaration <{d.tag}>", where=w)
            name = d.get("Name")
            if name is None:
                raise AppearError("Declare without a Name", where=w)
            if not valid_name(name):
                raise AppearError(f"invalid variable name {name!r}", where=w)
            if name in scope.declared:
                raise AppearError(f"variable {name!r} was declared before", where=w)
            pos = -1
            if d.get("Position") is not None:
                try:
                    pos = int(d.get("Position"))
                except ValueError:
                    raise AppearError("Position must be an integer", where=w) from None
                if pos and imported:
                    raise AppearError("Position cannot be given for imported variables", where=w)
            try:
                size = max(1, int(d.get("Size", "1")))
            except ValueError:
                raise AppearError("Size must be an integer", where=w) from None
            members, total = member_list(d.text or "", scope, f"variable {name!r}")
            scope.declared[name] = Declared(name, pos, max(size, total), members)
    macros = node.find("Macros")
    if macros is not None:
        for m in macros:
            if not isinstance(m.tag, str):
                continue
            w = where_of(m)
            if m.tag != "Macro":
                raise AppearError(f"invalid macro declaration <{m.tag}>", where=w)
            name = m.get("Name")
            if name is None:
                raise AppearError("Macro without a Name", where=w)
            if not valid_name(name):
                raise AppearError(f"invalid macro name {name!r}", where=w)
            text = m.text or ""
            if not text.strip():
                raise AppearError(f"macro {name!r} has no content", where=w)
            if name in scope.macros:
                if scope.macros[name] == text:
                    continue
                raise AppearError(f"macro {name!r} was defined differently before", where=w)
            scope.macros[name] = text
            if m.get("Local") is not None:
                members, total = member_list(m.get("Local"), scope, f"locals of macro {name!r}")
                scope.locals[name] = Declared(name, 0, total, members)
    subs = node.find("SubElements")
    if subs is not None:
        for s in subs:
            if not isinstance(s.tag, str):
                continue
            w = where_of(s)
            name = s.get("Name")
            if name is not None and not valid_name(name):
                raise AppearError(f"invalid sub-element name {name!r}", where=w)
            if not name and imported:
                raise AppearError("imported sub-elements must be named", where=w)
            if name and name in scope.named:
                raise AppearError(f"duplicate sub-element {name!r}", where=w)
            elem = parse_element(s, base_dir, limits)
            if name:
                scope.named[name] = elem
            else:
                scope.unnamed.append(elem)


def read_imports(node, scope: Scope, base_dir: Path, root_dir: Path, seen: set, limits,
                 parse_element) -> None:
    """Read a calculator's ``Imports``, each file once, only inside the profile's folder.

    Parameters
    ----------
    node : lxml element
        The element with the ``Imports``.
    scope : Scope
        Extended in place with the imported declarations.
    base_dir : path
        Where the file names resolve.
    root_dir : path
        The profile's folder; imports outside it are refused.
    seen : set of Path
        Files imported already (each is read once; cycles end).
    limits : Limits
        The caps of the parse.
    parse_element : callable
        The element parser for imported sub-elements.

    Raises
    ------
    AppearError
        A bad import specifier, a file outside ``root_dir`` or not an ``IccCalcImport``.
    """
    imports = node.find("Imports")
    if imports is not None:
        for imp in imports:
            if not isinstance(imp.tag, str):
                continue
            w = where_of(imp)
            if imp.tag != "Import":
                raise AppearError(f"invalid import specifier <{imp.tag}>", where=w)
            fname = imp.get("Filename")
            if not fname:
                raise AppearError("Import without a Filename", where=w)
            path = resolve_inside(base_dir, fname, w)
            try:
                path.relative_to(root_dir)
            except ValueError:
                raise AppearError(f"import {fname!r} lies outside the profile's folder", where=w) from None
            if path in seen:
                continue
            seen.add(path)
            root = parse_xml_file(path)
            if root.tag != "IccCalcImport":
                raise AppearError(f"invalid calculator import file (root <{root.tag}>, "
                                  f"IccCalcImport expected)", where=str(path))
            read_imports(root, scope, path.parent, root_dir, seen, limits, parse_element)
            read_declarations(root, scope, True, path.parent, limits, parse_element)


def parse_calculator(node, base_dir, limits: Limits = DEFAULT_LIMITS) -> CalculatorElement:
    """Parse a ``CalculatorElement`` as ``CIccMpeXmlCalculator::ParseXml`` (module docstring).

    Parameters
    ----------
    node, base_dir, limits
        As :func:`~appear_cli.iccmax.mpe.parse_element`; imports resolve inside
        ``base_dir`` only, and calculators nest at most ``limits.max_nesting`` deep.

    Returns
    -------
    CalculatorElement
        Flattened, parsed, validated and compiled once.

    Raises
    ------
    AppearError
        Bad channel names, declarations, macros, sub-elements or imports, nesting too deep,
        no ``MainFunction``, or a function that does not parse or validate.
    """
    from appear_cli.iccmax.mpe import parse_element   # the registry (avoids an import cycle)

    w = where_of(node)
    n_in, n_out = channels(node, w, limits)
    nesting = sum(1 for a in node.iterancestors() if a.tag == "CalculatorElement")
    if nesting > limits.max_nesting:
        raise AppearError(f"calculators nested more than {limits.max_nesting} deep", where=w)
    label = f"{w} (CalculatorElement{' ' + repr(node.get('Name')) if node.get('Name') else ''})"
    scope = Scope(where=label, n_in=n_in, n_out=n_out)
    scope.inputs = channel_map(node.get("InputNames"), n_in, scope, "InputNames")
    scope.outputs = channel_map(node.get("OutputNames"), n_out, scope, "OutputNames")
    base = Path(base_dir).resolve()
    read_imports(node, scope, base, base, set(), limits, parse_element)
    read_declarations(node, scope, False, base, limits, parse_element)
    main = node.find("MainFunction")
    if main is None or not (main.text or "").strip():
        raise AppearError("CalculatorElement without a MainFunction", where=label)
    scope.used = list(scope.unnamed)
    flat = flatten(scope, main.text)
    ops = parse_function(flat, label)
    for op in ops:                       # lines of the original text are not those of `flat`
        op.line = None
    program = compile_program(ops, n_in, n_out, scope.used, label)
    return CalculatorElement(program, scope.used, flat, node.get("Name"), w)


def calculator_from_text(function: str, n_in: int, n_out: int, base_dir=".",
                         limits: Limits = DEFAULT_LIMITS, name: str | None = None,
                         sub_elements_xml: str = "") -> CalculatorElement:
    """A calculator element from function text (``"{ in(0,3) ... out(0,3) }"``).

    For notebooks and tests; profiles are read with
    :func:`appear_cli.iccmax.mpe.parse_element`.

    Parameters
    ----------
    function : str
        The main function's text.
    n_in, n_out : int
        The element's channels.
    base_dir : str or os.PathLike, optional
        The folder sub-elements' files resolve in.
    limits : Limits, optional
        The size caps.
    name : str or None, optional
        The element's name (also named in errors).
    sub_elements_xml : str, optional
        XML of sub-elements (the content of ``<SubElements>``), '' for none.

    Returns
    -------
    CalculatorElement
        As :func:`parse_calculator` reads it.

    Raises
    ------
    AppearError
        As :func:`parse_calculator`.
    """
    from xml.sax.saxutils import escape

    from appear_cli.iccmax.xmlsafe import parse_xml_string

    subs = f"<SubElements>{sub_elements_xml}</SubElements>" if sub_elements_xml else ""
    label = f' Name="{escape(name)}"' if name else ""
    xml = (f'<CalculatorElement InputChannels="{int(n_in)}" OutputChannels="{int(n_out)}"{label}>'
           f"{subs}<MainFunction>{escape(function)}</MainFunction></CalculatorElement>")
    return parse_calculator(parse_xml_string(xml, where=name or "<function>"), base_dir, limits)
