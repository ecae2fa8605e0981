"""Context pieces every profile kind shares: header, white, custom PCC, checks on numbers.

The custom profile connection conditions follow Article VI ("Custom PCS"): when a profile's
colorimetry is not D50, a ``c2sp`` tag takes it to D50 with the linear Bradford chromatic
adaptation matrix (custom white as source, D50 as destination) and ``s2cp`` holds its inverse.
"""

from __future__ import annotations

import numpy as np

from appear_cli.defaults import PCS_WHITE as D50_PCS  # the iccMAX PCS illuminant (Y = 1)
from appear_cli.errors import AppearError

#: Default header date: fixed, so that the same input gives the same bytes.
DEFAULT_DATE = "2000-01-01T00:00:00"

#: Whites closer to D50 than this (each of X, Y, Z on the Y = 1 scale) need no custom PCC.
D50_TOLERANCE = 5e-4

def header_date(value: str | None) -> str:
    """The header CreationDateTime: fixed by default; ``now`` gives the current UTC time.

    Parameters
    ----------
    value : str or None
        None (:data:`DEFAULT_DATE`), ``"now"`` or ``YYYY-MM-DDTHH:MM:SS``.

    Returns
    -------
    str
        The date.

    Raises
    ------
    AppearError
        Another form.
    """
    if value is None:
        return DEFAULT_DATE
    if value == "now":
        import datetime

        return datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S")
    import datetime

    try:
        datetime.datetime.strptime(value, "%Y-%m-%dT%H:%M:%S")
    except ValueError:
        raise AppearError(f"date {value!r}: expected YYYY-MM-DDTHH:MM:SS or 'now'") from None
    return value


