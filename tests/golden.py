"""Golden iccMAX profiles: ``fixtures/golden/<case>.xml`` and their binary form
``<case>.icc`` beside them, compared byte for byte by the tests.

``python -m tests.golden regenerate`` (``make golden``) rewrites them on purpose; ``check``
lists the cases that differ. The model files the cases are made from live in
``fixtures/golden/models/``: BRDF fit files written here from stated parameters, and spectral
model files fitted once on the CIE 2017 colour evaluation samples shipped with colour-science
(written only when absent, so that a change in fitting numerics does not move the goldens;
delete a model file to refit it).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = ROOT / "fixtures" / "golden"
MODELS = GOLDEN / "models"

#: Article VI's normalised source light (Sole et al.): not D50, so c2sp / s2cp appear.
ARTICLE_VI_WHITE = [0.97, 1.0, 0.484]
D50 = [0.9642, 1.0, 0.8249]

#: Spectral model files: name -> (method, illuminant, observer).
SPECTRAL_MODELS = {
    "spectral-pi-d50": ("pi", "D50", "2"),
    "spectral-pca-d65": ("pca", "D65", "10"),
    "spectral-poly3-d50": ("poly3", "D50", "2"),
    "spectral-wpi-d50": ("wpi", "D50", "2"),
}

#: BRDF fit files: name -> (model, white). Parameters are the model's; per-pixel values
#: come from the image, so the profiles need only the model, its parameter order and W.
BRDF_MODELS = {
    "brdf-ward-d50": ("ward", D50),
    "brdf-ward-article6": ("ward", ARTICLE_VI_WHITE),
    "brdf-ct5-d50": ("ct5", D50),
    "brdf-ct7-d50": ("ct7", D50),
    "brdf-ct9-d50": ("ct9", D50),
    "brdf-blinn-phong-d50": ("blinn-phong", D50),
    "brdf-lafortune-d50": ("lafortune", D50),
}

#: Slope measurements for the AIB cases (45:0 white and black on each slope, Y = 100).
SLOPES = {"format": "appear-slopes", "version": 1, "geometry": "0:45", "slopes_deg": [0, 15, 30, 45, 60],
          "white": [[88.0, 91.0, 76.0], [84.0, 86.0, 73.0], [79.0, 81.0, 68.0], [71.0, 73.0, 61.0],
                    [60.0, 62.0, 52.0]],
          "black": [[3.1, 3.2, 2.9], [3.6, 3.8, 3.4], [4.4, 4.6, 4.1], [5.5, 5.8, 5.1], [7.0, 7.3, 6.6]]}

#: Primaries files (8 Neugebauer primaries with known parameters): name -> model.
PRIMARIES_MODELS = {"brdf-primaries-ward": "ward", "brdf-primaries-ct5": "ct5"}

#: case -> (kind, model file stem, options)
CASES = {
    "spectral-pi-d50": ("spectral", "spectral-pi-d50", {}),
    "spectral-pca-d65-10deg": ("spectral", "spectral-pca-d65", {}),
    "spectral-poly3-d50": ("spectral", "spectral-poly3-d50", {}),
    "spectral-wpi-d50-clut5": ("spectral", "spectral-wpi-d50", {"clut_points": 5}),
    "spectral-pcs-poly3-d50": ("spectral-pcs", "spectral-poly3-d50", {}),
    "spectral-pcs-wpi-d50-clut5": ("spectral-pcs", "spectral-wpi-d50", {"clut_points": 5}),
    "spectral-pcs-lab-poly3-d50": ("spectral-pcs-lab", "spectral-poly3-d50", {}),
    "mid-ward": ("brdf-mid", "brdf-ward-d50", {}),
    "mid-ct5-normal-unit": ("brdf-mid", "brdf-ct5-d50", {"normal": True, "encoding": "unit"}),
    "mvis-ward": ("brdf-mvis", "brdf-ward-d50", {}),
    "mvis-ward-article6-listing": ("brdf-mvis", "brdf-ward-article6", {"form": "listing"}),
    "mvis-ct5": ("brdf-mvis", "brdf-ct5-d50", {}),
    "mvis-ct7": ("brdf-mvis", "brdf-ct7-d50", {}),
    "mvis-ct9": ("brdf-mvis", "brdf-ct9-d50", {}),
    "mvis-blinn-phong": ("brdf-mvis", "brdf-blinn-phong-d50", {}),
    "mvis-lafortune": ("brdf-mvis", "brdf-lafortune-d50", {}),
    "mvis-normal-ward": ("brdf-mvis-normal", "brdf-ward-d50", {}),
    "mvis-normal-ct7-unit": ("brdf-mvis-normal", "brdf-ct7-d50", {"encoding": "unit"}),
    "interp-ward-unit": ("brdf-interp", "brdf-primaries-ward", {"encoding": "unit"}),
    "interp-ward": ("brdf-interp", "brdf-primaries-ward", {}),
    "interp-ct5-slopes": ("brdf-interp", "brdf-primaries-ct5", {"slopes": "slopes"}),
    "interp-ward-clut5": ("brdf-interp", "brdf-primaries-ward", {"clut_points": 5, "interp_encoding": "clut"}),
    "interp-ct5-slopes-clut5": ("brdf-interp", "brdf-primaries-ct5",
                                {"clut_points": 5, "slopes": "slopes", "interp_encoding": "clut"}),
    "mvis-normal-ct5": ("brdf-mvis-normal", "brdf-ct5-d50", {}),
    "mvis-normal-lafortune-listing": ("brdf-mvis-normal", "brdf-lafortune-d50", {"form": "listing"}),
}


def brdf_fit_file(model: str, white) -> dict:
    """A BRDF fit file in the issue #5 layout with no samples (what MID / MVIS need)."""
    from appear_cli.brdf.models import get_model

    m = get_model(model)
    return {"model": m.name, "parameters": list(m.parameters), "convention": "guide",
            "white": [float(v) for v in white], "illuminant": "custom", "observer": "2",
            "samples": {}}


