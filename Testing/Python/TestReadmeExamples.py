"""Runs every fenced code block of README.md, so that the documentation cannot drift.

Usage (ctest runs it as Python.ReadmeExamples, see CMakeLists.txt next to this file):

  pvpython TestReadmeExamples.py --source SRC --build BUILD --pvpython PVPYTHON \
      --cmake CMAKE --cpp-source FILE.cxx --cpp-target TARGET --cpp-executable EXE \
      [--scratch DIR] [--block-timeout SECONDS]

How each block runs (in README order, one process per block):

- ```python blocks: written to a file and run by pvpython;
- ```sh blocks: run by `bash -e -o pipefail`, so every command must succeed;
- ```cpp blocks: written to --cpp-source, which is the only source of the CMake target
  --cpp-target (linked to DarkSheet::Filters and DarkSheet::Rendering, excluded from
  `all`); the test builds that target with `cmake --build BUILD --target TARGET` and runs
  the executable.

A block fails when its process exits non-zero, times out, or prints a Python traceback or
a VTK error (`ERROR: In ...` or a `ERR|` log line). Any other language fails too: a block
that is not meant to run must say so.

Paths: the README is written for a user in the repository root with the build in ./build,
and the test keeps that text as it is. Each block runs in a scratch directory that looks
like the repository root: every top-level entry of SRC is a symbolic link there, and
`build` links to BUILD (the tree under test, wherever it is). The top-level CMakeLists.txt
is left out on purpose: a script that configures "its" repository root (Utilities/build.sh
and everything that calls it) would otherwise point BUILD's cache at the scratch directory
and rebuild the whole tree there; without it CMake refuses and the block just fails. Relative paths such as
`build/lib/paraview-5.11/plugins/DarkSheet/DarkSheet.so` or `Testing/Data/...` thus
resolve as they would for the user, and what the examples write (PNGs, web.hdf5) lands in
the scratch directory, not in the source tree. The blocks get the caller's environment
without the DARKSHEET_* variables and PV_PLUGIN_PATH, as a user's shell would have them.

Skipping: a block that cannot run here (it builds, installs, runs the whole suite, or needs
a GPU machine) is preceded in README.md by the visible marker

  <!-- readme-test: skip (the reason) -->

on the line just before its opening fence. The reason is required, and the test prints
every block it skipped with its reason. Any other `readme-test:` comment is an error.
"""
import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import time

FENCE = re.compile(r"^(\s*)(```+|~~~+)\s*([A-Za-z0-9_+-]*)\s*$")
MARKER = re.compile(r"^\s*<!--\s*readme-test:(.*?)-->\s*$")
SKIP = re.compile(r"^\s*skip\s*\((.*\S.*)\)\s*$")
# An image a block writes must show something: at least this share of its pixels differs
# from its corner pixel (the background). A view whose transfer function misses every
# density leaves the background and the orientation axes, about 1 % of the pixels.
SHOWN_SHARE = 0.05


def shown_share(path):
    """Share of the PNG's pixels whose colour differs from its first pixel's."""
    from vtkmodules.vtkIOImage import vtkPNGReader
    from vtkmodules.util.numpy_support import vtk_to_numpy
    reader = vtkPNGReader()
    reader.SetFileName(path)
    reader.Update()
    data = reader.GetOutput()
    pixels = vtk_to_numpy(data.GetPointData().GetScalars())
    pixels = pixels.reshape(len(pixels), -1)[:, :3]
    return float((pixels != pixels[0]).any(axis=1).mean())


def png_times(directory):
    return {name: os.path.getmtime(os.path.join(directory, name))
            for name in os.listdir(directory) if name.endswith(".png")}


def blank_image(directory, before):
    """The first PNG the block wrote (new or rewritten) that shows nothing, or None."""
    for name, when in sorted(png_times(directory).items()):
        if before.get(name) == when:
            continue
        share = shown_share(os.path.join(directory, name))
        print(f"[{name}: {100 * share:.1f} % of the pixels differ from the background]", flush=True)
        if share < SHOWN_SHARE:
            return name
    return None


