"""Checks the files of dist/ (scripts/build_dist.sh): the wheel is tagged manylinux_2_17
(or manylinux2014) or lower, and no GLIBC symbol version that the wheel's extension
module or the ``dpcrane`` binary needs is newer than 2.17 (``objdump -T``).

    python scripts/check_dist.py dist        # exit 0 when both hold, 1 with the reasons
"""

from __future__ import annotations

import re
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path
from typing import List, Tuple

OLDEST = (2, 17)


def glibc_versions(binary: Path) -> List[Tuple[int, ...]]:
    """The GLIBC_x.y versions of the dynamic symbols ``binary`` needs (undefined ones)."""
    out = subprocess.run(["objdump", "-T", str(binary)], capture_output=True, text=True,
                         check=True).stdout
    found = set()
    for line in out.splitlines():
        if "*UND*" not in line:
            continue
        m = re.search(r"GLIBC_(\d+(?:\.\d+)+)", line)
        if m:
            found.add(tuple(int(x) for x in m.group(1).split(".")))
    return sorted(found)


def wheel_tags(wheel: Path) -> List[str]:
    with zipfile.ZipFile(wheel) as z:
        name = next(n for n in z.namelist() if n.endswith(".dist-info/WHEEL"))
        return [line.split(":", 1)[1].strip() for line in z.read(name).decode().splitlines()
                if line.startswith("Tag:")]


def platform_ok(tag: str) -> bool:
    plat = tag.split("-")[-1]
    if plat == "manylinux2014_x86_64":
        return True
    m = re.fullmatch(r"manylinux_(\d+)_(\d+)_x86_64", plat)
    return bool(m) and (int(m.group(1)), int(m.group(2))) <= OLDEST


def main(dist: Path) -> int:
    problems: List[str] = []
    wheels = sorted(dist.glob("dpcrane-*.whl"))
    binary = dist / "dpcrane"
    if len(wheels) != 1:
        problems.append(f"{dist}: {len(wheels)} dpcrane wheels, expected 1")
    if not binary.is_file():
        problems.append(f"{binary}: missing")
    with tempfile.TemporaryDirectory() as tmp:
        checked: List[Path] = [binary] if binary.is_file() else []
        for wheel in wheels:
            tags = wheel_tags(wheel)
            print(f"{wheel.name}: tags {' '.join(tags)}")
            if not tags or not all(platform_ok(t) for t in tags):
                problems.append(f"{wheel.name}: tag {tags} is not manylinux_2_17 or lower")
            with zipfile.ZipFile(wheel) as z:
                for n in z.namelist():
                    if n.endswith(".so"):
                        checked.append(Path(z.extract(n, tmp)))
        for b in checked:
            versions = glibc_versions(b)
            newest = versions[-1] if versions else ()
            print(f"{b.name}: newest GLIBC symbol version {'.'.join(map(str, newest)) or '-'}")
            if newest > OLDEST:
                problems.append(f"{b.name}: needs GLIBC_{'.'.join(map(str, newest))} "
                                f"(newer than {'.'.join(map(str, OLDEST))})")
    for p in problems:
        print(p, file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1] if len(sys.argv) > 1 else "dist")))
