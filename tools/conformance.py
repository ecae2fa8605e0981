"""Run the iccMAX conformance kit (``../shared/iccmax-conformance``) and count matches.

Each case file records a chain (profiles, intents, environment variables, a 'pcc'
profile), inputs and the reference CMM's outputs. A case matches when every output value
is within :data:`TOLERANCE` (absolute) of the reference's; NaN matches NaN whatever its
sign; Lab is compared in real L*a*b* units (the reference prints Lab with encoding 3 in
its internal 0..1 form: L/100, (a+128)/255, (b+128)/255).

The kit's named colour cases (``input_space`` ``nmcl``) record no ``names`` field and
every input as 1.0. When a case has no names, :func:`named_inputs` rebuilds them as the
reference runs were made: each colour of the case's named colour profile in the profile's
XML order, at the tints :data:`NAMED_TINTS` (checked against all 80 recorded output rows
of the kit). This is a documented reconstruction of a field missing from the kit
(docs/cmm.md), and the report says which cases used it.

``python -m tools.conformance [KIT]`` (``make conformance``) prints matched /
total per folder, the cases whose inputs were reconstructed, and each mismatch with its
cause.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from appear_cli.errors import AppearError

TOLERANCE = 1e-5

#: Tints of each colour in the kit's named colour runs (see :func:`named_inputs`).
NAMED_TINTS = (0.0, 0.25, 0.5, 0.75, 1.0)

#: Default kit location: ``../shared/iccmax-conformance`` beside the checkout.
DEFAULT_KIT = Path(__file__).resolve().parents[2] / "shared" / "iccmax-conformance"


@dataclass
class CaseResult:
    """Outcome of one case: ``matched`` / ``total`` output rows, the largest error, and
    ``error`` (why it could not run) or ``first_bad`` (index of the first mismatching row);
    ``note`` says how the inputs were obtained when the case file does not record them."""

    name: str
    folder: str
    matched: int
    total: int
    max_error: float = 0.0
    first_bad: int | None = None
    error: str | None = None
    note: str | None = None

    @property
    def ok(self) -> bool:
        return self.error is None and self.matched == self.total


def case_values(rows) -> np.ndarray:
    def conv(v):
        if isinstance(v, str):
            return float(v)
        return float(v)

    return np.array([[conv(v) for v in row] for row in rows], dtype=np.float64).reshape(
        len(rows), -1)


def case_files(kit: Path = DEFAULT_KIT) -> list[Path]:
    """All case files of the kit, sorted."""
    return sorted((Path(kit) / "cases").rglob("*.json"))


def _lab_real(x: np.ndarray) -> np.ndarray:
    from appear_cli.iccmax.pcs import lab_from_internal

    return lab_from_internal(x)


def compare(ours: np.ndarray, ref: np.ndarray, lab_internal: bool = False):
    """(row_ok (N,) bool, max_error) within :data:`TOLERANCE`, NaN equal to NaN."""
    if lab_internal:
        ours, ref = _lab_real(ours), _lab_real(ref)
    both_nan = np.isnan(ours) & np.isnan(ref)
    same_inf = np.isinf(ours) & np.isinf(ref) & (np.sign(ours) == np.sign(ref))
    with np.errstate(invalid="ignore"):
        diff = np.abs(ours - ref)
    good = both_nan | same_inf | (diff <= TOLERANCE)
    finite = np.where(good, 0.0, np.nan_to_num(diff, nan=np.inf))
    return good.all(axis=1), float(finite.max()) if finite.size else 0.0


def named_inputs(case: dict, colour_names: list[str]) -> tuple[list[str], np.ndarray, str | None]:
    """(names, tints, note) of a named colour case (``input_space`` ``nmcl``).

    With a ``names`` field, its names and the recorded tints (``note`` None). Without one
    (the kit's four Named cases, whose inputs are all 1.0) the inputs are rebuilt: every
    colour of the profile (``colour_names``, in the profile's XML order, tint-zero entry
    excluded) at each tint of :data:`NAMED_TINTS`, colour by colour. The reconstruction is
    refused (AppearError) unless the case has exactly that many rows, all recorded as 1.0.
    """
    tints = case_values(case["inputs"])
    if tints.shape[1] != 1:
        raise AppearError(f"named colour inputs have {tints.shape[1]} values a row, not one tint")
    if "names" in case:
        names = [str(n) for n in case["names"]]
        if len(names) != len(tints):
            raise AppearError(f"{len(names)} names for {len(tints)} input rows")
        return names, tints[:, 0], None
    steps = len(NAMED_TINTS)
    if len(tints) != steps * len(colour_names) or not np.all(tints == 1.0):
        raise AppearError(
            f"the case file records no colour names and its {len(tints)} inputs are not the "
            f"kit's placeholder of {steps} x {len(colour_names)} colours, all 1.0, so they "
            "cannot be rebuilt")
    names = [n for n in colour_names for _ in NAMED_TINTS]
    rebuilt = np.array([t for _ in colour_names for t in NAMED_TINTS])
    note = (f"inputs rebuilt (the kit records no names): {len(colour_names)} colours of the "
            f"profile in XML order x tints {', '.join(f'{t:g}' for t in NAMED_TINTS)}")
    return names, rebuilt, note


def run_case(path: Path, kit: Path = DEFAULT_KIT) -> CaseResult:
    """Run one case file against our CMM."""
    from appear_cli.iccmax.cmm import Chain, Link

    path = Path(path)
    case = json.loads(path.read_text())
    rel = path.relative_to(Path(kit) / "cases")
    folder = rel.parts[0]
    name = case.get("case", str(rel.with_suffix("")))
    ref = case_values(case["outputs"])
    total = len(ref)
    profiles = Path(kit) / "profiles"
    note = None
    try:
        links = []
        for item in case["chain"]:
            prof = profiles / item["profile"]
            if not prof.exists():
                raise AppearError(f"profile {item['profile']} is absent from the kit")
            pcc = profiles / item["pcc"] if item.get("pcc") else None
            links.append(Link(prof, int(item["intent"]),
                              {k: float(v) for k, v in item.get("env", {}).items()}, pcc))
        chain = Chain(links, src_space=case["input_space"])
        if case["input_space"] == "nmcl":
            colours = [n for n in (getattr(chain.xforms[0], "colours", None) or {}) if n]
            names, tints, note = named_inputs(case, colours)
            ours = chain.run_named(names, tints, case["output_encoding"])
        else:
            inputs = case_values(case["inputs"])
            ours = chain.run(inputs, case["input_encoding"], case["output_encoding"],
                             input_space=case["input_space"])
    except AppearError as exc:
        return CaseResult(name, folder, 0, total, error=str(exc), note=note)
    if ours.shape != ref.shape:
        return CaseResult(name, folder, 0, total, note=note,
                          error=f"output shape {ours.shape}, reference {ref.shape}")
    # PCS Lab with encoding 3 is printed in the internal 0..1 form; device Lab (the data
    # space of a Lab profile used as output) is printed as it is
    lab_internal = chain.dst_space == "Lab " and case["output_encoding"] == "icEncodeFloat"
    rows, max_err = compare(ours, ref, lab_internal)
    bad = np.flatnonzero(~rows)
    return CaseResult(name, folder, int(rows.sum()), total, max_err,
                      int(bad[0]) if bad.size else None, note=note)


def run_all(kit: Path = DEFAULT_KIT) -> list[CaseResult]:
    return [run_case(p, kit) for p in case_files(kit)]


def summary(results: list[CaseResult]) -> dict[str, tuple[int, int, int, int]]:
    """folder -> (cases matched, cases, rows matched, rows)."""
    out: dict[str, list[int]] = {}
    for r in results:
        s = out.setdefault(r.folder, [0, 0, 0, 0])
        s[0] += r.ok
        s[1] += 1
        s[2] += r.matched
        s[3] += r.total
    return {k: tuple(v) for k, v in sorted(out.items())}


def report(results: list[CaseResult]) -> str:
    lines = [f"{'folder':<10} {'cases':>9} {'points':>13}"]
    tot = [0, 0, 0, 0]
    for folder, (cm, ct, pm, pt) in summary(results).items():
        lines.append(f"{folder:<10} {cm:>4} / {ct:<4} {pm:>6} / {pt:<6}")
        tot = [a + b for a, b in zip(tot, (cm, ct, pm, pt))]
    lines.append(f"{'total':<10} {tot[0]:>4} / {tot[1]:<4} {tot[2]:>6} / {tot[3]:<6}")
    noted = [r for r in results if r.note]
    if noted:
        lines.append("")
        lines.append("reconstructed inputs (documented in docs/cmm.md):")
        for r in noted:
            lines.append(f"  {r.name}: {r.note}")
    bad = [r for r in results if not r.ok]
    if bad:
        lines.append("")
        lines.append("mismatches:")
        for r in bad:
            if r.error:
                lines.append(f"  {r.name}: not run: {r.error}")
            else:
                lines.append(f"  {r.name}: {r.matched}/{r.total} rows, max error "
                             f"{r.max_error:.3g}, first bad row {r.first_bad}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    kit = Path(argv[0]) if argv else DEFAULT_KIT
    if not (kit / "cases").is_dir():
        print(f"conformance kit not found at {kit}", file=sys.stderr)
        return 2
    print(report(run_all(kit)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
