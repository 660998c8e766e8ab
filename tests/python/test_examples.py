"""Examples as tests: every script in examples/, the cheap Rust examples, and the code
blocks of README.md, crates/dpcrane-py/README.md, docs/paper.md, docs/guide.md and
docs/cli.md (``READMES``) run here, with their output in a
temporary directory, so that none of them can rot unnoticed.

README blocks (see :func:`readme_blocks`):

* ```` ```python ```` blocks run as scripts (cwd: a temporary directory, Agg backend).
* ```` ```sh ```` blocks: the lines that run dpcrane itself run (``cargo run --release -p
  dpcrane-cli -- ARGS`` as the built ``target/release/dpcrane ARGS``, ``cargo run
  --release -p dpcrane-core --example NAME`` as the built example); set-up lines
  (installs, venvs, ``bash scripts/test.sh`` itself) are not run.
* ```` ```console ```` blocks: every ``$ command`` runs in bash with the built ``dpcrane``
  first on ``PATH``, must exit 0, and must print what the README shows (stdout and stderr
  together; the throughput figures of ``dpcrane sweep``'s summary line, which change from
  run to run, are compared as ``<s>, <n> points/s``).
* A block opts out with the comment ``<!-- no-test -->`` on the line just before its
  opening fence (for text that is meant to be read, not run).

Golden sweeps (:func:`test_golden_sweep`): docs/cli.md's 10,000-point sweep and small
sweeps with ``--simulate`` (all three controllers) and ``--method optimal`` write CSV files
whose SHA-256 is in ``tests/golden/sweeps.txt`` (first written from commit 607c308);
``DPCRANE_GOLDEN_WRITE=1`` rewrites the digests, which is only for changes meant to alter
results.
"""

from __future__ import annotations

import hashlib
import os
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Tuple

import pytest

from conftest import CLI, REPO

CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")
EXAMPLES = REPO / "examples"
RUST_EXAMPLES = CLI.parent / "examples"
OPT_OUT = "<!-- no-test -->"
READMES = [REPO / "README.md", REPO / "crates" / "dpcrane-py" / "README.md",
           REPO / "docs" / "paper.md", REPO / "docs" / "guide.md", REPO / "docs" / "cli.md"]

#: Arguments of each example script, with ``{out}`` for the test's temporary directory.
#: Every script in examples/ must be listed (test_every_example_is_listed), so that a new
#: example is run too and never writes into the repository during the tests.
EXAMPLE_ARGS = {
    "paper_figures.py": ["{out}"],
    "two_obstacles.py": ["{out}/two_obstacles.png"],
    "animations.py": ["{out}", "--fps", "4", "--speed", "4", "--dpi", "40"],
    "external_simulator.py": ["--controller", "pd"],
}

#: What each example must leave in ``{out}`` (file names), when it writes files.
EXAMPLE_OUTPUTS = {
    "paper_figures.py": ["figure2.png", "figure3.png", "figure4.png", "figure5.png"],
    "two_obstacles.py": ["two_obstacles.png"],
    "animations.py": ["paper_move.gif", "two_obstacles.gif"],
}

#: Rust examples of dpcrane-core that are cheap enough to run in the suite (the timing
#: examples are benchmarks and only built, by clippy --all-targets and cargo test).
RUST_RUN = ["paper_plan", "paper_sim", "optimal_plan"]
#: Arguments of the Rust examples run (optimal_plan times 21 plans by default; one
#: co-optimized plan shows that it runs).
RUST_ARGS = {"optimal_plan": ["1"]}


def _env() -> dict:
    env = dict(os.environ, MPLBACKEND="Agg")
    env.pop("DISPLAY", None)
    env["PATH"] = f"{CLI.parent}{os.pathsep}{env.get('PATH', '')}"
    return env


def _need(binary: Path) -> None:
    """Skips without a built binary, except in CI (scripts/test.sh builds them all)."""
    if not binary.is_file():
        if CI:
            pytest.fail(f"{binary} is not built (cargo test --workspace --release builds it)")
        pytest.skip(f"{binary} not built")


def test_every_example_is_listed():
    scripts = sorted(p.name for p in EXAMPLES.glob("*.py"))
    assert scripts, "no examples found"
    missing = [s for s in scripts if s not in EXAMPLE_ARGS]
    assert not missing, f"add {missing} to EXAMPLE_ARGS in {Path(__file__).name}"


