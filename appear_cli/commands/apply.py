"""``appear apply``: run iccMAX profile chains over TIFF images and colour data files (issue #4)."""

from __future__ import annotations


import click

#: The synopsis of ``appear apply`` that its errors quote (the options are parsed by hand).
USAGE = ("appear apply PROFILE [PROFILE ...] INPUT OUTPUT [--intent N] [-e NAME=VALUE ...] "
         "[--forward|--reverse] [--encoding float32|16|8] [--preview FILE.png] [--tile N] "
         "[--compress] [--planar] [--embed] [--use-embedded] [--cmm native|lcms] "
         "[--wavelengths START:END:STEP] "
         "[--trace PIXELS [--trace-out FILE]] [--scheduler ADDRESS "
         "[--task-size N]] [--quiet]; or appear apply PROFILE [PROFILE ...] --batch 'in/*.tif' "
         "--out-dir DIR [options]")


def parse_pixels(text: str) -> list[int]:
    """The pixels of ``--trace``: indices and ranges such as ``0,17,100-103``.

    Parameters
    ----------
    text : str
        Comma-separated pixel indices (reading order from 0: TIFF row by row, ``y * width +
        x``; data files in line order) and inclusive ranges ``a-b`` of at most 10000 pixels.

    Returns
    -------
    list of int
        The distinct indices, sorted.

    Raises
    ------
    AppearError
        A part is not a number or a range, or a range is reversed or too long.
    """
    from appear_cli.errors import AppearError

    out: set[int] = set()
    for part in text.split(","):
        part = part.strip()
        lo, sep, hi = part.partition("-")
        try:
            a = int(lo)
            b = int(hi) if sep else a
        except ValueError:
            raise AppearError(f"--trace takes pixel indices such as 0,17,100-103, got "
                              f"{text!r}") from None
        if a < 0 or b < a:
            raise AppearError(f"--trace: bad pixel range {part!r}")
        if b - a >= 10000:
            raise AppearError(f"--trace: range {part!r} holds more than 10000 pixels")
        out.update(range(a, b + 1))
    return sorted(out)