# What a failing example prints even when its process exits 0: a Python traceback (the
# ParaView GUI and some pvpython paths print one and go on), a VTK error through
# vtkOutputWindow ("ERROR: In file, line N") or through ParaView's logger ("... ERR| ...").
FAILURE_OUTPUT = re.compile(r"Traceback \(most recent call last\)|^ERROR: In |\bERR\|", re.M)
RUNNERS = {"python": "python", "py": "python", "sh": "sh", "bash": "sh", "shell": "sh",
           "cpp": "cpp", "c++": "cpp", "cxx": "cpp"}


class Block:
    def __init__(self, line, language, text, skip):
        self.line = line          # 1-based line of the opening fence
        self.language = language
        self.text = text
        self.skip = skip          # the skip reason, or None


def parse_readme(path):
    """The fenced blocks of a Markdown file, with any readme-test marker before each.
    Returns (blocks, errors)."""
    blocks, errors = [], []
    lines = open(path, encoding="utf-8").read().splitlines()
    i = 0
    pending = None  # (line, directive) of a marker waiting for its block
    while i < len(lines):
        line = lines[i]
        marker = MARKER.match(line)
        if marker:
            if pending:
                errors.append(f"README.md:{pending[0]}: readme-test marker not followed by a code block")
            pending = [i + 1, marker.group(1), True]  # line, directive, still in place
            i += 1
            continue
        fence = FENCE.match(line)
        if not fence:
            if line.strip() and pending and pending[2]:
                errors.append(f"README.md:{pending[0]}: readme-test marker must be on the line just "
                              "before the block's opening fence")
                pending[2] = False  # still applies to the next block, which therefore won't run
            i += 1
            continue
        indent, ticks, language = fence.groups()
        start = i + 1
        body = []
        i += 1
        while i < len(lines):
            closing = FENCE.match(lines[i])
            if closing and closing.group(2).startswith(ticks[0]) and len(closing.group(2)) >= len(ticks) \
                    and not closing.group(3):
                break
            body.append(lines[i][len(indent):] if lines[i].startswith(indent) else lines[i].lstrip())
            i += 1
        else:
            errors.append(f"README.md:{start}: code block is never closed")
        i += 1
        skip = None
        if pending:
            directive = SKIP.match(pending[1])
            if directive and pending[2]:
                skip = directive.group(1).strip()
            else:
                if not directive:
                    errors.append(f"README.md:{pending[0]}: unknown readme-test marker "
                                  f"{pending[1].strip()!r}; the only one is 'skip (reason)', and the "
                                  "reason is required")
                # A marker gone wrong must not let the block run: it may be one that
                # builds or runs the whole suite. The error above fails the test.
                skip = f"NOT RUN because of the faulty readme-test marker at line {pending[0]}"
            pending = None
        blocks.append(Block(start, language.lower(), "\n".join(body) + "\n", skip))
    if pending:
        errors.append(f"README.md:{pending[0]}: readme-test marker not followed by a code block")
    return blocks, errors


def make_scratch(scratch, source, build):
    """A directory that looks like the repository root with the build tree in ./build."""
    if os.path.lexists(scratch):
        shutil.rmtree(scratch)
    os.makedirs(scratch)
    for name in sorted(os.listdir(source)):
        if name in ("build", ".git", "CMakeLists.txt"):
            continue
        os.symlink(os.path.join(source, name), os.path.join(scratch, name))
    os.symlink(build, os.path.join(scratch, "build"))


def user_environment():
    # pvpython (this script's interpreter) starts MPI as a singleton, which exports
    # OMPI_*/PMIX_* variables; an mpiexec in a block that inherits them takes itself for a
    # child of this job and exits 1 without a word. A user's shell has none of them.
    mpi = ("OMPI_", "PMIX_", "OPAL_", "PRTE_")
    env = {k: v for k, v in os.environ.items()
           if not k.startswith("DARKSHEET_") and k != "PV_PLUGIN_PATH" and not k.startswith(mpi)}
    return env


