"""Docstrings in one style (issue #17, item 7): numpydoc sections, as colour-science writes them.

Two rules, one for the library and one for the command line.

**The library** (the modules in ``MODULES``). Every public function, class and method has a
one-line summary and, when it takes parameters, a ``Parameters`` section naming exactly those
parameters in the order of its signature, so that the documentation cannot drift from the
code. The section is read with a small parser of numpydoc's layout (a ``Parameters`` header
underlined with dashes, one entry a line at the left margin, ``name : type`` or ``name``,
``x, y : type`` for two alike), which is tested on docstrings made to fail as well.
A class documents its constructor's parameters when it defines the constructor itself (an
``__init__``, a dataclass or a named tuple); a subclass that inherits it (or passes only
``*args, **kwargs`` on to it) may leave them out.

A module that defines no public function or class (a data table, a package that re-exports,
an alias of a moved module, the codecs that only register themselves, a command module) is
checked on what it holds instead: its module docstring has a one-line summary, each public
constant has a ``#:`` comment (the form Sphinx's autodoc reads) and its private module-level
functions follow the rule above. The modules of :mod:`appear_cli.commands` are checked so
too, whatever else they define: there every module-level function that is not a click
command, private helpers included, is numpydoc-checked. An alias (a module that puts
another in its place in ``sys.modules``) is checked on its own file's docstring, and the
module it stands for must be listed itself.

**The commands** (the click group of :mod:`appear_cli.cli`, every command and subcommand).
A command's docstring is its ``--help`` text, where numpydoc sections would print raw, so
commands are checked on what the user reads instead: each command has help text with no
numpydoc section in it, each option has a ``help=`` string, and, since click arguments
carry no help, the command's help text names each argument by its metavar (or its name in
capitals), word for word.
"""

from __future__ import annotations

import ast
import importlib
import importlib.machinery
import inspect
import re
import sys
from pathlib import Path

import click
import pytest