def primaries_file(model: str) -> dict:
    """A primaries file: the BRDF area's synthetic print (substrate x double-pass inks, D50),
    Rd = XYZ / 100 of each primary's reflectance, its specular parameters, and ``xyz_045`` the
    model's XYZ at 45:0 (as ``appear fit-brdf`` writes it)."""
    from appear_cli import colorimetry
    from appear_cli.brdf.models import get_model
    from appear_cli.brdf.synthetic import PRIMARIES, primary_reflectances, primary_specular

    m = get_model(model)
    Rd = colorimetry.reflectance_to_xyz(primary_reflectances(), illuminant="D50") / 100.0
    params = np.concatenate([Rd, primary_specular(model)], axis=1)
    xyz045 = 100.0 * m.evaluate_inplane(params, 45.0, 0.0, D50)
    fit = brdf_fit_file(model, D50)
    fit.update(format="appear-brdf-fit", version=1, illuminant="D50")
    for k, name in enumerate(PRIMARIES):
        fit["samples"][name] = {"values": [float(v) for v in params[k]],
                                "xyz_045": [float(v) for v in xyz045[k]]}
    return fit


def write_models(force: bool = False) -> list[Path]:
    """Write the model files that are absent (all of them with ``force``)."""
    from appear_cli.fileio import write_json

    MODELS.mkdir(parents=True, exist_ok=True)
    written = []
    for name, (model, white) in BRDF_MODELS.items():
        path = MODELS / f"{name}.json"
        if force or not path.exists():
            write_json(path, brdf_fit_file(model, white))
            written.append(path)
    for name, model in PRIMARIES_MODELS.items():
        path = MODELS / f"{name}.json"
        if force or not path.exists():
            write_json(path, primaries_file(model))
            written.append(path)
    path = MODELS / "slopes.json"
    if force or not path.exists():
        write_json(path, SLOPES)
        written.append(path)
    missing = [n for n in SPECTRAL_MODELS if force or not (MODELS / f"{n}.json").exists()]
    if missing:
        from appear_cli.spectral import demo_training_set, fit_estimator

        training = demo_training_set()
        for name in missing:
            method, ill, obs = SPECTRAL_MODELS[name]
            est = fit_estimator(method, training, illuminant=ill, observer=obs,
                                source="CIE 2017 CES (colour-science)")
            path = MODELS / f"{name}.json"
            write_json(path, est.to_model())
            written.append(path)
    return written


def load_model(stem: str) -> dict:
    return json.loads((MODELS / f"{stem}.json").read_text(encoding="utf-8"))


def render_case(case: str) -> str:
    """The XML text of a golden case, made now."""
    from appear_cli.iccmax.emit import make_profile

    kind, stem, options = CASES[case]
    opts = dict(options, model_path=f"fixtures/golden/models/{stem}.json")
    if isinstance(opts.get("slopes"), str):
        opts["slopes_path"] = f"fixtures/golden/models/{opts['slopes']}.json"
        opts["slopes"] = load_model(opts["slopes"])
    return make_profile(kind, load_model(stem), opts)


def golden_path(case: str) -> Path:
    return GOLDEN / f"{case}.xml"


def binary_path(case: str) -> Path:
    """The binary golden beside the XML one (``fixtures/golden/<case>.icc``)."""
    return GOLDEN / f"{case}.icc"


def render_binary(case: str, text: str | None = None) -> bytes:
    """The binary form (what ``iccFromXml`` writes) of a golden case's XML, made now."""
    from appear_cli.iccmax.binary import encode
    from appear_cli.iccmax.xmlsafe import parse_xml_string

    text = render_case(case) if text is None else text
    return encode(parse_xml_string(text, str(golden_path(case))), where=str(golden_path(case)))


def regenerate() -> list[Path]:
    """Rewrite every golden profile, XML and binary (and write missing model files)."""
    from appear_cli.fileio import atomic_output, write_text

    write_models()
    out = []
    for case in CASES:
        text = render_case(case)
        write_text(golden_path(case), text)
        with atomic_output(binary_path(case)) as tmp:
            tmp.write_bytes(render_binary(case, text))
        out += [golden_path(case), binary_path(case)]
    return out


def check() -> list[str]:
    """Cases whose golden file is missing or differs from what is made now."""
    bad = []
    for case in CASES:
        path = golden_path(case)
        text = render_case(case)
        if not path.exists() or path.read_bytes() != text.encode("utf-8"):
            bad.append(case)
        elif not binary_path(case).exists() or \
                binary_path(case).read_bytes() != render_binary(case, text):
            bad.append(f"{case} (binary)")
    return bad


def main(argv: list[str]) -> int:
    if argv[:1] == ["regenerate"]:
        for p in regenerate():
            print(p.relative_to(ROOT))
        return 0
    if argv[:1] == ["check"]:
        bad = check()
        for case in bad:
            print(f"differs: {case}")
        return 1 if bad else 0
    print("usage: python -m tests.golden regenerate|check", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
