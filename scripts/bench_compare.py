#!/usr/bin/env python3
"""Compares the criterion benches of two commits, measured in the same run.

    python3 scripts/bench_compare.py OLD NEW [--rounds 5] [--benches plan,kernels,simulate,sweep]

OLD and NEW are anything `git rev-parse` takes (commits, branches, tags). Each is exported
with `git archive` into DIR/<commit>/src (DIR: `--dir`, default target/bench-compare) and
its benches are built there with `cargo bench --no-run` into their own target directory
DIR/<commit>/target, with the profile the commit's Cargo.toml sets (bench inherits
release; environment overrides such as CARGO_PROFILE_RELEASE_LTO pass through, so leave
them unset for a real comparison). A new target directory starts as a copy of one that
DIR already has (the dependencies are not compiled again; cargo rebuilds the rest). A
second run reuses both trees and target directories.

Then, for each of `--rounds` rounds and each bench target, the OLD binary runs and right
after it the NEW one (A B A B ...), so that both see the same machine load. Every run has
its own criterion output directory (CRITERION_HOME); `DPCRANE_BENCH_QUICK=1` in the
environment selects the benches' short profile. The report gives, per benchmark, the
median over rounds of criterion's median time for OLD and NEW and of the per-round ratio
NEW/OLD, with the lowest and highest per-round ratio. A ratio below 1 means NEW is faster.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
from pathlib import Path
from typing import Dict, List, NoReturn

REPO = Path(__file__).resolve().parents[1]
DEFAULT_BENCHES = ["plan", "kernels", "simulate", "sweep"]


def fail(message: str) -> NoReturn:
    """One line on stderr and exit 2 (bad arguments or a repository that lacks a bench)."""
    print(f"bench_compare: {message}", file=sys.stderr)
    sys.exit(2)


def run(cmd: List[str], **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, check=True, **kw)


def resolve(rev: str) -> str:
    p = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--verify", f"{rev}^{{commit}}"],
                       capture_output=True, text=True)
    if p.returncode != 0:
        fail(f"{rev!r} is not a commit of {REPO}")
    return p.stdout.strip()


def export(commit: str, base: Path) -> Path:
    """The commit's tree in base/src (written once; a finished export is marked)."""
    src = base / "src"
    done = base / "exported"
    if not done.is_file():
        if src.exists():
            shutil.rmtree(src)
        src.mkdir(parents=True)
        archive = subprocess.Popen(["git", "-C", str(REPO), "archive", commit],
                                   stdout=subprocess.PIPE)
        run(["tar", "-x", "-C", str(src)], stdin=archive.stdout)
        if archive.wait() != 0:
            fail(f"git archive {commit} failed")
        # git archive stamps every file with the commit's time. Cargo decides freshness by
        # modification times and hashes workspace crates by their relative path, so in a
        # target directory seeded from another commit an older stamp would pass the other
        # commit's build of the same crate as fresh. Stamped now, they are newer than any
        # artifact there and are compiled.
        for f in src.rglob("*"):
            os.utime(f, follow_symlinks=False)
        done.write_text(commit + "\n")
    return src


def seed_target(root: Path, target: Path) -> None:
    """Starts a new target directory as a copy of another commit's under `root`, so that
    the registry dependencies (same sources, same profile) are not compiled again; cargo
    rebuilds whatever differs, the workspace's own crates at least."""
    if target.exists():
        return
    others = sorted(p for p in root.glob("*/target") if p.is_dir())
    if others:
        print(f"== seeding {target} from {others[0]}", file=sys.stderr, flush=True)
        run(["cp", "-a", "--reflink=auto", str(others[0]), str(target)])


def build(src: Path, target: Path, benches: List[str]) -> Dict[str, Path]:
    """Builds the named bench targets; returns {bench name: executable}."""
    cmd = ["cargo", "bench", "--no-run", "--message-format=json-render-diagnostics"]
    for b in benches:
        cmd += ["--bench", b]
    env = dict(os.environ, CARGO_TARGET_DIR=str(target))
    p = run(cmd, cwd=src, env=env, stdout=subprocess.PIPE, text=True)
    exes = {}
    for line in p.stdout.splitlines():
        msg = json.loads(line)
        if msg.get("reason") == "compiler-artifact" and msg.get("executable") \
                and "bench" in msg["target"]["kind"]:
            exes[msg["target"]["name"]] = Path(msg["executable"])
    missing = [b for b in benches if b not in exes]
    if missing:
        fail(f"{src} has no bench target {missing}")
    return exes