#: The modules whose docstrings follow numpydoc.
MODULES = (
    "appear_cli.brdf.estimate",
    "appear_cli.brdf.fit",
    "appear_cli.brdf.geometry",
    "appear_cli.brdf.interpolate",
    "appear_cli.brdf.jobs",
    "appear_cli.brdf.models",
    "appear_cli.brdf.plots",
    "appear_cli.brdf.slope",
    "appear_cli.brdf.synthetic",
    "appear_cli.iccmax.emit",
    "appear_cli.iccmax.emit.brdf",
    "appear_cli.iccmax.emit.clut",
    "appear_cli.iccmax.emit.common",
    "appear_cli.iccmax.emit.interp",
    "appear_cli.iccmax.emit.jobs",
    "appear_cli.iccmax.emit.plots",
    "appear_cli.iccmax.emit.spectral",
    "appear_cli.iccmax.emit.spectral_pcs",
    "appear_cli.iccmax.cmm.apply",
    "appear_cli.iccmax.cmm.batch",
    "appear_cli.iccmax.cmm.chain",
    "appear_cli.iccmax.cmm.connect",
    "appear_cli.iccmax.cmm.embed",
    "appear_cli.iccmax.cmm.formats",
    "appear_cli.iccmax.cmm.lcms",
    "appear_cli.iccmax.cmm.named",
    "appear_cli.iccmax.cmm.pcs",
    "appear_cli.iccmax.cmm.pipeline",
    "appear_cli.iccmax.cmm.profile",
    "appear_cli.iccmax.cmm.spaces",
    "appear_cli.iccmax.cmm.stream",
    "appear_cli.iccmax.cmm.tags",
    "appear_cli.iccmax.cmm.trace",
    "appear_cli.iccmax.cmm.xform",
    "appear_cli.iccmax.cmm.data_stream",
    "appear_cli.iccmax.cmm.output",
    "appear_cli.iccmax.cmm.zarr_output",
    "appear_cli.iccmax.cmm.distributed",
    "appear_cli.iccmax.cmm.icc1",
    "appear_cli.demo.run",
    "appear_cli.demo.report",
    "appear_cli.iccmax.calc.flatten",
    "appear_cli.iccmax.calc.kernels",
    "appear_cli.iccmax.calc.ops",
    "appear_cli.iccmax.calc.parser",
    "appear_cli.iccmax.calc.runtime",
    "appear_cli.iccmax.calc.tokenizer",
    "appear_cli.iccmax.calc.trace",
    "appear_cli.iccmax.calc.validate",
    "appear_cli.iccmax.mpe",
    "appear_cli.iccmax.mpe.base",
    "appear_cli.iccmax.mpe.calculator",
    "appear_cli.iccmax.mpe.cam",
    "appear_cli.iccmax.mpe.chain",
    "appear_cli.iccmax.mpe.clut",
    "appear_cli.iccmax.mpe.curves",
    "appear_cli.iccmax.mpe.matrix",
    "appear_cli.iccmax.mpe.spectral",
    "appear_cli.iccmax.mpe.tint",
    "appear_cli.iccmax.mpe.tonemap",
    "appear_cli.iccmax.float32",
    "appear_cli.errors",
    "appear_cli.io.tiff",
    "appear_cli.io.appearance",
    "appear_cli.io.cgats",
    "appear_cli.io.colourdata",
    "appear_cli.io.colordata",
    "appear_cli.io.gonio",
    "appear_cli.io.spectra",
    "appear_cli.fileio",
    "appear_cli.defaults",
    "appear_cli.progress",
    "appear_cli.parallel",
    "appear_cli.colorimetry",
    "appear_cli.spectral.base",
    "appear_cli.spectral.burns",
    "appear_cli.spectral.deviate",
    "appear_cli.spectral.estimators",
    "appear_cli.spectral.jobs",
    "appear_cli.spectral.evaluation",
    "appear_cli.spectral.metrics",
    "appear_cli.spectral.plots",
    "appear_cli.spectral.waypoint",
    "appear_cli.spectral.weighted",
    "appear_cli.sat.base",
    "appear_cli.sat.breneman",
    "appear_cli.sat.burns",
    "appear_cli.sat.cats",
    "appear_cli.sat.compare",
    "appear_cli.sat.estimation",
    "appear_cli.sat.registry",
    "appear_cli.sat.report",
    "appear_cli.sat.viewing",
    "appear_cli.sat.waypoint",
    "appear_cli.target.demo",
    "appear_cli.target.layout",
    "appear_cli.target.printmodel",
    "appear_cli.target.write",
    "appear_cli.softproof.aib",
    "appear_cli.softproof.aib_table",
    "appear_cli.softproof.build",
    "appear_cli.softproof.distributed",
    "appear_cli.softproof.model",
    "appear_cli.softproof.normals",
    "appear_cli.softproof.options",
    "appear_cli.softproof.pipeline",
    "appear_cli.softproof.png",
    "appear_cli.softproof.profile_renderer",
    "appear_cli.softproof.render",
    "appear_cli.softproof.sheet",
    "appear_cli.softproof.sources",
    "appear_cli.softproof.viewer",
    "appear_cli.rowkeys",
    "appear_cli.iccmax.xmlsafe",
    "appear_cli.iccmax.templates",
    "appear_cli.iccmax.validate",
    "appear_cli.iccmax.validate.checks",
    "appear_cli.iccmax.validate.findings",
    "appear_cli.iccmax.validate.header",
    "appear_cli.iccmax.validate.rules",
    "appear_cli.iccmax.validate.structure",
    "appear_cli.iccmax.binary.header",
    "appear_cli.iccmax.binary.stream",
    "appear_cli.iccmax.binary.numbers",
    "appear_cli.iccmax.binary.positions",
    "appear_cli.iccmax.binary.registry",
    "appear_cli.iccmax.binary.profile",
    "appear_cli.iccmax.binary.calc",
    "appear_cli.iccmax.binary.mpe",
    "appear_cli.iccmax.binary.types_basic",
    "appear_cli.iccmax.binary.types_lut",
    "appear_cli.iccmax.binary.convert",
    "appear_cli.iccmax.binary.xmlutil",
    "appear_cli.iccmax.binary",
    "appear_cli.iccmax.float16",
    "appear_cli",
    "appear_cli.__main__",
    "appear_cli.cli",
    "appear_cli.commands",
    "appear_cli.commands._options",
    "appear_cli.commands.apply",
    "appear_cli.commands.brdf",
    "appear_cli.commands.convert",
    "appear_cli.commands.profile",
    "appear_cli.commands.sat",
    "appear_cli.commands.softproof",
    "appear_cli.commands.spectral",
    "appear_cli.commands.target",
    "appear_cli.commands.validate",
    "appear_cli.iccmax",
    "appear_cli.iccmax.calc",
    "appear_cli.iccmax.pcs",
    "appear_cli.iccmax.profile",
    "appear_cli.iccmax.binary.caps",
    "appear_cli.iccmax.binary.legacy_luts",
    "appear_cli.iccmax.binary.structnames",
    "appear_cli.iccmax.binary.tagnames",
    "appear_cli.iccmax.binary.types_composite",
    "appear_cli.iccmax.binary.types_gamut",
    "appear_cli.iccmax.binary.types_icc1",
    "appear_cli.iccmax.binary.types_spectral",
    "appear_cli.target.fogra",
)

