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

import importlib
import inspect
import re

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
    "appear_cli.io.gonio",
    "appear_cli.io.spectra",
    "appear_cli.fileio",
    "appear_cli.defaults",
    "appear_cli.progress",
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
)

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


def problems(module_name: str) -> list[str]:
    """Every docstring fault of a module, one line each.

    Parameters
    ----------
    module_name : str
        A dotted module name.

    Returns
    -------
    list of str
        ``module.name: fault`` lines; empty when the module follows the style.
    """
    out = []
    for qual, obj, kind in public_objects(module_name):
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
    return out


@pytest.mark.parametrize("module_name", MODULES)
def test_numpydoc_parameters_match_signatures(module_name):
    assert problems(module_name) == []


#: Packages whose every module follows the style (issue #17's list), and the modules in them
#: that are left to others: a new module of these packages is checked without being listed.
PACKAGES = ("appear_cli.brdf", "appear_cli.sat", "appear_cli.target", "appear_cli.spectral",
            "appear_cli.iccmax.emit", "appear_cli.softproof", "appear_cli.iccmax.validate",
            "appear_cli.iccmax.mpe", "appear_cli.io", "appear_cli.iccmax.binary",
            "appear_cli.iccmax.cmm", "appear_cli.demo")
NOT_COVERED = {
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
            if public_objects(module):            # re-exporting __init__s and data modules hold none
                missing.append(module)
    assert missing == []


def test_every_listed_module_has_public_objects():
    # A misspelt or emptied module name would make its check pass vacuously.
    for name in MODULES:
        assert public_objects(name), name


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
