"""The mutation run over the exact core: ``python -m benchmarks.mutation``.

Two parts, one score:

* mutmut (``[tool.mutmut]`` in pyproject.toml) mutates the pure-Python
  modules of the exact core and runs, for each mutant, the fast tests that
  call the mutated function (its stats run finds them);
* ``benchmarks.mutation.kernels`` mutates the numba kernels that mutmut
  skips, with mutmut's operators, each judged in a fresh process.

A mutant is killed when a test fails (a timeout counts as a kill, as mutmut
counts it). Every survivor must be killed by a test or listed in
``benchmarks/mutation/equivalent.yaml`` with the reason no test can tell it
from the original. The score and every survivor are written to
benchmarks/results/mutation.json; the run exits 1 when the score is under
GOAL or a survivor is neither killed nor listed. Not part of the default
test run (about 25 minutes on two cores); see the README's test section.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import yaml

from benchmarks.harness import cpu_record
from benchmarks.mutation import kernels

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "benchmarks" / "results" / "mutation.json"
EQUIVALENT = Path(__file__).with_name("equivalent.yaml")
MUTANTS = ROOT / "mutants"  # mutmut's working copy (git-ignored)
KERNEL_SCRATCH = ROOT / "mutants-kernels"  # the kernels' scratch projects (git-ignored)
#: The share of mutants that must be killed.
GOAL = 0.90
#: mutmut's statuses that count as a kill: a failing test, a timeout (as mutmut counts it), and a
#: test process that crashed ("suspicious": killed by a signal, e.g. a native library aborting).
KILLS = {"killed", "timeout", "caught by type check", "suspicious", "segfault"}


def _environment() -> dict:
    env = dict(os.environ)
    # Forked children (mutmut's) cannot use a GNU OpenMP pool started before the fork;
    # numba's workqueue layer starts afresh in each child. The pixels do not depend on it.
    env["NUMBA_THREADING_LAYER"] = "workqueue"
    env.pop("MUTANT_UNDER_TEST", None)
    return env


def _mutmut(*args: str, env: dict, check: bool = True) -> str:
    done = subprocess.run([sys.executable, "-m", "mutmut", *args], cwd=ROOT, env=env, capture_output=True,
                          text=True)
    if check and done.returncode != 0:
        raise SystemExit(f"mutmut {' '.join(args)} failed ({done.returncode}):\n{done.stdout[-3000:]}"
                         f"{done.stderr[-3000:]}")
    return done.stdout


def _changed_lines(diff: str) -> list[str]:
    """The lines a mutant's unified diff adds, stripped (what identifies it in equivalent.yaml)."""
    return [line[1:].strip() for line in diff.splitlines() if line.startswith("+") and not line.startswith("+++")]


def python_part(jobs: int, env: dict, fresh: bool) -> list[dict]:
    """Run mutmut; one record per mutant: name, module, function, status, and for survivors the diff."""
    if fresh and MUTANTS.exists():
        shutil.rmtree(MUTANTS)
    _mutmut("run", "--max-children", str(jobs), env=env, check=False)
    records = []
    for line in _mutmut("results", "--all", "true", env=env).splitlines():
        name, _, status = line.strip().rpartition(": ")
        if not name:
            continue
        module, _, mangled = re.sub(r"__mutmut_\d+$", "", name).rpartition(".")
        function = mangled.removeprefix("x_").replace("xǁ", "").replace("ǁ", ".")
        record = {"name": name, "module": module, "function": function, "status": status}
        if status not in KILLS:
            record["diff"] = _mutmut("show", name, env=env)
            record["changed"] = _changed_lines(record["diff"])
        records.append(record)
    return records


def _kernel_record(r: dict) -> dict:
    module = r["module"].removesuffix(".py").replace("/", ".")
    out = {"name": r["name"], "module": module, "function": r["function"], "status": r["status"],
           "seconds": r["seconds"]}
    if r["status"] not in KILLS:
        out["line"] = r["line"]
        out["changed"] = [f"{r['original'].strip()} -> {r['mutated'].strip()}"]
    return out


def _kernel_sources() -> dict:
    """sha256 of each kernel module and of what inlines its kernels: the kernels' verdicts hold while these do."""
    paths = sorted({*kernels.KERNEL_MODULES, *(p for ps in kernels.INLINED_INTO.values() for p in ps),
                    *(t for ts in kernels.KERNEL_MODULES.values() for t in ts)})
    return {p: hashlib.sha256((ROOT / p).read_bytes()).hexdigest() for p in paths}


