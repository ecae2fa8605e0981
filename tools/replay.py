"""Replay the reference's ``-debugcalc`` traces with our engine, and check the invalid profiles.

``python -m tools.replay [KIT]`` prints, for the conformance kit (default
``../shared/iccmax-conformance``): traces reproduced / total, operation lines matched / total,
and invalid calculator profiles refused / total. ``make conformance`` runs it after the cases.

A trace holds, per pixel, one block per calculator element applied, with nested blocks
for sub-calculators. The input of a top-level block is read back from its own ``in``
operations (channels a function never reads do not influence it), the element is the
top-level calculator of the chain's profiles whose trace matches, and the blocks are then
compared operation by operation.
"""

from __future__ import annotations

import gzip
import json
import math
import re
from functools import lru_cache
from pathlib import Path

import numpy as np

_OP = re.compile(r"^;(?: (Start:|End:))?\s*(\S+)    (.*)$")


def parse_trace_lines(lines) -> list[list[tuple]]:
    """Top-level calculator blocks: each a list of entries.

    Entries: ("begin",), ("end",), ("op", prefix, desc, values[str]).
    """
    blocks = []
    level = 0
    cur = None
    for raw in lines:
        line = raw.rstrip("\n")
        if line.startswith("; Begin Calc Apply"):
            if level == 0:
                cur = []
            cur.append(("begin",))
            level += 1
            continue
        if line.startswith("; End Calculator Apply"):
            if level == 0:
                continue
            cur.append(("end",))
            level -= 1
            if level == 0:
                blocks.append(cur)
                cur = None
            continue
        if level == 0 or line.strip() == ";":
            continue
        m = _OP.match(line)
        if m:
            cur.append(("op", m.group(1) or "", m.group(2), m.group(3).split()))
    return blocks


def read_trace(path: Path) -> list[list[tuple]]:
    with gzip.open(path, "rt", encoding="utf-8", errors="replace") as fh:
        return parse_trace_lines(fh)


_DESC = re.compile(r"^in(?:\[(\d+)(?:,(\d+))?\])?$")


def block_inputs(block, n_in: int):
    """Input vector of a top-level block from its own (not nested) ``in`` operations."""
    x = np.zeros(n_in, dtype=np.float32)
    level = 0
    for e in block:
        if e[0] == "begin":
            level += 1
        elif e[0] == "end":
            level -= 1
        elif level == 1:
            m = _DESC.match(e[2])
            if m:
                first = int(m.group(1) or 0)
                count = int(m.group(2) or 1)
                if first + count > n_in:
                    return None
                vals = e[3][len(e[3]) - count:]
                x[first:first + count] = [float(v) for v in vals]
    return x


def close(a: str, b: str, rtol: float, atol: float) -> bool:
    if a == b:
        return True
    fa, fb = float(a), float(b)
    if math.isnan(fa) and math.isnan(fb):
        return True
    if math.isinf(fa) or math.isinf(fb):
        return fa == fb
    return abs(fa - fb) <= atol + rtol * max(abs(fa), abs(fb))


def compare_blocks(ref, ours, rtol: float = 1e-5, atol: float = 1e-6):
    """(number of operation lines matched, first mismatch description or None)."""
    if len(ref) != len(ours):
        n = min(len(ref), len(ours))
    else:
        n = len(ref)
    matched = 0
    for i in range(n):
        r, o = ref[i], ours[i]
        if r[0] != o[0] or (r[0] == "op" and (r[1] != o[1] or r[2] != o[2] or len(r[3]) != len(o[3]))):
            return matched, f"entry {i}: reference {r} ours {o}"
        if r[0] == "op":
            for a, b in zip(r[3], o[3]):
                if not close(a, b, rtol, atol):
                    return matched, f"entry {i} ({r[2]}): reference {r[3]} ours {o[3]}"
            matched += 1
    if len(ref) != len(ours):
        return matched, f"length differs: reference {len(ref)} entries, ours {len(ours)}"
    return matched, None