#: Listed modules whose module docstring is all they hold: packages that only re-export,
#: the aliases of moved modules and ``python -m appear_cli``.
DOCSTRING_ONLY = ("appear_cli", "appear_cli.__main__", "appear_cli.commands", "appear_cli.iccmax",
                  "appear_cli.iccmax.calc", "appear_cli.iccmax.pcs", "appear_cli.iccmax.profile")

_RULE = re.compile(r"^-{3,}$")


def section(doc: str, title: str) -> list[str] | None:
    """The entries named in section ``title`` of a numpydoc docstring, None without one.

    Parameters
    ----------
    doc : str
        The docstring, cleaned as :func:`inspect.getdoc` returns it (common indentation removed).
    title : str
        The section header, e.g. ``"Parameters"``.

    Returns
    -------
    list of str or None
        The names in order (``*args`` and ``**kwargs`` with their stars).
    """
    lines = doc.splitlines()
    for i in range(len(lines) - 1):
        if lines[i].strip() == title and _RULE.match(lines[i + 1].strip()):
            break
    else:
        return None
    names: list[str] = []
    j = i + 2
    while j < len(lines):
        line = lines[j]
        if j + 1 < len(lines) and line.strip() and _RULE.match(lines[j + 1].strip()):
            break                           # the next section's header
        if line.strip() and not line[0].isspace():
            head = line.split(" : ", 1)[0].strip()
            names.extend(n.strip() for n in head.split(","))
        j += 1
    return names


def summary_problem(doc: str | None) -> str | None:
    """What is wrong with a docstring's summary (missing, or more than one line), else None.

    Parameters
    ----------
    doc : str or None
        The cleaned docstring.

    Returns
    -------
    str or None
        A description of the fault.
    """
    if not doc or not doc.strip():
        return "no docstring"
    lines = doc.splitlines()
    if not lines[0].strip():
        return "the summary line is empty"
    if len(lines) > 1 and lines[1].strip():
        return "the summary is more than one line (numpydoc: one line, then a blank line)"
    return None


