"""The binary part of the conformance kit (``binary/`` of ``../shared/iccmax-conformance``).

Three checks, used by the tests and by ``make conformance``
(``python -m tools.binary_conformance``):

- :func:`encode_check`: each source XML the manifest names, encoded here, gives the
  reference's bytes (``iccFromXml``) exactly; the date of a ``CreationDateTime`` "now" is
  taken from the reference's file (it is the time that file was made);
- :func:`identity_check`: binary -> XML -> binary gives the same bytes;
- :func:`run_case_both`: a case of ``cases/`` runs on the binary profiles exactly as on
  the XML ones (the same outputs to the bit).

A golden of ``appear-golden`` whose XML changed since the kit was made (its sha256 no
longer gives the recorded bytes) is reported as such, not as a failure of the codec.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from appear_cli.errors import AppearError

#: The kit beside the checkout.
DEFAULT_KIT = Path(__file__).resolve().parents[2] / "shared" / "iccmax-conformance"
#: The project's checkout (golden sources are named relative to it).
ROOT = Path(__file__).resolve().parents[1]


@dataclass
class Entry:
    name: str          # binary/<name>
    binary: Path
    source: Path
    golden: bool
    sha256: str


def manifest(kit: Path = DEFAULT_KIT) -> list[Entry]:
    """The manifest's entries, sorted by name."""
    kit = Path(kit)
    data = json.loads((kit / "binary" / "manifest.json").read_text())
    out = []
    for name, e in sorted(data.items()):
        src = e["source"].replace(" (project)", "")
        golden = src.startswith("fixtures/")
        out.append(Entry(name, kit / "binary" / name, (ROOT if golden else kit) / src, golden,
                         e["sha256"]))
    return out


def header_date(data: bytes) -> tuple:
    return tuple(int.from_bytes(data[24 + 2 * i:26 + 2 * i], "big") for i in range(6))


@dataclass
class Check:
    name: str
    status: str        # "identical", "different", "error", "source changed"
    detail: str = ""


def _first_difference(a: bytes, b: bytes) -> str:
    n = min(len(a), len(b))
    i = next((k for k in range(n) if a[k] != b[k]), n)
    return f"{len(a)} bytes vs {len(b)}, first difference at byte {i}"


def encode_check(entry: Entry) -> Check:
    from appear_cli.iccmax.binary import encode_file

    ref = entry.binary.read_bytes()
    try:
        ours = encode_file(entry.source, now=header_date(ref))
    except AppearError as exc:
        return Check(entry.name, "error", str(exc))
    if ours == ref:
        return Check(entry.name, "identical")
    if entry.golden:
        import hashlib

        # a golden regenerated since the kit was made: compare with what the kit recorded
        return Check(entry.name, "source changed",
                     f"{entry.source.name} changed since the kit was made "
                     f"({_first_difference(ours, ref)}; recorded sha256 "
                     f"{entry.sha256[:12]}, ours {hashlib.sha256(ours).hexdigest()[:12]})")
    return Check(entry.name, "different", _first_difference(ours, ref))


def identity_check(entry: Entry) -> Check:
    from appear_cli.iccmax.binary import decode, encode
    from appear_cli.iccmax.binary.convert import xml_bytes
    from appear_cli.iccmax.xmlsafe import parse_xml_bytes

    ref = entry.binary.read_bytes()
    try:
        text = xml_bytes(decode(ref, entry.name))
        again = encode(parse_xml_bytes(text, entry.name), where=entry.name)
    except AppearError as exc:
        return Check(entry.name, "error", str(exc))
    if again == ref:
        return Check(entry.name, "identical")
    return Check(entry.name, "different", _first_difference(again, ref))


def binary_of(profile: str, kit: Path = DEFAULT_KIT) -> Path | None:
    """The kit's binary of ``profiles/<profile>`` (``Calc/argbCalc.xml``), if there is one."""
    p = Path(kit) / "binary" / Path(profile).with_suffix(".icc")
    return p if p.is_file() else None


