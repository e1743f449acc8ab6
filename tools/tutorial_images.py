"""Run docs/tutorial.md's commands and copy the pictures it shows into docs/img/.

    python tools/tutorial_images.py [--out DIR] [--img DIR]

The commands are read from the tutorial itself: every line of a ```console block that starts
with ``$ nlrom``, in the order of the page, so the page and this script cannot drift apart
(tests/test_tutorial.py runs the same commands through :func:`run_tutorial`). They run in
``--out`` (a new or empty folder; default: a temporary one, removed afterwards), into which the
tutorial's case files (docs/tutorial/*.toml) are copied first, as the tutorial tells its reader
to do. Each picture the page shows, ``![...](img/<path>)``, is the file of the same name that
the commands wrote; it is copied to ``--img``/<path> (default docs/img).
"""

import argparse
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "tutorial.md"
CASES = ROOT / "docs" / "tutorial"
IMG = ROOT / "docs" / "img"
#: the most a committed picture may weigh
MAX_IMAGE_BYTES = 300_000

_FENCE = re.compile(r"^```([^\n]*)\n(.*?)^```[ \t]*$", re.MULTILINE | re.DOTALL)
_IMAGE = re.compile(r"!\[[^\]]*\]\((img/[^)\s]+)\)")


def _blocks(text):
    """(info string, body) of every fenced block of a Markdown text."""
    return [(m.group(1).strip(), m.group(2)) for m in _FENCE.finditer(text)]


def commands(text=None):
    """The tutorial's commands: the ``$ nlrom ...`` lines of its console blocks, in order."""
    text = DOC.read_text() if text is None else text
    found = []
    for info, body in _blocks(text):
        if info.split()[:1] != ["console"]:
            continue
        for line in body.splitlines():
            if not line.startswith("$ "):
                continue  # the output a command prints
            command = line[2:].strip()
            if command.split()[:1] != ["nlrom"]:
                raise ValueError(f"docs/tutorial.md: a console block runs {command!r}; only nlrom commands may")
            found.append(command)
    return found


def case_files(text=None):
    """The case files the tutorial shows: ``{name: text}`` from its ```toml NAME blocks, the
    blocks of one name joined by a blank line, in the order of the page."""
    text = DOC.read_text() if text is None else text
    parts = {}
    for info, body in _blocks(text):
        words = info.split()
        if len(words) == 2 and words[0] == "toml":
            parts.setdefault(words[1], []).append(body)
    return {name: "\n".join(bodies) for name, bodies in parts.items()}


def images(text=None):
    """The pictures the tutorial shows, as paths relative to docs/ (``img/...``), each once."""
    text = DOC.read_text() if text is None else text
    return list(dict.fromkeys(_IMAGE.findall(text)))


def nlrom_executable():
    """The ``nlrom`` of this interpreter's environment, else the one on PATH."""
    beside = Path(sys.executable).parent / ("nlrom.exe" if os.name == "nt" else "nlrom")
    if beside.exists():
        return str(beside)
    found = shutil.which("nlrom")
    if found is None:
        raise FileNotFoundError("no nlrom executable beside this Python or on PATH (pip install -e .)")
    return found


def run_tutorial(out, echo=print):
    """Copy the tutorial's case files into ``out`` and run its commands there, in order.

    Returns ``[{"command", "stdout", "stderr", "wall_s"}, ...]``; a command that exits with
    anything but 0 raises RuntimeError with its output."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for case in sorted(CASES.glob("*.toml")):
        shutil.copy2(case, out / case.name)
    executable = nlrom_executable()
    # Off-screen figures, and one BLAS / OpenMP thread per command unless the caller says
    # otherwise (as the test suite runs): on a small machine shared with other work, threaded
    # BLAS made `nlrom reduce` several times slower, not faster.
    env = dict(os.environ, MPLBACKEND="Agg")
    for threads in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(threads, "1")
    runs = []
    for command in commands():
        argv = shlex.split(command, comments=True)
        echo(f"$ {command}")
        start = time.perf_counter()
        done = subprocess.run([executable, *argv[1:]], cwd=out, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - start
        if done.returncode != 0:
            raise RuntimeError(
                f"{command!r} exited {done.returncode} after {wall:.1f} s in {out}\n"
                f"--- stdout\n{done.stdout}--- stderr\n{done.stderr}"
            )
        echo(f"  ({wall:.1f} s)")
        runs.append({"command": command, "stdout": done.stdout, "stderr": done.stderr, "wall_s": wall})
    return runs


def produced(out, reference):
    """The one file under ``out`` whose name is that of the picture ``reference`` (img/...)."""
    name = Path(reference).name
    matches = sorted(p for p in Path(out).rglob(name) if p.is_file())
    if len(matches) != 1:
        raise FileNotFoundError(f"{reference}: {len(matches)} files named {name} under {out} (one expected)")
    return matches[0]


def copy_images(out, img=IMG, echo=print):
    """Copy every picture the tutorial shows from ``out`` to ``img``; returns the copies."""
    copies = []
    for reference in images():
        source = produced(out, reference)
        target = Path(img) / Path(reference).relative_to("img")
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(source, target)
        size = target.stat().st_size
        echo(f"  {target}  {size / 1000:.0f} kB  (from {source.relative_to(out)})")
        if size > MAX_IMAGE_BYTES:
            raise ValueError(f"{target}: {size} bytes, more than {MAX_IMAGE_BYTES}: show a smaller picture")
        copies.append(target)
    return copies


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--out", type=Path, help="a new or empty folder to run the commands in (default: a temporary one)"
    )
    parser.add_argument("--img", type=Path, default=IMG, help="where the pictures go (default docs/img)")
    args = parser.parse_args(argv)
    if args.out is not None and args.out.exists() and any(args.out.iterdir()):
        parser.error(f"--out {args.out}: not empty (the tutorial starts from a blank folder)")
    with tempfile.TemporaryDirectory(prefix="nlrom_tutorial_") as scratch:
        out = args.out if args.out is not None else Path(scratch)
        start = time.perf_counter()
        runs = run_tutorial(out)
        print(f"{len(runs)} commands in {time.perf_counter() - start:.1f} s; pictures:")
        copy_images(out, args.img)
    return 0


if __name__ == "__main__":
    sys.exit(main())