def signature_names(func, skip_first: bool = False) -> list[str]:
    """The parameter names of ``func`` as numpydoc writes them (``*args``, ``**kwargs``).

    Parameters
    ----------
    func : callable
        A function, method or class.
    skip_first : bool, optional
        Leave out the first parameter (``self`` or ``cls`` of a method taken from a class).

    Returns
    -------
    list of str
        The names in the order of the signature; none for a class whose signature
        cannot be read (an exception class inheriting the built-in constructor).
    """
    try:
        params = list(inspect.signature(func).parameters.values())
    except ValueError:                      # e.g. ``class KeepRaw(Exception)``
        return []
    if skip_first and params:
        params = params[1:]
    stars = {inspect.Parameter.VAR_POSITIONAL: "*", inspect.Parameter.VAR_KEYWORD: "**"}
    return [stars.get(p.kind, "") + p.name for p in params]


def parameter_problem(doc: str, expected: list[str], optional: bool = False) -> str | None:
    """How a docstring's ``Parameters`` section differs from ``expected``, else None.

    Parameters
    ----------
    doc : str
        The cleaned docstring.
    expected : list of str
        The names of the signature.
    optional : bool, optional
        A missing section is accepted (an inherited constructor).

    Returns
    -------
    str or None
        A description of the difference.
    """
    documented = section(doc, "Parameters")
    if documented is None:
        if expected and not optional:
            return f"no Parameters section (signature: {', '.join(expected)})"
        return None
    if documented != expected:
        return f"Parameters names {documented}, the signature {expected}"
    return None


def _own_constructor(cls) -> bool:
    """Whether ``cls`` defines its constructor's parameters itself (not only ``*args, **kwargs``
    passed on to its base)."""
    import dataclasses
    if not ("__init__" in vars(cls) or "__new__" in vars(cls) or dataclasses.is_dataclass(cls)):
        return False
    kinds = {p.kind for p in inspect.signature(cls).parameters.values()}
    return not kinds or not kinds <= {inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD}


def public_objects(module_name: str):
    """``(qualified name, object, kind)`` of every public function, class and method of a module.

    Parameters
    ----------
    module_name : str
        A dotted module name.

    Returns
    -------
    list of tuple
        Kind is ``"function"``, ``"class"`` or ``"method"``; only what the module itself defines.
    """
    module = importlib.import_module(module_name)
    found = []
    for name, obj in sorted(vars(module).items()):
        if name.startswith("_") or getattr(obj, "__module__", None) != module_name:
            continue
        if inspect.isclass(obj):
            found.append((name, obj, "class"))
            for attr, value in sorted(vars(obj).items()):
                if attr.startswith("_"):
                    continue
                if isinstance(value, (classmethod, staticmethod)):
                    found.append((f"{name}.{attr}", value, "static" if isinstance(value, staticmethod)
                                  else "method"))
                elif inspect.isfunction(value):
                    found.append((f"{name}.{attr}", value, "method"))
        elif callable(obj) and inspect.isfunction(inspect.unwrap(obj)):
            found.append((name, inspect.unwrap(obj), "function"))     # also behind lru_cache
    return found


def is_command_module(module_name: str) -> bool:
    """Whether a module belongs to :mod:`appear_cli.commands` (its helpers are all checked).

    Parameters
    ----------
    module_name : str
        The module asked about.

    Returns
    -------
    bool
        True for the package and its modules.
    """
    return module_name == "appear_cli.commands" or module_name.startswith("appear_cli.commands.")


def holds_only(module_name: str) -> bool:
    """Whether a module is checked on what it holds: no public function or class, or a command module.

    Parameters
    ----------
    module_name : str
        The module asked about, as for :func:`is_command_module`.

    Returns
    -------
    bool
        True when its docstring, constants and private functions are checked as well.
    """
    return is_command_module(module_name) or not public_objects(module_name)


