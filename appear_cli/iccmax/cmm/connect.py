"""The PCS and MCS connections between a chain's transforms (the reference's
``CIccCmm::CheckPCSConnections``, ``CIccPcsXform::Connect`` and ``pushXYZConvert``):
Lab <-> XYZ, absolute-intent scaling, c2sp / s2cp, spectral resampling, reflectance -> XYZ,
MCS channels matched by name (:mod:`appear_cli.iccmax.pcs` holds the steps).

:func:`connect` ``(xforms, data_space) -> stages`` returns the whole chain as one list of
:mod:`~appear_cli.iccmax.cmm.pipeline` stages, which the chain optimises once."""

from __future__ import annotations

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.cmm import pcs
from appear_cli.iccmax.cmm.pipeline import step_stages
from appear_cli.iccmax.cmm.xform import Xform
from appear_cli.iccmax.cmm.pcs import Steps


def _pcc_step(chain, env, label: str = "PCS connection"):
    """A c2sp / s2cp chain as a PCS step: a lone matrix without offset becomes a matrix
    step that concatenates with its neighbours (as the reference's pushXYZConvert does).
    ``label`` names the chain in traces."""
    elements = list(chain) if hasattr(chain, "__iter__") else []
    if len(elements) == 1 and getattr(elements[0], "kind", "") == "MatrixElement":
        matrix = getattr(elements[0], "matrix", None)
        offset = getattr(elements[0], "offset", None)
        if matrix is not None and (offset is None or not np.any(offset)):
            return pcs.Matrix(matrix)
    step = pcs.ElementStep(chain, env)
    step.label = label
    return step


def connect(xforms: list[Xform], data_space: str = "") -> list:
    """The whole chain as one list of pipeline stages (CIccCmm::CheckPCSConnections).

    Every transform's stages with the PCS / MCS connection steps between (and around)
    them. Sets the transforms' ``src_pcs_conversion`` / ``dst_pcs_conversion`` flags as
    the reference's connection does, so each transform's stages are taken after all
    connections are made.

    Parameters
    ----------
    xforms : list of Xform
        The chain's transforms in order (``begin()`` called).
    data_space : str
        The data's colour space; '' when unknown.

    Returns
    -------
    list of Stage
        Unoptimised (:func:`~appear_cli.iccmax.cmm.pipeline.optimise` joins them).
    """
    xs = xforms
    before: list = []
    first = xs[0]
    if not first.is_input and pcs.is_colorimetric(first.src_space()) and \
            data_space and data_space != first.src_space():
        before = step_stages(_connect_first(first, data_space), first.n_src())
    between: list[list] = []
    for last, nxt in zip(xs, xs[1:]):
        if (last.is_input and last.mcs and nxt.mcs) or \
                pcs.is_pcs(last.dst_space()) or pcs.is_pcs(nxt.src_space()):
            last.dst_pcs_conversion = False
            nxt.src_pcs_conversion = False
            between.append(step_stages(_connect_pair(last, nxt).optimise(), last.n_dst()))
        else:
            between.append([])
    after: list = []
    last = xs[-1]
    if last.is_input and pcs.is_colorimetric(last.dst_space()) and last.adjust and \
            not last.dst_pcs_conversion:
        steps = Steps()
        if last.dst_space() == "Lab ":
            steps.push(pcs.LabToXYZ(tuple(last.cc.norm_illuminant_xyz())))
        steps.push(pcs.scale(last.pcs_scale))
        steps.push(pcs.scale([pcs.XYZ_TO_INTERNAL] * 3))
        after = step_stages(steps.optimise(), last.n_dst())
    stages = before + xs[0].stages()
    for steps, x in zip(between, xs[1:]):
        stages += steps + x.stages()
    return stages + after


def _connect_first(x: Xform, src: str) -> Steps:
    steps = Steps()
    white = tuple(x.cc.norm_illuminant_xyz())
    if src == "XYZ " and x.src_space() == "Lab ":
        steps.push(pcs.scale([pcs.XYZ_FROM_INTERNAL] * 3))
        steps.push(pcs.XYZToLab(white))
    elif src == "Lab " and x.src_space() == "XYZ ":
        steps.push(pcs.LabToXYZ(white))
        steps.push(pcs.scale([pcs.XYZ_TO_INTERNAL] * 3))
    return steps.optimise()