@pytest.mark.parametrize("name", sorted(EXAMPLE_ARGS))
def test_example_runs(name, tmp_path):
    script = EXAMPLES / name
    if not script.is_file():
        pytest.skip(f"{script} is not in this tree")
    if name in EXAMPLE_OUTPUTS:
        pytest.importorskip("matplotlib")
    args = [a.format(out=tmp_path) for a in EXAMPLE_ARGS[name]]
    p = subprocess.run([sys.executable, str(script), *args], cwd=tmp_path, env=_env(),
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr
    for f in EXAMPLE_OUTPUTS.get(name, []):
        data = (tmp_path / f).read_bytes()
        assert len(data) > 1000, f
        assert data[:4] in (b"\x89PNG", b"GIF8"), f


@pytest.mark.parametrize("name", RUST_RUN)
def test_rust_example_runs(name):
    binary = RUST_EXAMPLES / name
    _need(binary)
    p = subprocess.run([str(binary), *RUST_ARGS.get(name, [])], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip(), f"{name} printed nothing"


@dataclass
class Block:
    readme: Path
    line: int  # 1-based line of the opening fence
    lang: str
    text: str

    @property
    def id(self) -> str:
        return f"{self.readme.relative_to(REPO)}:{self.line}:{self.lang}"


def readme_blocks(path: Path) -> List[Block]:
    """The fenced code blocks of a Markdown file that are not opted out."""
    lines = path.read_text(encoding="utf-8").splitlines()
    blocks, i = [], 0
    while i < len(lines):
        m = re.match(r"^```(\w*)\s*$", lines[i])
        if not m:
            i += 1
            continue
        start, lang = i, m.group(1)
        j = i + 1
        while j < len(lines) and not lines[j].startswith("```"):
            j += 1
        opted_out = start > 0 and lines[start - 1].strip() == OPT_OUT
        if not opted_out:
            blocks.append(Block(path, start + 1, lang, "\n".join(lines[start + 1:j]) + "\n"))
        i = j + 1
    return blocks


ALL_BLOCKS = [b for r in READMES if r.is_file() for b in readme_blocks(r)]


def _by_lang(*langs: str) -> List[Block]:
    return [b for b in ALL_BLOCKS if b.lang in langs]


def test_readme_has_runnable_blocks():
    # The extraction itself: the main README has Python, sh and console blocks.
    langs = {b.lang for b in ALL_BLOCKS if b.readme == READMES[0]}
    assert {"python", "sh", "console"} <= langs, langs


def test_opt_out_marker(tmp_path):
    md = tmp_path / "x.md"
    md.write_text("a\n```python\nprint(1)\n```\n" + OPT_OUT + "\n```python\nraise SystemExit(1)\n```\n")
    blocks = readme_blocks(md)
    assert [(b.line, b.text) for b in blocks] == [(2, "print(1)\n")]


@pytest.mark.parametrize("block", _by_lang("python"), ids=lambda b: b.id)
def test_readme_python_block(block, tmp_path):
    pytest.importorskip("pandas")
    if "dpcrane.plot" in block.text:
        pytest.importorskip("matplotlib")
    script = tmp_path / "block.py"
    script.write_text(block.text, encoding="utf-8")
    p = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=_env(),
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, f"{block.id}\n{block.text}\n{p.stdout}{p.stderr}"


@pytest.mark.parametrize("block", _by_lang("toml"), ids=lambda b: b.id)
def test_readme_toml_block_plans_on_its_own(block):
    # A scenario block is a whole scenario file: the rest is the paper's, field by field.
    import dpcrane

    s = dpcrane.Scenario.from_toml(block.text)
    s.validate()
    p = dpcrane.plan(s)
    assert 0 < p.transport_time < s.search.upper, block.id


def sh_commands(block: Block) -> List[List[str]]:
    """The lines of a ```sh block that run dpcrane, as argument lists of built binaries;
    other lines (installs, venvs, the test script) are set-up and not run."""
    out = []
    for raw in block.text.splitlines():
        line = raw.split("  #")[0].split(" # ")[0].strip()
        m = re.match(r"^cargo run --release -p dpcrane-cli --\s*(.*)$", line)
        if m:
            out.append([str(CLI), *m.group(1).split()])
            continue
        m = re.match(r"^cargo run --release -p dpcrane-core --example (\w+)\s*(.*)$", line)
        if m:
            out.append([str(RUST_EXAMPLES / m.group(1)), *m.group(2).split()])
            continue
        m = re.match(r"^dpcrane(\s.*)?$", line)
        if m:
            out.append([str(CLI), *shlex.split(m.group(1) or "")])
    return out


def test_sh_command_extraction():
    b = Block(REPO, 1, "sh", "cargo run --release -p dpcrane-cli -- plan   # the paper's\n"
                             "bash scripts/test.sh   # every test\n"
                             "cargo run --release -p dpcrane-core --example optimal_plan\n")
    assert sh_commands(b) == [[str(CLI), "plan"], [str(RUST_EXAMPLES / "optimal_plan")]]


SH_BLOCKS = [b for b in _by_lang("sh") if sh_commands(b)]


@pytest.mark.parametrize("block", SH_BLOCKS, ids=lambda b: b.id)
def test_readme_sh_block(block, tmp_path):
    for cmd in sh_commands(block):
        _need(Path(cmd[0]))
        p = subprocess.run(cmd, cwd=tmp_path, env=_env(), capture_output=True, text=True,
                           timeout=300)
        assert p.returncode == 0, f"{block.id}: {' '.join(cmd)}\n{p.stdout}{p.stderr}"
        assert p.stdout.strip(), f"{block.id}: {' '.join(cmd)} printed nothing"


#: Figures of a sweep's summary line that differ from run to run.
_TIMING = re.compile(r"\b[0-9.]+ s, [0-9]+ points/s\b")


def console_steps(block: Block) -> List[tuple]:
    """``[(command, expected output)]`` of a ```console block."""
    steps: List[tuple] = []
    for line in block.text.splitlines():
        if line.startswith("$ "):
            steps.append((line[2:], []))
        elif steps:
            steps[-1][1].append(line)
    return [(c, "\n".join(o)) for c, o in steps]


def _normal(text: str) -> str:
    text = _TIMING.sub("<s>, <n> points/s", text)
    return "\n".join(line.rstrip() for line in text.strip().splitlines())


@pytest.mark.parametrize("block", _by_lang("console"), ids=lambda b: b.id)
def test_readme_console_block(block, tmp_path):
    _need(CLI)
    steps = console_steps(block)
    assert steps, f"{block.id}: no `$ ` command"
    for cmd, want in steps:
        # `time` is the shell's keyword; its report is not part of the README's output.
        run = cmd[len("time "):] if cmd.startswith("time ") else cmd
        p = subprocess.run(["bash", "-c", run], cwd=tmp_path, env=_env(),
                           capture_output=True, text=True, timeout=300)
        assert p.returncode == 0, f"{block.id}: $ {cmd}\n{p.stdout}{p.stderr}"
        got = p.stdout + p.stderr
        assert _normal(got) == _normal(want), f"{block.id}: $ {cmd}\n--- got\n{got}\n--- README\n{want}"


def test_docs_gifs_are_small_animations():
    """The README's animations (python examples/animations.py) stay small."""
    gifs = sorted((REPO / "docs" / "figures").glob("*.gif"))
    assert [g.name for g in gifs] == ["paper_move.gif", "two_obstacles.gif"]
    pil = pytest.importorskip("PIL.Image")
    for g in gifs:
        assert g.stat().st_size < 2_000_000, g.name
        with pil.open(g) as im:
            assert im.format == "GIF" and im.n_frames > 50, g.name


GOLDEN_SWEEPS = REPO / "tests" / "golden" / "sweeps.txt"


def golden_sweeps() -> Dict[str, Tuple[str, List[str]]]:
    """``{name: (sha256, dpcrane arguments)}`` of ``tests/golden/sweeps.txt``."""
    out = {}
    for line in GOLDEN_SWEEPS.read_text(encoding="utf-8").splitlines():
        if line and not line.startswith("#"):
            name, digest, *args = line.split()
            out[name] = (digest, args)
    return out


def test_golden_sweeps_include_the_readme_sweep():
    # The pinned 10k sweep is the one docs/cli.md shows (its summary line is compared by
    # test_readme_console_block).
    _, args = golden_sweeps()["readme_10k"]
    cli_doc = (REPO / "docs" / "cli.md").read_text(encoding="utf-8")
    assert f"$ time dpcrane {' '.join(args)} --out " in cli_doc


@pytest.mark.parametrize("name", sorted(golden_sweeps()))
def test_golden_sweep(name, tmp_path):
    _need(CLI)
    digest, args = golden_sweeps()[name]
    out = tmp_path / f"{name}.csv"
    p = subprocess.run([str(CLI), *args, "--out", str(out)], cwd=tmp_path, env=_env(),
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr
    got = hashlib.sha256(out.read_bytes()).hexdigest()
    if os.environ.get("DPCRANE_GOLDEN_WRITE") == "1":
        text = GOLDEN_SWEEPS.read_text(encoding="utf-8")
        GOLDEN_SWEEPS.write_text(text.replace(f"{name} {digest} ", f"{name} {got} "),
                                 encoding="utf-8")
        return
    assert got == digest, f"{name}: the CSV of dpcrane {' '.join(args)} has SHA-256 {got}, golden {digest}"