def _reasons() -> dict[tuple, str]:
    """(function, changed lines) -> the reason, from equivalent.yaml's groups."""
    reasons = {}
    for group in yaml.safe_load(EQUIVALENT.read_text()) or []:
        for m in group["mutants"]:
            changed = [m["changed"]] if isinstance(m["changed"], str) else m["changed"]
            reasons[(m["function"], tuple(c.strip() for c in changed))] = group["reason"]
    return reasons


def summarise(records: list[dict], reasons: dict[tuple, str]) -> dict:
    by_module: dict[str, Counter] = {}
    survivors = []
    for r in records:
        c = by_module.setdefault(r["module"], Counter())
        c["mutants"] += 1
        if r["status"] in KILLS:
            c["killed"] += 1
            continue
        reason = reasons.get((f"{r['module']}.{r['function']}".removeprefix("projrender."), tuple(r["changed"])))
        c["equivalent" if reason else "survived"] += 1
        survivors.append({k: r[k] for k in ("name", "function", "status", "changed") if k in r} |
                         {"equivalent": reason})
    total = sum(c["mutants"] for c in by_module.values())
    killed = sum(c["killed"] for c in by_module.values())
    equivalent = sum(c["equivalent"] for c in by_module.values())
    return {
        "mutants": total, "killed": killed, "equivalent": equivalent,
        "unexplained": total - killed - equivalent,
        "score": round(killed / total, 4) if total else None,
        "score_without_equivalent": round(killed / (total - equivalent), 4) if total > equivalent else None,
        "modules": {m: dict(c) for m, c in sorted(by_module.items())},
        "survivors": survivors,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.mutation", description=__doc__.split("\n")[0])
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 2, help="mutants judged at once")
    parser.add_argument("--part", choices=("all", "python", "kernels"), default="all")
    parser.add_argument("--resume", action="store_true",
                        help="keep the earlier results: mutmut runs again only what changed functions and "
                             "tests touch; the kernels' verdicts are kept while their sources and tests are the same")
    args = parser.parse_args(argv)
    env = _environment()
    start = time.perf_counter()
    records, timings = [], {}
    if args.part in ("all", "python"):
        t = time.perf_counter()
        records += python_part(args.jobs, env, fresh=not args.resume)
        timings["mutmut_s"] = round(time.perf_counter() - t, 1)
    kernel_records, sources = None, _kernel_sources()
    earlier = json.loads(RESULTS.read_text()) if args.resume and RESULTS.exists() else {}
    if args.part in ("all", "kernels"):
        if earlier.get("kernel_sources") == sources and earlier.get("kernel_records"):
            kernel_records = earlier["kernel_records"]  # the kernels are unchanged: their verdicts stand
            timings["kernels_s"] = earlier.get("kernels_s")
            timings["kernels_reused"] = True
        else:
            t = time.perf_counter()
            kernel_records = [_kernel_record(r) for r in kernels.run(ROOT, KERNEL_SCRATCH, args.jobs, env)]
            timings["kernels_s"] = round(time.perf_counter() - t, 1)
            shutil.rmtree(KERNEL_SCRATCH, ignore_errors=True)
        records += kernel_records
    summary = summarise(records, _reasons())
    wall_s = round(time.perf_counter() - start, 1)
    # the last run from nothing: what the whole run costs (a resumed one costs what changed)
    fresh = earlier.get("fresh_run") if args.resume else {"wall_s": wall_s, **timings}
    result = {"machine": cpu_record(), "jobs": args.jobs, "part": args.part, "resumed": args.resume,
              "wall_s": wall_s, **timings, "fresh_run": fresh, **summary,
              "kernel_sources": sources, "kernel_records": kernel_records}
    if args.part == "all":
        RESULTS.write_text(json.dumps(result, indent=1, ensure_ascii=False) + "\n")
    print(f"{summary['killed']} of {summary['mutants']} mutants killed ({summary['score']:.1%}); "
          f"{summary['equivalent']} survivors listed as equivalent, {summary['unexplained']} unexplained; "
          f"{result['wall_s']:.0f} s")
    for s in summary["survivors"]:
        if not s["equivalent"]:
            print(f"  survived: {s['name']}: {' | '.join(s.get('changed', []))}")
    return 0 if summary["score"] is not None and summary["score"] >= GOAL and not summary["unexplained"] else 1


if __name__ == "__main__":
    sys.exit(main())
