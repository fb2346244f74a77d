"""Mutants of the numba kernels, which mutmut does not make.

mutmut leaves decorated functions alone: its trampolines are Python, and a
jitted kernel cannot call them. The refinement's kernels (``affine_ray``,
``_plane_t``, ``_refine_given``, ``_refine_rays`` in tracing/base.py) are
the exact core all the same, so they are mutated here with mutmut's own
operators (``mutmut.mutation.mutators.mutation_operators``, one node at a
time, as mutmut does) and each mutant is judged in a fresh process: the
mutated module is written into a scratch copy of the project whose numba
cache for it, and for the modules whose kernels inline the mutated kernel
(packets.py's, for ``affine_ray``), is dropped, so the mutant is what gets
compiled; then the kernels' tests run with ``-x``. Exit status 0 is a survivor, anything else a kill (a
kernel numba refuses to type is caught too), the time limit a timeout.
"""

from __future__ import annotations

import queue
import shutil
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import libcst as cst
from libcst.metadata import MetadataWrapper, PositionProvider

#: module -> the tests that judge its kernels' mutants
KERNEL_MODULES = {"projrender/tracing/base.py": ("tests/test_independent.py", "tests/test_packets.py")}
#: kernel -> the modules whose cached kernels inline it (numba checks only a kernel's own file):
#: their cache is dropped for its mutants, and only for them (a packets.py compile is most of a mutant's time)
INLINED_INTO = {"affine_ray": ("projrender/tracing/packets.py",)}
#: What is copied into each worker's scratch project.
PROJECT_PARTS = ("projrender", "tests", "configs", "benchmarks", "pyproject.toml")
#: A mutant's tests may run this long (s), compiling its kernels included.
TIMEOUT_S = 240.0


@dataclass(frozen=True)
class KernelMutant:
    """One mutant: ``code`` is the whole mutated module."""

    name: str  # module:function:n
    module: str
    function: str
    line: int
    original: str  # the source of the node mutated
    mutated: str  # what it became
    code: str


def _jitted(node: cst.FunctionDef, module: cst.Module) -> bool:
    return any(module.code_for_node(d.decorator).startswith("numba.") for d in node.decorators)


def _nodes(node: cst.CSTNode):
    yield node
    for child in node.children:
        yield from _nodes(child)


def mutants_of(path: Path, relative: str) -> list[KernelMutant]:
    """Every mutant mutmut's operators make of the jitted functions of ``path``."""
    from mutmut.mutation.mutators import mutation_operators

    source = path.read_text()
    wrapper = MetadataWrapper(cst.parse_module(source))
    module = wrapper.module
    positions = wrapper.resolve(PositionProvider)
    out, seen = [], {source}
    for fn in module.body:
        if not (isinstance(fn, cst.FunctionDef) and _jitted(fn, module)):
            continue
        n = 0
        for statement in fn.body.body:  # mutmut's operators leave docstrings alone
            for node in _nodes(statement):
                for kind, _type, operator in mutation_operators:
                    if not isinstance(node, kind):
                        continue
                    for mutated in operator(node):
                        code = module.deep_replace(node, mutated).code
                        if code in seen:
                            continue
                        seen.add(code)
                        n += 1
                        out.append(KernelMutant(f"{relative}:{fn.name.value}:{n}", relative, fn.name.value,
                                                positions[node].start.line, module.code_for_node(node),
                                                module.code_for_node(mutated), code))
    return out


def _copy_project(root: Path, dest: Path) -> None:
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "outputs", "mutants")
    dest.mkdir(parents=True)
    for part in PROJECT_PARTS:
        src = root / part
        if src.is_dir():
            shutil.copytree(src, dest / part, ignore=ignore)
        else:
            shutil.copy2(src, dest / part)


def _drop_cache(project: Path, modules) -> None:
    """Remove numba's cache files (index and code) of the kernels of ``modules``."""
    for relative in modules:
        p = project / relative
        for f in (p.parent / "__pycache__").glob(f"{p.stem}.*.nb[ic]"):
            f.unlink()


def _pytest(project: Path, tests, timeout: float, env: dict) -> tuple[str, float, str]:
    """Run ``tests`` in ``project``: (killed | survived | timeout, seconds, last output line)."""
    start = time.perf_counter()
    try:
        done = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
                               "-m", "not slow and not browser", *tests], cwd=project, env=env,
                              capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout", time.perf_counter() - start, ""
    last = (done.stdout.strip().splitlines() or [""])[-1]
    return ("survived" if done.returncode == 0 else "killed"), time.perf_counter() - start, last


def run(root: Path, scratch: Path, jobs: int, env: dict, log=print) -> list[dict]:
    """Judge every kernel mutant of KERNEL_MODULES on ``jobs`` scratch copies of ``root``.

    Returns one record per mutant: name, module, function, line, original,
    mutated, status (killed | survived | timeout), seconds."""
    mutants = [m for relative in KERNEL_MODULES for m in mutants_of(root / relative, relative)]
    if scratch.exists():
        shutil.rmtree(scratch)
    projects = [scratch / f"worker{i}" for i in range(jobs)]
    for project in projects:
        _copy_project(root, project)
    # the clean run, which also fills each copy's numba cache with the unmutated kernels
    for relative, tests in KERNEL_MODULES.items():
        status, seconds, last = _pytest(projects[0], tests, TIMEOUT_S, env)
        if status != "survived":
            raise RuntimeError(f"the kernels' tests fail unmutated ({relative}): {last}")
    for project in projects[1:]:
        shutil.rmtree(project / "projrender")
        shutil.copytree(projects[0] / "projrender", project / "projrender")
    todo: queue.Queue = queue.Queue()
    for m in mutants:
        todo.put(m)
    records, lock = [], threading.Lock()

    def worker(project: Path):
        while True:
            try:
                m = todo.get_nowait()
            except queue.Empty:
                return
            tests, dependants = KERNEL_MODULES[m.module], INLINED_INTO.get(m.function, ())
            target = project / m.module
            original = target.read_text()
            _drop_cache(project, (m.module, *dependants))
            target.write_text(m.code)
            try:
                status, seconds, _ = _pytest(project, tests, TIMEOUT_S, env)
            finally:
                target.write_text(original)
                _drop_cache(project, (m.module, *dependants))
            record = {"name": m.name, "module": m.module, "function": m.function, "line": m.line,
                      "original": m.original, "mutated": m.mutated, "status": status,
                      "seconds": round(seconds, 2)}
            with lock:
                records.append(record)
                log(f"{len(records)}/{len(mutants)} {m.name} line {m.line}: {m.original!r} -> {m.mutated!r}: {status}")

    threads = [threading.Thread(target=worker, args=(p,)) for p in projects]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return sorted(records, key=lambda r: (r["module"], r["line"], r["name"]))