@lru_cache(maxsize=None)
def calculators_of(profile: Path):
    """Top-level calculator elements of every multiProcessElementType tag of a profile."""
    from appear_cli.iccmax.mpe import CalculatorElement, parse_mpe
    from appear_cli.iccmax.xmlsafe import parse_xml_file

    root = parse_xml_file(profile)
    found = []
    for tag in root.iter("multiProcessElementType"):
        sig = tag.findtext("TagSignature") or "?"
        chain = parse_mpe(tag, profile.parent)
        for k, e in enumerate(chain.elements):
            if isinstance(e, CalculatorElement):
                found.append((f"{profile.name}:{sig}[{k}]", e))
    return tuple(found)


def replay(trace_json: Path, profiles_dir: Path, rtol=1e-5, atol=1e-6):
    """Replay one trace; returns (ops matched, ops total, list of failures)."""
    from appear_cli.iccmax.calc.trace import trace

    meta = json.loads(trace_json.read_text())
    blocks = read_trace(trace_json.with_name(trace_json.name[:-5] + ".txt.gz"))
    cands = []
    for link in meta["chain"]:
        cands.extend(calculators_of(profiles_dir / link["profile"]))
    env = {}
    for link in meta["chain"]:
        env.update(link.get("env", {}))
    total = sum(1 for b in blocks for e in b if e[0] == "op")
    matched = 0
    failures = []
    last = None
    for bi, block in enumerate(blocks):
        order = ([last] if last is not None else []) + [c for c in cands if c is not last]
        best = (-1, "no calculator element of the chain fits", None)
        for cand in order:
            name, elem = cand
            x = block_inputs(block, elem.n_in)
            if x is None:
                continue
            ours = parse_trace_lines(trace(elem, x[None, :], env))
            if len(ours) != 1:
                continue
            m, err = compare_blocks(block, ours[0], rtol, atol)
            if err is None:
                best = (m, None, cand)
                break
            if m > best[0]:
                best = (m, f"{name}: {err}", cand)
        matched += max(best[0], 0)
        if best[1] is not None:
            failures.append(f"block {bi}: {best[1]}")
        else:
            last = best[2]
    return matched, total, failures


def invalid_profile_errors(path: Path) -> list[str]:
    """The errors our reader gives for every multiProcessElementType tag of ``path`` (empty: accepted)."""
    from appear_cli.errors import AppearError
    from appear_cli.iccmax.mpe import parse_mpe
    from appear_cli.iccmax.xmlsafe import parse_xml_file

    root = parse_xml_file(path)
    msgs = []
    for tag in root.iter("multiProcessElementType"):
        try:
            parse_mpe(tag, path.parent)
        except AppearError as exc:
            msgs.append(str(exc))
    return msgs


def report(kit: Path, stream=None) -> bool:
    """Print the trace and invalid-profile figures for ``kit``; True when everything matched."""
    import sys

    out = stream if stream is not None else sys.stdout
    traces = sorted((kit / "traces").glob("*.json"))
    ok_traces = ops_matched = ops_total = 0
    for t in traces:
        m, n, failures = replay(t, kit / "profiles")
        ops_matched += m
        ops_total += n
        if not failures and m == n:
            ok_traces += 1
        else:
            out.write(f"  trace mismatch {t.stem}: {failures[:1]}\n")
    invalid = sorted((kit / "profiles" / "CalcTest" / "invalid").glob("*.xml"))
    refused = 0
    for p in invalid:
        if invalid_profile_errors(p):
            refused += 1
        else:
            out.write(f"  invalid profile accepted: {p.name}\n")
    out.write(f"traces              {ok_traces}/{len(traces)} reproduced op by op "
              f"({ops_matched}/{ops_total} operation lines)\n")
    out.write(f"invalid profiles    {refused}/{len(invalid)} refused\n")
    return ok_traces == len(traces) and refused == len(invalid) and ops_matched == ops_total


def main(argv=None) -> int:
    import sys

    args = sys.argv[1:] if argv is None else argv
    from tools.conformance import DEFAULT_KIT

    kit = Path(args[0]) if args else DEFAULT_KIT
    if not kit.is_dir():
        sys.stderr.write(f"conformance kit not found: {kit}\n")
        return 2
    return 0 if report(kit) else 1


if __name__ == "__main__":
    raise SystemExit(main())