def parse_apply_args(args: list[str]) -> dict:
    """Split the raw argument list of ``appear apply`` into profiles, files and options.

    ``-e NAME=VALUE`` (or ``--env``) applies to the next profile named after it, as the
    reference's ``-ENV:`` does; the last two positional arguments are INPUT and OUTPUT.

    Parameters
    ----------
    args : list of str
        The words after ``appear apply``, as the shell passed them (see :data:`USAGE`).

    Returns
    -------
    dict
        ``"profiles"``: ``[(path, env), ...]`` in chain order, ``env`` the ``{name: value}`` of
        its ``-e`` options; ``"input"``, ``"output"``; and the options, None (or False, or the
        default ``"native"`` of ``"cmm"``) when not given: ``"intent"``, ``"direction"``,
        ``"encoding"``, ``"quiet"``, ``"block_rows"``, ``"preview"``, ``"tile"``,
        ``"compress"``, ``"planar"``, ``"trace"`` (pixel indices), ``"trace_out"``,
        ``"scheduler"``, ``"batch"``, ``"out_dir"``, ``"task_size"``, ``"threads"``,
        ``"embed"``, ``"use_embedded"``, ``"cmm"``, ``"wavelengths"``.

    Raises
    ------
    AppearError
        An unknown option, an option without its value, a bad value, or too few positional
        arguments.
    """
    from appear_cli.errors import AppearError
    from appear_cli.io.colourdata import is_number

    positional: list[tuple[str, dict]] = []
    pending: dict[str, float] = {}
    opts = {"intent": None, "direction": None, "encoding": None, "quiet": False,
            "block_rows": None, "preview": None, "tile": None, "compress": False,
            "planar": False, "trace": None, "trace_out": None, "scheduler": None,
            "batch": None, "out_dir": None, "task_size": None, "threads": None,
            "embed": False, "use_embedded": False, "cmm": "native", "wavelengths": None}
    i = 0
    while i < len(args):
        a = args[i]

        def value(name):
            if i + 1 >= len(args):
                raise AppearError(f"{name} needs a value (usage: {USAGE})")
            return args[i + 1]

        def take(name):
            """(the option's value, from ``--name=V`` or ``--name V``; arguments it used)."""
            return (name.split("=", 1)[1], 1) if "=" in name else (value(name), 2)

        if a in ("-e", "--env"):
            from appear_cli.iccmax.mpe.base import env_assignment

            name, number = env_assignment(value(a))
            pending[name] = number
            i += 2
        elif a.startswith("--intent"):
            text, step = take(a)
            try:
                opts["intent"] = int(text)
            except ValueError:
                raise AppearError(f"--intent takes an integer (0-3, or the reference's "
                                  f"intent codes such as 13 or 80), got {text!r}") from None
            i += step
        elif a.startswith("--encoding"):
            text, step = take(a)
            if text not in ("float32", "16", "8"):
                raise AppearError(f"--encoding is float32, 16 or 8, got {text!r}")
            opts["encoding"] = text
            i += step
        elif a.startswith("--tile"):
            text, step = take(a)
            try:
                opts["tile"] = int(text)
            except ValueError:
                raise AppearError(f"--tile takes a size in pixels, got {text!r}") from None
            i += step
        elif a == "--compress":
            opts["compress"] = True
            i += 1
        elif a == "--planar":
            opts["planar"] = True
            i += 1
        elif a in ("--embed", "--use-embedded"):
            opts[a[2:].replace("-", "_")] = True
            i += 1
        elif a.startswith("--cmm"):
            opts["cmm"], step = take(a)
            if opts["cmm"] not in ("native", "lcms"):
                raise AppearError(f"--cmm is native or lcms, got {opts['cmm']!r}")
            i += step
        elif a.startswith("--wavelengths"):
            from appear_cli.colorimetry import Grid

            text, step = take(a)
            try:
                opts["wavelengths"] = Grid.parse(text)
            except AppearError as exc:
                raise AppearError(f"--wavelengths: {exc.message}") from None
            i += step
        elif a.startswith("--trace-out"):
            opts["trace_out"], step = take(a)
            i += step
        elif a.startswith("--trace"):
            text, step = take(a)
            opts["trace"] = parse_pixels(text)
            i += step
        elif a.startswith("--preview"):
            opts["preview"], step = take(a)
            i += step
        elif a.startswith(("--scheduler", "--batch", "--out-dir")):
            key = a.split("=", 1)[0][2:].replace("-", "_")
            if key not in ("scheduler", "batch", "out_dir"):
                raise AppearError(f"unknown option {a} (usage: {USAGE})")
            opts[key], step = take(a)
            i += step
        elif a.startswith("--task-size"):
            text, step = take(a)
            try:
                opts["task_size"] = int(text)
            except ValueError:
                raise AppearError(f"--task-size takes a size in pixels, got {text!r}") from None
            i += step
        elif a.startswith("--threads"):
            text, step = take(a)
            try:
                opts["threads"] = int(text)
            except ValueError:
                opts["threads"] = 0
            if opts["threads"] < 1:
                raise AppearError(f"--threads takes a positive number of threads, got {text!r}")
            i += step
        elif a.startswith("--block-rows"):
            text, step = take(a)
            try:
                opts["block_rows"] = int(text)
            except ValueError:
                raise AppearError(f"--block-rows takes an integer, got {text!r}") from None
            i += step
        elif a in ("--forward", "--reverse"):
            if opts["direction"] and opts["direction"] != a[2:]:
                raise AppearError("--forward and --reverse exclude each other")
            opts["direction"] = a[2:]
            i += 1
        elif a in ("-q", "--quiet"):
            opts["quiet"] = True
            i += 1
        elif a.startswith("-") and len(a) > 1 and not is_number(a):
            raise AppearError(f"unknown option {a} (usage: {USAGE})")
        else:
            positional.append((a, pending))
            pending = {}
            i += 1
    _check_cluster_options(opts)
    if opts["batch"] is not None:
        if not positional:
            raise AppearError(f"--batch needs at least one PROFILE (usage: {USAGE})")
        if pending:
            raise AppearError("-e NAME=VALUE at the end applies to no profile")
        opts.update(profiles=positional, input=None, output=None)
        return opts
    if len(positional) < (2 if opts["use_embedded"] else 3):
        raise AppearError(f"need at least one PROFILE, INPUT and OUTPUT (usage: {USAGE})")
    if positional[-1][1] or positional[-2][1]:
        raise AppearError("-e NAME=VALUE must come before the profile it applies to")
    if pending:
        raise AppearError("-e NAME=VALUE at the end applies to no profile")
    if opts["trace_out"] is not None and opts["trace"] is None:
        raise AppearError("--trace-out needs --trace PIXELS")
    opts["profiles"] = positional[:-2]
    opts["input"] = positional[-2][0]
    opts["output"] = positional[-1][0]
    return opts