def medians(home: Path) -> Dict[str, float]:
    """{benchmark id: criterion's median estimate, ns} of one run's output directory."""
    out = {}
    for meta in home.glob("**/new/benchmark.json"):
        full_id = json.loads(meta.read_text())["full_id"]
        est = json.loads((meta.parent / "estimates.json").read_text())
        out[full_id] = est["median"]["point_estimate"]
    return out


def fmt_ns(ns: float) -> str:
    for unit, scale in (("s", 1e9), ("ms", 1e6), ("µs", 1e3)):
        if ns >= scale:
            return f"{ns / scale:.3f} {unit}"
    return f"{ns:.1f} ns"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--rounds", type=int, default=5, help="A B rounds (default 5)")
    ap.add_argument("--benches", default=",".join(DEFAULT_BENCHES),
                    help="bench targets, comma-separated (default %(default)s)")
    ap.add_argument("--dir", type=Path, default=REPO / "target" / "bench-compare",
                    help="where the trees, target directories and results go")
    args = ap.parse_args()
    if args.rounds < 1:
        fail(f"--rounds = {args.rounds}: must be at least 1")
    benches = [b for b in args.benches.split(",") if b]
    sides = {"old": resolve(args.old), "new": resolve(args.new)}
    exes = {}
    for side, commit in sides.items():
        base = args.dir / commit
        print(f"== building {side} {commit[:12]} in {base}", file=sys.stderr, flush=True)
        src = export(commit, base)
        target = base / "target"
        seed_target(args.dir, target)
        exes[side] = (src, build(src, target, benches))

    results = args.dir / "results" / f"{sides['old'][:12]}-{sides['new'][:12]}"
    if results.exists():
        shutil.rmtree(results)
    per_round: Dict[str, Dict[str, List[float]]] = {"old": {}, "new": {}}
    for r in range(1, args.rounds + 1):
        for b in benches:
            for side in ("old", "new"):
                src, by_name = exes[side]
                home = results / f"round{r}" / side / b
                print(f"== round {r}/{args.rounds}: {b} {side}", file=sys.stderr, flush=True)
                env = dict(os.environ, CRITERION_HOME=str(home))
                run([str(by_name[b]), "--bench"], cwd=src, env=env,
                    stdout=subprocess.DEVNULL)
                for bid, ns in medians(home).items():
                    per_round[side].setdefault(bid, []).append(ns)

    common = sorted(set(per_round["old"]) & set(per_round["new"]))
    only = sorted(set(per_round["old"]) ^ set(per_round["new"]))
    load = os.getloadavg()
    print(f"# NEW {args.new} ({sides['new'][:12]}) / OLD {args.old} ({sides['old'][:12]}), "
          f"{args.rounds} alternated rounds, quick profile: "
          f"{os.environ.get('DPCRANE_BENCH_QUICK') == '1'}, load average at the end "
          f"{load[0]:.1f} {load[1]:.1f} {load[2]:.1f}")
    print(f"{'benchmark':<48} {'old median':>12} {'new median':>12} {'new/old':>8} "
          f"{'range':>15}")
    for bid in common:
        old, new = per_round["old"][bid], per_round["new"][bid]
        ratios = [n / o for o, n in zip(old, new)]
        print(f"{bid:<48} {fmt_ns(statistics.median(old)):>12} "
              f"{fmt_ns(statistics.median(new)):>12} {statistics.median(ratios):>8.3f} "
              f"{min(ratios):>7.3f}–{max(ratios):<7.3f}")
    for bid in only:
        side = "old" if bid in per_round["old"] else "new"
        print(f"{bid:<48} only in {side}")


if __name__ == "__main__":
    main()