def finite_array(value, what: str, shape: tuple | None = None) -> np.ndarray:
    """``value`` as a float array; NaN/inf or a wrong shape is an :class:`AppearError`.

    Parameters
    ----------
    value : array_like
        Numbers from a model file.
    what : str
        What they are, for messages.
    shape : tuple, optional
        The expected shape; ``None`` entries are free dimensions.

    Returns
    -------
    ndarray
        The values (float64, each within float32's range).

    Raises
    ------
    AppearError
        Not numbers, a wrong shape, NaN or infinity, or a value beyond float32.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise AppearError(f"{what}: expected numbers") from None
    if shape is not None:
        if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape)):
            want = "x".join("n" if s is None else str(s) for s in shape)
            raise AppearError(f"{what}: shape {'x'.join(map(str, arr.shape)) or 'scalar'}, expected {want}")
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise AppearError(f"{what}: entry {list(idx)} is {arr[idx]!r} (NaN or infinite)")
    big = np.abs(arr) > float(np.finfo(np.float32).max)
    if big.any():
        idx = tuple(int(i) for i in np.argwhere(big)[0])
        raise AppearError(f"{what}: entry {list(idx)} = {arr[idx]!r} does not fit a float32")
    return arr


def bradford_matrix(src_white, dst_white=D50_PCS) -> np.ndarray:
    """Linear Bradford adaptation matrix taking XYZ under ``src_white`` to ``dst_white``.

    :func:`appear_cli.colorimetry.bradford_matrix`, after checking the whites are usable.

    Parameters
    ----------
    src_white : array_like, shape (3,)
        The source white, Y = 1.
    dst_white : array_like, shape (3,), optional
        The destination white (the D50 PCS white by default).

    Returns
    -------
    ndarray, shape (3, 3)
        The ``c2sp`` matrix (XYZ column vectors).

    Raises
    ------
    AppearError
        A non-finite white or one that is not a usable white point.
    """
    from colour.adaptation import CAT_BRADFORD

    from appear_cli.colorimetry import bradford_matrix as bradford

    src = finite_array(src_white, "white", (3,))
    dst = finite_array(dst_white, "destination white", (3,))
    if src[1] <= 0 or np.any(CAT_BRADFORD @ src == 0):
        raise AppearError(f"white {list(src)}: not a usable white point")
    return bradford(src, dst)


def is_d50(white, tol: float = D50_TOLERANCE) -> bool:
    """Whether a Y = 1 white is D50 (the PCS white) to within ``tol``.

    Parameters
    ----------
    white : array_like, shape (3,)
        XYZ of the white (normalised to Y = 1 here).
    tol : float, optional
        Largest difference of each of X, Y, Z.

    Returns
    -------
    bool
        True when no custom PCC is needed.
    """
    w = np.asarray(white, dtype=float)
    return bool(np.all(np.abs(w / w[1] - np.asarray(D50_PCS)) <= tol))


def pcc_context(white) -> dict | None:
    """The c2sp / s2cp matrices for a profile whose white is ``white`` (Article VI, "Custom PCS").

    Parameters
    ----------
    white : array_like, shape (3,)
        The profile's white, XYZ on the Y = 1 scale.

    Returns
    -------
    dict or None
        ``white``, ``c2sp`` (Bradford to D50) and ``s2cp`` (its inverse); None for D50.
    """
    if is_d50(white):
        return None
    c2sp = bradford_matrix(white, D50_PCS)
    return {"white": [float(v) for v in white], "c2sp": c2sp, "s2cp": np.linalg.inv(c2sp)}


def tail_context(white, copyright: str) -> dict:
    """Values of the tags every profile ends with: wtpt, the custom PCC, cprt.

    Parameters
    ----------
    white : array_like, shape (3,)
        The profile's white, XYZ on the Y = 1 scale.
    copyright : str
        The cprt text.

    Returns
    -------
    dict
        ``white``, ``pcc`` (:func:`pcc_context`) and ``copyright``.
    """
    return {"white": [float(v) for v in white], "pcc": pcc_context(white), "copyright": copyright}


def header_context(device_class: str, data_space: str, pcs: str, white, date: str,
                   mcs: str | None = None, intent: str = "Relative Colorimetric",
                   mcs_subset: bool = False) -> dict:
    """The Header values of a profile (the PCS illuminant is the profile's own white).

    Parameters
    ----------
    device_class : str
        Four-character device class signature (e.g. ``"spac"``), or empty.
    data_space : str
        The data colour space signature.
    pcs : str
        The PCS signature (four characters or empty).
    white : array_like, shape (3,)
        The profile's white, XYZ on the Y = 1 scale.
    date : str
        The CreationDateTime (:func:`header_date`).
    mcs : str, optional
        The material connection space signature.
    intent : str, optional
        The rendering intent's name.
    mcs_subset : bool, optional
        The MCS subset flag.

    Returns
    -------
    dict
        The values the templates' Header reads.

    Raises
    ------
    AppearError
        A signature that is not four characters.
    """
    for name, sig in (("device class", device_class), ("PCS", pcs)):
        if len(sig) not in (0, 4):
            raise AppearError(f"{name} signature {sig!r} must have 4 characters")
    return {"device_class": device_class, "data_space": data_space, "pcs": pcs,
            "date": date, "mcs": mcs, "intent": intent, "mcs_subset": bool(mcs_subset),
            "illuminant": [float(v) for v in white]}


def check_format(model, formats: tuple[str, ...], versions: tuple[int, ...], what: str) -> str:
    """Check the model file's ``format`` and ``version``.

    Parameters
    ----------
    model : dict
        The parsed model file.
    formats : tuple of str
        The formats this kind accepts.
    versions : tuple of int
        The versions accepted.
    what : str
        The file or kind, for messages.

    Returns
    -------
    str
        The format.

    Raises
    ------
    AppearError
        Not an object, another format, or an unsupported version.
    """
    if not isinstance(model, dict):
        raise AppearError(f"{what}: expected a JSON object")
    fmt = model.get("format")
    if fmt not in formats:
        raise AppearError(f"{what}: format {fmt!r}; this kind needs {' or '.join(map(repr, formats))}")
    version = model.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or version not in versions:
        raise AppearError(f"{what}: {fmt} version {version!r} is not supported (supported: "
                          f"{', '.join(map(str, versions))})")
    return fmt
