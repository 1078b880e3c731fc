"""``python -m data_pipeline.stats DIR``: what a shard folder holds, and whether it is intact.

Prints plans, samples, samples / rooms / doors per plan, boxes per sample and the free / occupied /
unknown shares of the two input channels (``--json``: one JSON object instead). Every shard's sha256 is
checked first: a mismatch, a missing or a damaged file ends with one ``error:`` line naming the shard and
exit code 2. Counts that disagree with the manifest are errors too.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from boxmap import cli
from boxmap.data.shard_manifest import MANIFEST, read_manifest, verify_checksums
from boxmap.data.shards import decode_shard, load_arrays
from boxmap.errors import FormatError


def _summary(values) -> dict:
    v = np.asarray(values, dtype=np.float64)
    if not v.size:
        return {"mean": 0.0, "min": 0, "max": 0}
    return {"mean": float(v.mean()), "min": int(v.min()), "max": int(v.max())}


def shard_stats(folder: str | Path) -> dict:
    """Counts and shares of a shard folder, checksums verified (:class:`FormatError` if not)."""
    folder = Path(folder)
    m = read_manifest(folder)
    n_checked = verify_checksums(folder, m)
    # channel c: counts of -1 (occupied), 0 (unknown), +1 (free)
    shares = np.zeros((2, 3), dtype=np.int64)
    per_plan: dict[int, int] = {}
    room_boxes, door_boxes = [], []
    for s in m["shards"]:
        path = folder / s["file"]
        arrays = load_arrays(path)
        n = len(decode_shard(arrays, float(m["gamma_px"]), path))  # full structural check
        if n != int(s["samples"]):
            raise FormatError(path, f"holds {n} samples, {MANIFEST} says {s['samples']}")
        inp = arrays["input"]
        for c in range(2):
            shares[c] += np.bincount((inp[:, c].astype(np.int16) + 1).ravel(), minlength=3)[:3]
        for pid in arrays["plan_id"].tolist():
            per_plan[pid] = per_plan.get(pid, 0) + 1
        room_boxes.extend(np.diff(arrays["room_offsets"]).tolist())
        door_boxes.extend(np.diff(arrays["door_offsets"]).tolist())
    plans = m.get("plans") or []
    counts = m["counts"]
    if plans and len(plans) != int(counts.get("plans", len(plans))):
        raise FormatError(folder / MANIFEST, f"lists {len(plans)} plans, counts say {counts['plans']}")
    for p in plans:
        if per_plan.get(int(p["plan_id"]), 0) != int(p["samples"]):
            raise FormatError(
                folder / MANIFEST,
                f"plan {p['plan_id']}: {per_plan.get(int(p['plan_id']), 0)} samples in the shards, "
                f"{p['samples']} listed",
            )
    n_plans = len(plans) if plans else len(per_plan)
    samples = int(counts["samples"])
    names = ("free", "occupied", "unknown")
    tot = shares.sum(axis=1, keepdims=True).clip(min=1)
    frac = shares / tot
    return {
        "folder": str(folder),
        "split": m.get("split"),
        "plan_seeds": (m.get("seeds") or {}).get("plan_seeds"),
        "n_rooms": (m.get("generator") or {}).get("n_rooms"),
        "gamma_px": float(m["gamma_px"]),
        "plans": n_plans,
        "samples": samples,
        "shards": int(counts["shards"]),
        "bytes": int(sum((folder / s["file"]).stat().st_size for s in m["shards"])),
        "samples_per_plan": _summary([p["samples"] for p in plans] if plans else list(per_plan.values())),
        "rooms_per_plan": _summary([p["rooms"] for p in plans]),
        "doors_per_plan": _summary([p["doors"] for p in plans]),
        "room_boxes_per_sample": _summary(room_boxes),
        "door_boxes_per_sample": _summary(door_boxes),
        "boxes_per_sample": _summary(np.add(room_boxes, door_boxes)),
        "input_shares": {
            f"channel{c}": {names[j]: float(frac[c, [2, 0, 1][j]]) for j in range(3)} for c in range(2)
        },
        "checksums": {"verified": n_checked, "ok": True},
    }


def format_table(st: dict) -> str:
    seeds = st["plan_seeds"]
    lines = [
        f"shard folder   {st['folder']}",
        f"split          {st['split']}  (plan seeds {seeds[0]}..{seeds[1]}, rooms {st['n_rooms']}, "
        f"gamma {st['gamma_px']:g} px)" if seeds else f"split          {st['split']}",
        f"plans          {st['plans']}",
        f"samples        {st['samples']}",
        f"shards         {st['shards']}  ({st['bytes'] / 1e6:.2f} MB, "
        f"{st['bytes'] / max(st['samples'], 1) / 1e3:.1f} kB/sample)",
        "",
        f"{'':<24}{'mean':>8}{'min':>6}{'max':>6}",
    ]
    for key, label in [
        ("samples_per_plan", "samples per plan"), ("rooms_per_plan", "rooms per plan"),
        ("doors_per_plan", "doors per plan"), ("boxes_per_sample", "boxes per sample"),
        ("room_boxes_per_sample", "  room boxes"), ("door_boxes_per_sample", "  door boxes"),
    ]:
        v = st[key]
        lines.append(f"{label:<24}{v['mean']:>8.2f}{v['min']:>6}{v['max']:>6}")
    lines += ["", f"{'input shares':<24}{'free':>9}{'occupied':>10}{'unknown':>9}"]
    for c, label in ((0, "channel 0 (prior map)"), (1, "channel 1 (scan)")):
        sh = st["input_shares"][f"channel{c}"]
        lines.append(
            f"{label:<24}{100 * sh['free']:>8.1f}%{100 * sh['occupied']:>9.1f}%{100 * sh['unknown']:>8.1f}%"
        )
    n = st["checksums"]["verified"]
    lines += ["", f"checksums      ok ({n} shard{'s' * (n != 1)}, sha256)"]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    p = cli.parser("python -m data_pipeline.stats", "Counts and input shares of a shard folder; checksums.")
    p.add_argument("folder", help="a folder written by python -m data_pipeline.build")
    p.add_argument("--json", action="store_true", help="one JSON object instead of the table")
    args = p.parse_args(argv)
    st = shard_stats(args.folder)
    print(json.dumps(st) if args.json else format_table(st))
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