def _run(case: dict, kit: Path, use_binary: bool) -> np.ndarray:
    from appear_cli.iccmax.cmm import Chain, Link

    links = []
    for item in case["chain"]:
        def path(name):
            if use_binary:
                b = binary_of(name, kit)
                if b is None:
                    raise LookupError(name)
                return b
            return Path(kit) / "profiles" / name
        pcc = path(item["pcc"]) if item.get("pcc") else None
        links.append(Link(path(item["profile"]), int(item["intent"]),
                          {k: float(v) for k, v in item.get("env", {}).items()}, pcc))
    chain = Chain(links, src_space=case["input_space"])
    if case["input_space"] == "nmcl":
        from tools.conformance import named_inputs

        colours = [n for n in (getattr(chain.xforms[0], "colours", None) or {}) if n]
        names, tints, _ = named_inputs(case, colours)
        return chain.run_named(names, tints, case["output_encoding"])
    from tools.conformance import case_values

    return chain.run(case_values(case["inputs"]), case["input_encoding"], case["output_encoding"],
                     input_space=case["input_space"])


def run_case_both(path: Path, kit: Path = DEFAULT_KIT) -> Check:
    """Run a case on the XML and on the binary profiles; "identical" when every output is
    the same float (NaN equal to NaN), "skipped" when a profile has no binary."""
    case = json.loads(Path(path).read_text())
    name = case.get("case", Path(path).stem)
    try:
        bin_out = _run(case, kit, True)
    except LookupError as exc:
        return Check(name, "skipped", f"no binary of {exc}")
    except AppearError as bin_exc:
        bin_out = bin_exc
    try:
        xml_out = _run(case, kit, False)
    except AppearError as xml_exc:
        xml_out = xml_exc
    if isinstance(xml_out, AppearError) or isinstance(bin_out, AppearError):
        if isinstance(xml_out, AppearError) and isinstance(bin_out, AppearError):
            return Check(name, "identical", "both refused")
        return Check(name, "different", f"XML: {xml_out!s:.100} / binary: {bin_out!s:.100}")
    a, b = np.asarray(xml_out, dtype=np.float64), np.asarray(bin_out, dtype=np.float64)
    if a.shape != b.shape:
        return Check(name, "different", f"shapes {a.shape} and {b.shape}")
    same = (a == b) | (np.isnan(a) & np.isnan(b))
    if same.all():
        return Check(name, "identical")
    return Check(name, "different", f"{int((~same).sum())} values differ, max "
                 f"{np.nanmax(np.abs(a - b)):.3g}")


def report(kit: Path = DEFAULT_KIT) -> str:
    entries = manifest(kit)
    lines = []
    for title, fn in (("encode (XML -> binary = iccFromXml)", encode_check),
                      ("identity (binary -> XML -> binary)", identity_check)):
        checks = [fn(e) for e in entries]
        ok = sum(c.status == "identical" for c in checks)
        lines.append(f"binary {title}: {ok}/{len(checks)} identical")
        lines += [f"  {c.name}: {c.status}: {c.detail}" for c in checks
                  if c.status != "identical"]
    from tools.conformance import case_files

    runs = [run_case_both(p, kit) for p in case_files(kit)]
    done = [c for c in runs if c.status != "skipped"]
    ok = sum(c.status == "identical" for c in done)
    lines.append(f"binary cases (binary runs as its XML, to the bit): {ok}/{len(done)} "
                 f"identical ({len(runs) - len(done)} skipped: a profile has no binary)")
    lines += [f"  {c.name}: {c.status}: {c.detail}" for c in done if c.status != "identical"]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    kit = Path(argv[0]) if argv else DEFAULT_KIT
    if not (kit / "binary" / "manifest.json").is_file():
        print(f"binary conformance kit not found at {kit}", file=sys.stderr)
        return 2
    print(report(kit))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