def private_functions(module_name: str):
    """``(name, function, "function")`` of the private module-level functions a module defines.

    Parameters
    ----------
    module_name : str
        The module whose own functions are read (not those it imports).

    Returns
    -------
    list of tuple
        In name order; dunder names, nested functions bound to a module name and functions
        imported from elsewhere are left out.
    """
    module = importlib.import_module(module_name)
    found = []
    for name, obj in sorted(vars(module).items()):
        if not name.startswith("_") or name.startswith("__"):
            continue
        func = inspect.unwrap(obj) if callable(obj) else obj
        if (inspect.isfunction(func) and func.__module__ == module_name
                and func.__qualname__ == name):
            found.append((name, func, "function"))
    return found


def source_file(module_name: str) -> Path:
    """The file of a module as found on its package's path (an alias's own file, not its target's).

    Parameters
    ----------
    module_name : str
        The module; for an alias, the alias's own name.

    Returns
    -------
    Path
        The ``.py`` file (``__init__.py`` for a package).
    """
    parent = module_name.rpartition(".")[0]
    path = importlib.import_module(parent).__path__ if parent else None
    return Path(importlib.machinery.PathFinder.find_spec(module_name, path).origin)


def public_constants(module_name: str) -> list[tuple[str, bool]]:
    """``(name, documented)`` of the public constants a module's file assigns at its top level.

    Parameters
    ----------
    module_name : str
        The module whose file is parsed (without importing more).

    Returns
    -------
    list of tuple
        Names in capitals not starting with ``_``, in file order; documented when the line
        above the assignment is a ``#:`` comment or a string literal follows it. A name bound
        to another name (``OLD = NEW``) re-exports what is defined elsewhere and is left out.
    """
    text = source_file(module_name).read_text(encoding="utf-8")
    lines = text.splitlines()
    body = ast.parse(text).body
    found = []
    for i, node in enumerate(body):
        if isinstance(node, ast.Assign):
            targets = node.targets
        elif isinstance(node, ast.AnnAssign):
            targets = [node.target]
        else:
            continue
        if isinstance(node.value, (ast.Name, ast.Attribute)):
            continue                            # ``OLD = NEW``: an object defined elsewhere, re-exported
        names, stack = [], list(targets)
        while stack:                            # ``A = ...``, ``A, B = ...``; not ``A[k] = ...``
            target = stack.pop(0)
            if isinstance(target, ast.Name):
                names.append(target.id)
            elif isinstance(target, (ast.Tuple, ast.List)):
                stack += target.elts
            elif isinstance(target, ast.Starred):
                stack.append(target.value)
        above = lines[node.lineno - 2].strip() if node.lineno >= 2 else ""
        after = body[i + 1] if i + 1 < len(body) else None
        documented = above.startswith("#:") or (
            isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant)
            and isinstance(after.value.value, str))
        found += [(name, documented) for name in names if not name.startswith("_") and name.isupper()]
    return found


def checked_names(module_name: str) -> list[str]:
    """What the check of a module examines besides its module docstring.

    Parameters
    ----------
    module_name : str
        A listed module, or a module of one of the :data:`PACKAGES`.

    Returns
    -------
    list of str
        The names of its public objects, and for a module checked on what it holds
        (:func:`holds_only`) its private functions and public constants too.
    """
    names = [qual for qual, _, _ in public_objects(module_name)]
    if holds_only(module_name):
        names += [name for name, _, _ in private_functions(module_name)]
        names += [name for name, _ in public_constants(module_name)]
    return names