def run(command, cwd, env, timeout):
    """Runs a block in a process group of its own, so that a timeout ends everything it
    started, not just its shell."""
    started = time.time()
    process = subprocess.Popen(command, cwd=cwd, env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, start_new_session=True)
    try:
        out, _ = process.communicate(timeout=timeout)
        code = process.returncode
        output = out.decode("utf-8", "replace")
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGTERM)
        try:
            out, _ = process.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            out, _ = process.communicate()
        output = out.decode("utf-8", "replace") + f"\n[timed out after {timeout:.0f} s]\n"
        code = None
    try:  # whatever the block left running in the background
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    return code, output, time.time() - started


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--source", required=True, help="repository root (holds README.md)")
    p.add_argument("--build", required=True, help="the build tree under test")
    p.add_argument("--pvpython", required=True)
    p.add_argument("--cmake", required=True)
    p.add_argument("--cpp-source", required=True, help="source file of the C++ example target")
    p.add_argument("--cpp-target", required=True)
    p.add_argument("--cpp-executable", required=True)
    p.add_argument("--scratch", help="scratch directory (default BUILD/Testing/Temporary/readme)")
    p.add_argument("--block-timeout", type=float, default=300.0)
    args = p.parse_args()

    source = os.path.realpath(args.source)
    build = os.path.realpath(args.build)
    scratch = args.scratch or os.path.join(build, "Testing", "Temporary", "readme")
    readme = os.path.join(source, "README.md")
    blocks, errors = parse_readme(readme)
    make_scratch(scratch, source, build)
    env = user_environment()
    print(f"README examples: {len(blocks)} code blocks in {readme}, run in {scratch}", flush=True)

    ran, skipped, failed = [], [], []
    for n, block in enumerate(blocks, 1):
        where = f"README.md:{block.line} ({block.language or 'no language'})"
        if block.skip is not None:
            skipped.append((where, block.skip))
            print(f"--- block {n}, {where}: SKIPPED ({block.skip})", flush=True)
            continue
        runner = RUNNERS.get(block.language)
        if runner is None:
            failed.append(where)
            print(f"--- block {n}, {where}: FAIL: no runner for this language; run it as python, "
                  "sh or cpp, or mark it <!-- readme-test: skip (reason) -->", flush=True)
            continue
        print(f"--- block {n}, {where}: running\n{block.text.rstrip()}\n--- output:", flush=True)
        images_before = png_times(scratch)
        if runner == "python":
            script = os.path.join(scratch, f"readme-block-{n}.py")
            open(script, "w").write(block.text)
            code, output, seconds = run([args.pvpython, script], scratch, env, args.block_timeout)
        elif runner == "sh":
            script = os.path.join(scratch, f"readme-block-{n}.sh")
            open(script, "w").write(block.text)
            code, output, seconds = run(["bash", "-e", "-o", "pipefail", script], scratch, env,
                                        args.block_timeout)
        else:
            # Only rewrite the file when the text changed, so an unchanged example is not
            # rebuilt on every run.
            old = open(args.cpp_source).read() if os.path.exists(args.cpp_source) else None
            if old != block.text:
                open(args.cpp_source, "w").write(block.text)
            code, output, seconds = run([args.cmake, "--build", build, "--target", args.cpp_target],
                                        scratch, os.environ, args.block_timeout)
            if code == 0:
                output = f"[built {args.cpp_target} in {seconds:.1f} s]\n"
                code, out, more = run([args.cpp_executable], scratch, env, args.block_timeout)
                output += out
                seconds += more
            else:
                output = f"[building {args.cpp_target} from the block failed]\n" + output
        print(output.rstrip(), flush=True)
        bad = FAILURE_OUTPUT.search(output)
        blank = blank_image(scratch, images_before) if code == 0 and not bad else None
        if code != 0 or bad or blank:
            why = ("timed out" if code is None else f"exit code {code}") if code != 0 \
                else f"printed {bad.group(0).strip()!r}" if bad \
                else f"wrote {blank}, which shows only the background"
            failed.append(f"{where}: {why}")
            print(f"--- block {n}, {where}: FAIL ({why}, {seconds:.1f} s)", flush=True)
        else:
            ran.append(where)
            print(f"--- block {n}, {where}: ok ({seconds:.1f} s)", flush=True)

    print(f"\nREADME examples: {len(ran)} ran, {len(skipped)} skipped, "
          f"{len(failed) + len(errors)} failed")
    for where, reason in skipped:
        print(f"  skipped {where}: {reason}")
    for e in errors:
        print(f"  FAIL {e}")
    for f in failed:
        print(f"  FAIL {f}")
    if not blocks:
        print("  FAIL no code blocks found: is this the right README?")
        return 1
    return 1 if failed or errors else 0


if __name__ == "__main__":
    sys.exit(main())
