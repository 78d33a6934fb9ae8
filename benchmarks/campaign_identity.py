"""Are the campaign's metrics bit-identical to those of another revision?

    python benchmarks/campaign_identity.py --ref 949d4c7          # builds the reference itself
    python benchmarks/campaign_identity.py --ref-dir out/ref-campaign --new-dir out/campaign

With ``--ref REV`` the script checks REV out into a temporary git worktree, installs it into
a venv of its own there, runs its default campaign, then runs this tree's; with
``--ref-dir``/``--new-dir`` it compares two campaign folders made before. It compares every
run's metrics (metrics.json, and the coupling study's runs in campaign.json) and the monitor
study's scores value by value, exactly (==), and prints each difference; exit status 1 if
there is one. Runs present in only one of the two (a controller added since) are listed, not
counted as differences.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def flat(value, prefix: str = "") -> dict:
    """Nested dicts and lists as one level of ``a.b.0`` keys."""
    if isinstance(value, dict):
        return {k: v for key, item in value.items() for k, v in flat(item, f"{prefix}{key}.").items()}
    if isinstance(value, list):
        return {k: v for i, item in enumerate(value) for k, v in flat(item, f"{prefix}{i}.").items()}
    return {prefix.rstrip("."): value}


def compare(ref: Path, new: Path) -> int:
    """Print the differences between two campaign folders; return their number."""
    for folder in (ref, new):
        if not (folder / "metrics.json").is_file():
            raise SystemExit(f"{folder}: no metrics.json (not a finished campaign folder)")
    ref_m = json.loads((ref / "metrics.json").read_text())
    new_m = json.loads((new / "metrics.json").read_text())
    for name, m in (("ref", ref_m), ("new", new_m)):      # the coupling study's runs too
        m.update(json.loads(((ref if name == "ref" else new) / "campaign.json").read_text()).get("coupling", {}))
    only = sorted(set(ref_m) ^ set(new_m))
    if only:
        print(f"runs in one campaign only (not compared): {', '.join(only)}")
    diffs = 0
    common = sorted(set(ref_m) & set(new_m))
    for run in common:
        a, b = flat(ref_m[run]), flat(new_m[run])
        for key in sorted(set(a) | set(b)):
            if a.get(key, "<missing>") != b.get(key, "<missing>"):
                diffs += 1
                print(f"{run}: {key}: {a.get(key, '<missing>')!r} -> {b.get(key, '<missing>')!r}")
    rows = {}
    for name, folder in (("ref", ref), ("new", new)):
        study = json.loads((folder / "campaign.json").read_text())["monitor_study"]
        rows[name] = {(r["settings"]["monitor"], r["settings"]["lambda_X"]): flat(r["score"]) for r in study}
    for key in sorted(set(rows["ref"]) & set(rows["new"])):
        a, b = rows["ref"][key], rows["new"][key]
        for k in sorted(set(a) | set(b)):
            if a.get(k) != b.get(k):
                diffs += 1
                print(f"monitor study {key}: {k}: {a.get(k)!r} -> {b.get(k)!r}")
    n = sum(len(flat(ref_m[r])) for r in common)
    print(f"{len(common)} runs, {n} metric values and {len(rows['new'])} monitor-study rows compared: "
          f"{diffs} difference(s)")
    return diffs


def campaign(tree: Path, python: Path, out: Path) -> None:
    """Run the default campaign of the source tree ``tree`` with ``python`` into ``out``."""
    subprocess.run([str(python), "-m", "ftfc.cli", "campaign", "--out", str(out), "--quiet",
                    "--fmu-dir", str(tree / "build" / "fmus")], cwd=tree, check=False)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ref", help="git revision to compare with (built and run here)")
    ap.add_argument("--ref-dir", type=Path, help="a campaign folder made by the reference")
    ap.add_argument("--new-dir", type=Path, help="a campaign folder made by this tree (default: run it)")
    args = ap.parse_args()
    if (args.ref is None) == (args.ref_dir is None):
        ap.error("give exactly one of --ref and --ref-dir")
    with tempfile.TemporaryDirectory(prefix="ftfc_identity_") as tmp:
        tmp = Path(tmp)
        ref_dir = args.ref_dir
        if args.ref is not None:
            tree = tmp / "ref"
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), args.ref], check=True)
            try:
                subprocess.run([sys.executable, "-m", "venv", str(tree / ".venv")], check=True)
                subprocess.run([str(tree / ".venv/bin/pip"), "install", "-q", "-e", str(tree)], check=True)
                ref_dir = tmp / "ref-campaign"
                campaign(tree, tree / ".venv/bin/python", ref_dir)
            finally:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], check=False)
        new_dir = args.new_dir
        if new_dir is None:
            new_dir = tmp / "new-campaign"
            campaign(ROOT, Path(sys.executable), new_dir)
        sys.exit(1 if compare(ref_dir, new_dir) else 0)


if __name__ == "__main__":
    main()