def problems(module_name: str) -> list[str]:
    """Every docstring fault of a module, one line each.

    Parameters
    ----------
    module_name : str
        The module to check (imported by name; its own file is read for the ``#:`` comments).

    Returns
    -------
    list of str
        ``module.name: fault`` lines; empty when the module follows the style.
    """
    out = []
    whole = holds_only(module_name)
    objects = public_objects(module_name) + (private_functions(module_name) if whole else [])
    for qual, obj, kind in objects:
        func = obj.__func__ if isinstance(obj, (classmethod, staticmethod)) else obj
        doc = inspect.getdoc(func) if kind != "class" else inspect.cleandoc(obj.__doc__ or "")
        fault = summary_problem(doc)
        if fault is None:
            if kind == "class":
                if _own_constructor(obj):
                    fault = parameter_problem(doc, signature_names(obj))
                else:
                    fault = parameter_problem(doc, signature_names(obj), optional=True)
            else:
                fault = parameter_problem(doc, signature_names(func, skip_first=kind == "method"))
        if fault:
            out.append(f"{module_name}.{qual}: {fault}")
    if whole:
        doc = ast.get_docstring(ast.parse(source_file(module_name).read_text(encoding="utf-8")))
        fault = summary_problem(doc)
        if fault:
            out.append(f"{module_name}: module docstring: {fault}")
        out += [f"{module_name}.{name}: a public constant without a #: comment"
                for name, documented in public_constants(module_name) if not documented]
    target = importlib.import_module(module_name).__name__
    if target != module_name and target not in MODULES:
        out.append(f"{module_name}: an alias of {target}, which is not listed")
    return out


@pytest.mark.parametrize("module_name", MODULES)
def test_numpydoc_parameters_match_signatures(module_name):
    assert problems(module_name) == []


#: Packages whose every module follows the style (issue #17's list), and the modules in them
#: that are left to others: a new module of these packages is checked without being listed.
PACKAGES = ("appear_cli.brdf", "appear_cli.sat", "appear_cli.target", "appear_cli.spectral",
            "appear_cli.iccmax.emit", "appear_cli.softproof", "appear_cli.iccmax.validate",
            "appear_cli.iccmax.mpe", "appear_cli.io", "appear_cli.iccmax.binary",
            "appear_cli.iccmax.cmm", "appear_cli.demo", "appear_cli.commands",
            "appear_cli.iccmax.calc", "appear_cli.iccmax", "appear_cli")
NOT_COVERED = {
    "appear_cli.spectral": "demo_training_set's docstring is not numpydoc yet (the spectral package's)",
}


def test_every_module_of_the_packages_is_listed():
    import pkgutil

    missing = []
    for name in PACKAGES:
        package = importlib.import_module(name)
        for info in pkgutil.iter_modules(package.__path__):
            module = f"{name}.{info.name}"
            if module in MODULES or module in NOT_COVERED:
                continue
            if checked_names(module):
                missing.append(module)
    assert missing == []


def test_every_listed_module_holds_something_checked():
    # A misspelt name fails to import; an emptied module would pass vacuously but for this.
    assert len(set(MODULES)) == len(MODULES)
    assert set(DOCSTRING_ONLY) <= set(MODULES)
    for name in MODULES:
        assert bool(checked_names(name)) != (name in DOCSTRING_ONLY), name


# The checker itself, on docstrings made to pass and to fail.

def _good(alpha, beta=1, *rest, **options):
    """Add things.

    Parameters
    ----------
    alpha : array_like, shape (..., 3)
        First.

        A second paragraph: indented, so not an entry.
    beta : int, optional
        Second.
    *rest
        More.
    **options
        Keywords.

    Returns
    -------
    ndarray
        The sum.
    """


def _missing(alpha, beta):
    """Add things.

    Parameters
    ----------
    alpha : float
        First.

    Returns
    -------
    beta : float
        Named in Returns, which does not count.
    """


def _renamed(alpha, beta):
    """Add things.

    Parameters
    ----------
    alpha, gamma : float
        Both.
    """


def _no_section(alpha):
    """Add things."""


def _long_summary(alpha):
    """Add things
    over two lines.

    Parameters
    ----------
    alpha : float
        First.
    """


def test_checker_accepts_a_complete_docstring():
    doc = inspect.getdoc(_good)
    assert section(doc, "Parameters") == ["alpha", "beta", "*rest", "**options"]
    assert section(doc, "Returns") == ["ndarray"]
    assert summary_problem(doc) is None
    assert parameter_problem(doc, signature_names(_good)) is None