def _check_cluster_options(opts: dict) -> None:
    """Check which of ``--scheduler``, ``--batch``, ``--out-dir`` and ``--task-size`` go together.

    Parameters
    ----------
    opts : dict
        The options as :func:`parse_apply_args` returns them.

    Raises
    ------
    AppearError
        ``--batch`` without ``--out-dir`` (or the reverse), ``--task-size`` without
        ``--scheduler``, or an option that runs only locally on one image (``--trace``,
        ``--embed``, ``--cmm lcms``, ...) with either.
    """
    from appear_cli.errors import AppearError

    if (opts["batch"] is None) != (opts["out_dir"] is None):
        raise AppearError("--batch PATTERN and --out-dir DIR go together")
    if opts["task_size"] is not None and opts["scheduler"] is None:
        raise AppearError("--task-size sets the tiles of --scheduler tasks; give --scheduler")
    cluster = "--batch" if opts["batch"] is not None else "--scheduler"
    if opts["scheduler"] is not None or opts["batch"] is not None:
        for name, given in (("--trace", opts["trace"] is not None),
                            ("--block-rows", opts["block_rows"] is not None),
                            ("--embed", opts["embed"]), ("--use-embedded", opts["use_embedded"]),
                            ("--wavelengths", opts["wavelengths"] is not None),
                            ("--cmm lcms", opts["cmm"] == "lcms"),
                            ("--preview", opts["batch"] is not None and opts["preview"] is not None)):
            if given:
                raise AppearError(f"{name} is not available with {cluster}; run the image alone "
                                  "and locally for it")




@click.command("apply", context_settings={"ignore_unknown_options": True,
                                          "allow_interspersed_args": False})
