"""ICC profiles embedded in TIFF images (tag 34675, InterColorProfile; issue #11 part B).

:func:`profile_bytes` gives the binary form of a chain's profile, as ``appear apply
--embed`` writes it into the output TIFF: a binary profile's own bytes, an embedded
profile's bytes, or an XML profile encoded by :func:`appear_cli.iccmax.binary.encode`
(deterministic: the same XML gives the same bytes). :func:`embedded_profile` reads an
input TIFF's embedded profile as a :class:`~appear_cli.iccmax.profile.Profile` for
``--use-embedded`` and ``softproof``.
"""

from __future__ import annotations

from pathlib import Path

from appear_cli.errors import AppearError


def profile_bytes(profile) -> bytes:
    """The binary ICC form of a profile, as ``appear apply --embed`` writes it.

    Parameters
    ----------
    profile : Profile
        A loaded profile (:class:`~appear_cli.iccmax.profile.Profile`): its embedded bytes
        (``source_bytes``), its binary file's bytes, or its XML file encoded by
        :func:`appear_cli.iccmax.binary.encode_file` (deterministic).

    Returns
    -------
    bytes
        The ICC profile.

    Raises
    ------
    AppearError
        A binary file larger than the profile cap, or XML that does not encode.
    """
    from appear_cli.iccmax import binary
    from appear_cli.iccmax.binary.caps import MAX_PROFILE_BYTES

    data = getattr(profile, "source_bytes", None)
    if data is not None:
        return data
    path = Path(profile.path)
    if binary.sniff_file(path):
        if path.stat().st_size > MAX_PROFILE_BYTES:
            raise AppearError(f"profile larger than {MAX_PROFILE_BYTES} bytes", where=str(path))
        return path.read_bytes()
    return binary.encode_file(path)


def embedded_bytes(tiff_path) -> bytes | None:
    """The bytes of the ICC profile embedded in a TIFF (tag 34675), else None.

    Parameters
    ----------
    tiff_path : str or os.PathLike
        The TIFF image.

    Returns
    -------
    bytes or None
        The profile's bytes as stored, None when the image has none.
    """
    from appear_cli.io.tiff import open_tiff

    with open_tiff(tiff_path) as reader:
        return reader.icc_profile


def embedded_profile(tiff_path):
    """The profile embedded in a TIFF, decoded (v2 / v4 / v5) for ``--use-embedded``.

    Parameters
    ----------
    tiff_path : str or os.PathLike
        The TIFF image; the profile's decoding errors name it.

    Returns
    -------
    Profile
        The decoded profile, its bytes kept as ``source_bytes``.

    Raises
    ------
    AppearError
        The image has no embedded profile, or one without the 'acsp' signature or that
        does not decode.
    """
    from appear_cli.iccmax import binary
    from appear_cli.iccmax.profile import profile_from_tree

    data = embedded_bytes(tiff_path)
    where = f"{tiff_path} (embedded ICC profile)"
    if data is None:
        raise AppearError("the image has no embedded ICC profile (TIFF tag 34675)",
                          where=str(tiff_path))
    if not binary.is_binary(data[:40]):
        raise AppearError("the embedded ICC profile has no 'acsp' signature at byte 36",
                          where=where)
    profile = profile_from_tree(binary.decode(data, where), Path(tiff_path))
    profile.source_bytes = data
    return profile


def image_to_xyz(profile, channels: int, where: str):
    """A function taking an image's device values to PCS XYZ through a profile.

    The profile's input transform runs with relative colorimetric intent in the native CMM,
    in float.

    Parameters
    ----------
    profile : bytes or str or os.PathLike
        An embedded profile's bytes, or a path (XML or binary, v2 / v4 / v5).
    channels : int
        The image's channel count, which the profile must take.
    where : str
        Where errors point (the image, for an embedded profile).

    Returns
    -------
    callable
        ``run(unit)``: unit device values, array_like, shape (N, ``channels``) -> PCS XYZ
        (D50, Y = 1), shape (N, 3).

    Raises
    ------
    AppearError
        Bytes that are not an ICC profile, or a profile that does not take ``channels``
        channels to XYZ or Lab.
    """
    import numpy as np

    from appear_cli.iccmax import binary, pcs
    from appear_cli.iccmax.cmm.chain import Chain, Link
    from appear_cli.iccmax.profile import load_profile, profile_from_tree

    if isinstance(profile, (bytes, bytearray)):
        if not binary.is_binary(bytes(profile[:40])):
            raise AppearError("not an ICC profile (no 'acsp' signature at byte 36)",
                              where=where)
        prof = profile_from_tree(binary.decode(bytes(profile), where), Path(where))
    else:
        prof = load_profile(profile)
    chain = Chain([Link(prof, 1)], first_input=True)
    if chain.n_in != channels or chain.dst_space not in ("XYZ ", "Lab "):
        raise AppearError(f"the profile takes {chain.n_in} channels to "
                          f"{chain.dst_space.strip() or 'MCS'!r}; a {channels}-channel image "
                          "to XYZ or Lab is needed", where=where)

    def run(unit):
        out = chain.run(np.asarray(unit, dtype=np.float64), "icEncodeUnitFloat",
                        "icEncodeValue")
        return pcs.lab_to_xyz(out, pcs.D50) if chain.dst_space == "Lab " else out

    return run