@pytest.mark.parametrize("func, words", [
    (_missing, "Parameters names ['alpha'], the signature ['alpha', 'beta']"),
    (_renamed, "Parameters names ['alpha', 'gamma'], the signature ['alpha', 'beta']"),
    (_no_section, "no Parameters section (signature: alpha)"),
])
def test_checker_finds_drift(func, words):
    assert parameter_problem(inspect.getdoc(func), signature_names(func)) == words


def test_checker_finds_a_long_summary():
    assert "more than one line" in summary_problem(inspect.getdoc(_long_summary))
    assert summary_problem(None) == "no docstring"


def test_checker_reads_methods_and_constructors():
    class Thing:
        """A thing.

        Parameters
        ----------
        size : float
            How big.
        """

        def __init__(self, size):
            self.size = size

        def grow(self, by):
            """Grow."""

    assert parameter_problem(inspect.cleandoc(Thing.__doc__), signature_names(Thing)) is None
    assert (parameter_problem(inspect.getdoc(Thing.grow), signature_names(Thing.grow, skip_first=True))
            == "no Parameters section (signature: by)")


# The commands: their help text is what the user reads.

#: numpydoc's section headers, which ``--help`` would print raw.
_SECTION = re.compile(r"^\s*(Parameters|Other Parameters|Returns|Yields|Raises|Warns|See Also|Notes|"
                      r"References|Examples|Attributes|Methods)\s*\n\s*-{3,}\s*$", re.MULTILINE)


def command_tree(command, path: str = "appear") -> list[tuple[str, click.Command]]:
    """``(path, command)`` of a command and, for a group, every command below it, in name order.

    Parameters
    ----------
    command : click.Command
        The command or group, e.g. :func:`appear_cli.cli.main`.
    path : str, optional
        How the user calls it (``"appear"``, ``"appear apply"``).

    Returns
    -------
    list of tuple
        Depth first, the group before its commands.
    """
    found = [(path, command)]
    if isinstance(command, click.Group):
        for name in sorted(command.commands):
            found += command_tree(command.commands[name], f"{path} {name}")
    return found


def command_problems(path: str, command: click.Command) -> list[str]:
    """What a command's ``--help`` leaves undocumented, one line each.

    Parameters
    ----------
    path : str
        How the user calls it, for the messages.
    command : click.Command
        The command.

    Returns
    -------
    list of str
        ``path: fault`` lines: no help text, a numpydoc section in it, an option without
        ``help=``, an argument whose metavar (or name in capitals) the help text does not
        name; empty when ``--help`` documents everything.
    """
    text = command.help or ""
    out = []
    if not text.strip():
        out.append(f"{path}: no help text")
    elif _SECTION.search(text):
        out.append(f"{path}: a numpydoc section in the help text ({_SECTION.search(text).group(1)})")
    for param in command.params:
        if getattr(param, "hidden", False):
            continue
        if isinstance(param, click.Option):
            if not (param.help or "").strip():
                out.append(f"{path} {'/'.join(param.opts)}: no help=")
        elif isinstance(param, click.Argument):
            for word in re.findall(r"\w+(?:[.-]\w+)*", param.human_readable_name):
                if not re.search(rf"(?<![\w-]){re.escape(word)}(?![\w-])", text):
                    out.append(f"{path} {param.human_readable_name}: the help text does not name {word}")
    return out


def test_every_command_documents_its_options_and_arguments():
    from appear_cli.cli import main

    tree = command_tree(main)
    registered = {c for module in MODULES if is_command_module(module)
                  for c in getattr(importlib.import_module(module), "COMMANDS", ())}
    assert registered and registered <= {command for _, command in tree}
    assert [fault for path, command in tree for fault in command_problems(path, command)] == []


# The command checker, on commands made to pass and to fail.

@click.group("tool")
def _tool():
    """A group of commands."""