@click.argument("args", nargs=-1, type=click.UNPROCESSED, metavar="PROFILE... INPUT OUTPUT")
def apply_command(args):
    """Apply iccMAX profiles to a TIFF image or a colour data file.

    \b
    appear apply PROFILE [PROFILE ...] INPUT OUTPUT [options]
      -e NAME=VALUE        CMM environment variable for the next profile named
                           (e.g. appear apply mid.xml -e tI=30 -e tR=-10 mvis.xml in.tif out.tif)
      --intent N           rendering intent 0-3 (the reference's codes: +10 no D2B/B2D tags,
                           +40 BPC flag, 80 MCS, +90 colorimetric only, +100 spectral only);
                           default: each profile's header intent
      --forward/--reverse  direction of the first profile for TIFF and CSV input
                           (default forward: device -> PCS); a reference-format data file
                           declares its colour space ('XYZ ' goes PCS -> device)
      --encoding E         output float32, 16 or 8 (TIFF: x 65535 / x 255, rounded, clipped,
                           the number of clipped samples said on stderr;
                           default float32 for XYZ/Lab/spectral output or float input)
      --preview FILE.png   also an sRGB preview of XYZ/Lab output (at most 1024 px a side)
      --tile N, --compress TIFF output in N x N tiles (multiple of 16), zlib-compressed
      --planar             TIFF output with one plane per channel (uncompressed)
      --embed              write the chain's last profile into the output TIFF (binary ICC,
                           tag 34675)
      --use-embedded       the input TIFF's embedded ICC profile is the chain's first
                           profile (then PROFILE... may be only the destination)
      --cmm native|lcms    ICC v2/v4 binaries: native float CMM (default) or littleCMS
      --wavelengths START:END:STEP
                           name spectral output channels by these wavelengths (nm), e.g.
                           380:730:10; the count must equal the output channels. Default:
                           the last profile's spectral range, or the grid an appear
                           spectral estimation profile states in its description; else
                           ch0, ch1, ... (XYZ, Lab and MCS outputs keep their names)
      --trace PIXELS       print the calculator trace (the reference's -debugcalc
                           format) of these pixels, e.g. 0,17,100-103: indices in reading
                           order (TIFF row by row, y * width + x; data files line order)
      --trace-out FILE     write the trace to FILE instead of stderr
      --threads N          TIFF input: run on N threads (default: every core; the output
                           is the same bytes whatever N)
      --scheduler ADDRESS  run the image's tiles as tasks on a Dask cluster:
                           tcp://host:port, or local / local:N (N worker processes
                           on this machine); workers must see the same paths
      --task-size N        tiles of N x N pixels per task (default 512)
      --batch 'in/*.tif' --out-dir DIR
                           PROFILE... only: every matching TIFF into DIR under its
                           name (locally, or with --scheduler), a line each
      -q, --quiet          no progress on stderr

    INPUT and OUTPUT: TIFF (8/16-bit or float32, any channels, strips or tiles), the
    reference's text data format (.txt), or CSV (.csv). Profiles: iccMAX XML or binary, ICC
    v2/v4 binaries (matrix/TRC, lut8/16, lutAtoB/BtoA) run in float like the others.
    """
    from appear_cli.iccmax.cmm import apply_profiles
    from appear_cli.progress import info

    opts = parse_apply_args(list(args))
    if opts["use_embedded"]:
        from appear_cli.iccmax.cmm.embed import embedded_profile

        opts["profiles"] = [(embedded_profile(opts["input"]), {})] + opts["profiles"]
    if opts["batch"] is not None:
        from appear_cli.iccmax.cmm.batch import apply_batch

        results = apply_batch(opts["profiles"], opts["batch"], opts["out_dir"],
                              scheduler=opts["scheduler"], intent=opts["intent"],
                              direction=opts["direction"], encoding=opts["encoding"],
                              quiet=opts["quiet"], echo=click.echo, tile=opts["tile"],
                              compress=opts["compress"], planar=opts["planar"],
                              task_size=opts["task_size"])
        click.echo(f"{len(results)} images, {sum(r['pixels'] for r in results)} pixels, "
                   f"{sum(r['seconds'] for r in results):.1f} s")
        return
    if opts["scheduler"] is not None:
        from appear_cli.iccmax.cmm.distributed import apply_distributed

        result = apply_distributed(opts["profiles"], opts["input"], opts["output"],
                                   opts["scheduler"], intent=opts["intent"],
                                   direction=opts["direction"], encoding=opts["encoding"],
                                   quiet=opts["quiet"], preview=opts["preview"],
                                   tile=opts["tile"], compress=opts["compress"],
                                   planar=opts["planar"], task_size=opts["task_size"])
    else:
        if str(opts["output"]).lower().rstrip("/").endswith(".zarr"):
            from appear_cli.errors import AppearError

            raise AppearError("a Zarr store is written by Dask workers: add --scheduler local "
                              "(or a scheduler's address)", where=str(opts["output"]))
        result = apply_profiles(opts["profiles"], opts["input"], opts["output"],
                                intent=opts["intent"], direction=opts["direction"],
                                encoding=opts["encoding"], quiet=opts["quiet"],
                                block_rows=opts["block_rows"], preview=opts["preview"],
                                tile=opts["tile"], compress=opts["compress"],
                                planar=opts["planar"], trace=opts["trace"],
                                trace_out=opts["trace_out"], threads=opts["threads"],
                                embed=opts["embed"], cmm=opts["cmm"],
                                wavelengths=opts["wavelengths"])
    count = result.get("pixels", result.get("colours"))
    info(f"{opts['output']}: {count} {'pixels' if 'pixels' in result else 'colours'}, "
         f"{result['src'].strip() or '?'} -> {result['dst'].strip() or '?'}", quiet=opts["quiet"])
    if result.get("clipped_samples"):
        info(f"{opts['output']}: {result['clipped_samples']} samples outside [0, 1] clipped to the "
             f"{result.get('encoding', 'integer')} range (--encoding float32 keeps them)", quiet=opts["quiet"])
    if "preview_clipped" in result:
        info(f"{opts['preview']}: sRGB preview, {100 * result['preview_clipped']:.1f}% of its "
             "pixels clipped to the sRGB gamut", quiet=opts["quiet"])


#: The commands of this module, which :mod:`appear_cli.cli` registers.
COMMANDS = [apply_command]