def _connect_pair(a: Xform, b: Xform) -> Steps:
    """CIccPcsXform::Connect."""
    steps = Steps()
    if a.mcs and b.mcs:
        src_names = a.profile.channel_names("mcta")
        dst_names = b.profile.channel_names("mcta")
        if src_names is None or dst_names is None:
            raise AppearError("an MCS connection needs the channel names of both "
                              "profiles (mcta tags)",
                              where=(b if dst_names is None else a).profile.where)
        if len(src_names) != a.n_dst() or len(dst_names) != b.n_src():
            raise AppearError("the mcta channel names do not match the MCS channel count",
                              where=b.profile.where)
        for names, other, prof, flag in ((src_names, dst_names, a.profile,
                                          a.header.mcs_needs_subset),
                                         (dst_names, src_names, b.profile,
                                          b.header.mcs_needs_subset)):
            if flag:
                missing = [n for n in names if n not in other]
                if missing:
                    raise AppearError(f"MCS channel {missing[0]!r} has no match in the "
                                      "other profile", where=prof.where)
        defaults = b.profile.numbers("mdv ")
        d = np.zeros(len(dst_names))
        if defaults is not None:
            d[:min(d.size, defaults.size)] = defaults[:d.size]
        index = np.array([src_names.index(n) if n in src_names else -1 for n in dst_names])
        if defaults is None and (index < 0).any():
            missing = dst_names[int(np.flatnonzero(index < 0)[0])]
            raise AppearError(f"MCS channel {missing!r} is not provided by "
                              f"{a.profile.path.name} and the profile has no default "
                              "values (mdv tag)", where=b.profile.where)
        steps.push(pcs.RouteMcs(index, d))
        return steps
    if not a.is_input or (b.is_input and not b.is_abstract):
        raise AppearError(f"the chain does not connect: {a.profile.path.name} ends in "
                          f"device space, {b.profile.path.name} starts from device space",
                          where=b.profile.where)
    src = a.dst_space()
    dst = b.src_space()
    src_t = src[:2] if pcs.is_spectral(src) else src
    dst_t = dst[:2] if pcs.is_spectral(dst) else dst
    a_white = tuple(a.cc.norm_illuminant_xyz())
    b_white = tuple(b.cc.norm_illuminant_xyz())

    def to_dst():
        if b.adjust and not b.src_pcs_conversion:
            steps.push(pcs.scale(b.pcs_scale))
        if dst_t == "Lab ":
            steps.push(pcs.XYZToLab(b_white))
        elif dst_t == "XYZ ":
            steps.push(pcs.scale([pcs.XYZ_TO_INTERNAL] * 3))
        else:
            raise AppearError(f"no PCS connection from {src!r} to {dst!r}",
                              where=b.profile.where)

    if src_t in ("Lab ", "XYZ "):
        if src_t == "Lab ":
            steps.push(pcs.LabToXYZ(a_white))
        else:
            steps.push(pcs.scale([pcs.XYZ_FROM_INTERNAL] * 3))
        if a.adjust and not a.dst_pcs_conversion:
            steps.push(pcs.scale(a.pcs_scale))
        _push_xyz_convert(steps, a, b)
        to_dst()
    elif src_t in ("rs", "ts"):
        if dst_t in ("Lab ", "XYZ "):
            pcs.push_ref_to_xyz(steps, a.header.spectral_range, a.cc)
            _push_xyz_convert(steps, a, b)
            to_dst()
        elif dst_t in ("rs", "ts"):
            pcs.push_range(steps, a.header.spectral_range, b.header.spectral_range)
        else:
            raise AppearError(f"no PCS connection from {src!r} to {dst!r} is implemented",
                              where=b.profile.where)
    elif src_t == "es" and dst_t == "es":
        pcs.push_range(steps, a.header.spectral_range, b.header.spectral_range)
    else:
        raise AppearError(f"no PCS connection from {src!r} to {dst!r} is implemented",
                          where=b.profile.where)
    return steps


def _push_xyz_convert(steps: Steps, a: Xform, b: Xform) -> None:
    """CIccPcsXform::pushXYZConvert: custom PCC to standard and back."""
    src, dst = a.cc, b.cc
    if src.is_equivalent(dst):
        return
    for cc, env, tag, article, convert in ((src, a.env, "c2sp", "a", src.custom_to_standard),
                                          (dst, b.env, "s2cp", "an", dst.standard_to_custom)):
        if cc.is_standard():
            continue
        chain = convert()
        if chain is None:
            raise AppearError(f"non-standard connection conditions without {article} {tag} tag",
                              where=cc.profile.where)
        steps.push(_pcc_step(chain, env, f"{cc.profile.path.name} {tag}"))