@_tool.command("good")
@click.argument("model_path", metavar="MODEL.json")
@click.argument("inputs", nargs=-1)
@click.option("--size", default=1, help="How big.")
@click.option("--secret", hidden=True)
def _good_command(model_path, inputs, size, secret):
    """Read MODEL.json and every one of INPUTS."""


@_tool.command("bad")
@click.argument("reference")
@click.argument("estimate", metavar="EST")
@click.option("--size", "-s", default=1)
def _bad_command(reference, estimate, size):
    """Compare REFERENCES with the ESTIMATE.

    Parameters
    ----------
    reference : str
        Printed raw by --help.
    """


@_tool.command("bare")
def _bare_command():
    pass


def test_command_checker_walks_groups_and_accepts_a_documented_command():
    assert [path for path, _ in command_tree(_tool, "tool")] == ["tool", "tool bad", "tool bare", "tool good"]
    assert command_problems("tool good", _good_command) == []
    assert command_problems("tool", _tool) == []


def test_command_checker_finds_what_help_leaves_out():
    assert command_problems("tool bad", _bad_command) == [
        "tool bad: a numpydoc section in the help text (Parameters)",
        "tool bad REFERENCE: the help text does not name REFERENCE",
        "tool bad EST: the help text does not name EST",
        "tool bad --size/-s: no help=",
    ]
    assert command_problems("tool bare", _bare_command) == ["tool bare: no help text"]


# The rule for modules checked on what they hold, on a package made to pass and to fail.

_HOLDER = '''"""A module of constants and codecs
over two lines."""

import sys

#: Documented.
GOOD = 1
BAD = {"a": 1}
BAD["b"] = 2                 # not a new constant
ALIAS = GOOD                 # re-exports GOOD
_PRIVATE = 3


def _wrap(f):
    """Wrap.

    Parameters
    ----------
    f : callable
        The function.
    """
    def inner(r, ctx):
        return f(r, ctx)
    return inner


def _read(r, ctx):
    """Read."""


_bound = _wrap(_read)        # a closure: checked where it is defined, not here
'''

_ALIAS = '''"""Former home of holder
(moved)."""

import sys

from {package} import holder as _module

sys.modules[__name__] = _module
'''


def test_holders_are_checked_on_docstring_constants_and_private_functions(tmp_path, monkeypatch):
    package = "docstring_probe_pkg"
    (tmp_path / package).mkdir()
    (tmp_path / package / "__init__.py").write_text('"""Probe."""\n')
    (tmp_path / package / "holder.py").write_text(_HOLDER)
    (tmp_path / package / "old.py").write_text(_ALIAS.format(package=package))
    monkeypatch.syspath_prepend(str(tmp_path))
    for name in (package, f"{package}.holder", f"{package}.old"):
        monkeypatch.delitem(sys.modules, name, raising=False)
    holder, old = f"{package}.holder", f"{package}.old"

    assert holds_only(holder) and not is_command_module(holder)
    assert public_constants(holder) == [("GOOD", True), ("BAD", False)]
    assert [name for name, _, _ in private_functions(holder)] == ["_read", "_wrap"]
    assert problems(holder) == [
        f"{holder}._read: no Parameters section (signature: r, ctx)",
        f"{holder}: module docstring: the summary is more than one line "
        "(numpydoc: one line, then a blank line)",
        f"{holder}.BAD: a public constant without a #: comment",
    ]
    assert source_file(old).name == "old.py"
    assert problems(old) == [
        f"{old}: module docstring: the summary is more than one line "
        "(numpydoc: one line, then a blank line)",
        f"{old}: an alias of {holder}, which is not listed",
    ]
    assert checked_names(old) == []


def test_command_modules_have_their_private_helpers_checked():
    assert is_command_module("appear_cli.commands.apply") and holds_only("appear_cli.commands.apply")
    assert public_objects("appear_cli.commands.apply")            # and yet checked whole
    assert "_check_cluster_options" in checked_names("appear_cli.commands.apply")
    assert not holds_only("appear_cli.fileio")
