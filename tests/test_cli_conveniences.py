"""The command's conveniences, through their real clients: shell completion
(bash, click's ``_PROJRENDER_COMPLETE``), ``-V``, ``validate`` of several
files, and the pre-commit hook (.pre-commit-hooks.yaml)."""

import os
import re
import shlex
import shutil
import subprocess
import sys

import pytest
import yaml
from click.testing import CliRunner

from conftest import ROOT
from projrender.apps import cli
from projrender.version import __version__

#: The installed console script, as a shell finds it.
BIN = os.path.dirname(sys.executable)
SCRIPT = os.path.join(BIN, "projrender")
HOOKS = ROOT / ".pre-commit-hooks.yaml"
GOOD = ROOT / "configs" / "oblique.yaml"  # one of the examples, quick to validate
BAD = "cameras:\n  primary: {eye: [0, 0, 5], O: 2}\n"
BAD_MESSAGE = "cameras.primary.O: must be in [0, 1], got 2.0"
#: What pre-commit requires of a hook (pre_commit.clientlib.MANIFEST_HOOK_DICT).
REQUIRED_HOOK_KEYS = {"id", "name", "entry", "language"}


def complete(words: str, cwd, shell: str = "bash") -> list[str]:
    """The console script's answer to a completion request for ``words``
    (the last one being completed), one ``type,value`` line each."""
    env = dict(os.environ, COMP_WORDS=words, COMP_CWORD=str(len(words.split(" ")) - 1),
               _PROJRENDER_COMPLETE=f"{shell}_complete")
    r = subprocess.run([SCRIPT], env=env, cwd=cwd, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    return r.stdout.splitlines()


def bash_completion(words: list[str], cwd) -> list[str]:
    """What bash itself completes for ``words`` (the last being completed),
    through the script ``_PROJRENDER_COMPLETE=bash_source projrender`` prints."""
    program = ('eval "$(_PROJRENDER_COMPLETE=bash_source projrender)"; '
               f"COMP_WORDS=({' '.join(shlex.quote(w) for w in words)}); COMP_CWORD={len(words) - 1}; "
               '_projrender_completion projrender; printf "%s\\n" "${COMPREPLY[@]}"')
    env = dict(os.environ, PATH=BIN + os.pathsep + os.environ.get("PATH", ""))
    r = subprocess.run(["bash", "--norc", "--noprofile", "-c", program], env=env, cwd=cwd, capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    return [line for line in r.stdout.splitlines() if line]


def test_bash_completion_script_and_subcommands(tmp_path):
    env = dict(os.environ, _PROJRENDER_COMPLETE="bash_source")
    r = subprocess.run([SCRIPT], env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "_projrender_completion() {" in r.stdout
    assert "complete -o nosort -F _projrender_completion projrender" in r.stdout
    assert complete("projrender ren", tmp_path) == ["plain,render"]
    assert complete("projrender -", tmp_path) == ["plain,-V", "plain,--version", "plain,-h", "plain,--help"]
    assert bash_completion(["projrender", "ren"], tmp_path) == ["render"]
    assert bash_completion(["projrender", "ma"], tmp_path) == ["matrix"]


def test_config_arguments_complete_yaml_files_and_folders(tmp_path):
    for name in ("configs/a.yaml", "configs/b.yml", "configs/notes.txt", "configs/sub/c.yaml",
                 "configs/.hidden.yaml", "top.yaml"):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text("")
    expected = ["configs/a.yaml", "configs/b.yml", "configs/sub/"]
    assert bash_completion(["projrender", "validate", "configs/"], tmp_path) == expected
    assert bash_completion(["projrender", "validate", "configs/a.yaml", "configs/"], tmp_path) == expected
    assert bash_completion(["projrender", "render", "configs/"], tmp_path) == expected
    assert bash_completion(["projrender", "matrix", "--config", "configs/"], tmp_path) == expected
    assert bash_completion(["projrender", "validate", "t"], tmp_path) == ["top.yaml"]
    # no YAML file matches: the shell's own folder completion (bash: -o dirnames, without a trailing space)
    assert complete("projrender validate con", tmp_path) == ["dir,con"]
    assert complete("projrender validate configs/s", tmp_path) == ["dir,configs/s"]


def test_short_version_option():
    long, short = CliRunner().invoke(cli.main, ["--version"]), CliRunner().invoke(cli.main, ["-V"])
    assert long.exit_code == short.exit_code == 0
    assert short.output == long.output == f"projrender, version {__version__}\n"


def test_validate_takes_several_files(tmp_path, monkeypatch):
    (tmp_path / "bad.yaml").write_text(BAD)
    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(cli.main, ["validate", str(GOOD), "bad.yaml", "missing.yaml", str(GOOD)])
    assert r.exit_code == 2, r.output
    ok = r.stdout.splitlines()  # every file is checked, the good ones after a bad one too
    assert len(ok) == 2 and ok[0] == ok[1] and ok[0].startswith(f"{GOOD}: ok (")
    assert r.stderr.splitlines() == [f"error: bad.yaml: {BAD_MESSAGE}",
                                     "error: missing.yaml: cannot read config (No such file or directory)"]
    r = CliRunner().invoke(cli.main, ["validate", str(GOOD), str(GOOD)])
    assert r.exit_code == 0 and r.stderr == "" and len(r.stdout.splitlines()) == 2
    r = CliRunner().invoke(cli.main, ["validate"])
    assert r.exit_code == 2 and "Missing argument 'CONFIG...'" in r.stderr


def hook():
    """The one hook of .pre-commit-hooks.yaml."""
    hooks = yaml.safe_load(HOOKS.read_text())
    assert isinstance(hooks, list) and [h["id"] for h in hooks] == ["projrender-validate"]
    return hooks[0]


def test_the_hook_definition():
    h = hook()
    assert REQUIRED_HOOK_KEYS <= set(h) and all(isinstance(h[k], str) and h[k] for k in REQUIRED_HOOK_KEYS)
    assert h["entry"] == "projrender validate" and h["language"] == "python"
    assert h["types"] == ["yaml"]  # and only the configs folders' YAML: not a CI workflow
    files = re.compile(h["files"])
    assert all(files.search(p) for p in ("configs/a.yaml", "tests/golden/configs/b.yml"))
    assert not any(files.search(p) for p in (".github/workflows/ci.yaml", "mkdocs.yml", "myconfigs.yaml"))


def test_the_hook_entry_names_the_bad_file(tmp_path):
    """The entry as pre-commit runs it: the changed files as arguments."""
    (tmp_path / "configs").mkdir()
    shutil.copy(GOOD, tmp_path / "configs" / "good.yaml")
    (tmp_path / "configs" / "bad.yaml").write_text(BAD)
    entry = shlex.split(hook()["entry"])
    env = dict(os.environ, PATH=BIN + os.pathsep + os.environ.get("PATH", ""))
    r = subprocess.run([*entry, "configs/good.yaml", "configs/bad.yaml"], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert r.stdout.startswith("configs/good.yaml: ok (") and "bad.yaml" not in r.stdout
    assert r.stderr == f"error: configs/bad.yaml: {BAD_MESSAGE}\n"


def test_the_hook_file_is_a_valid_pre_commit_manifest():
    from pre_commit.clientlib import load_manifest  # the test extra installs pre-commit

    assert [h["id"] for h in load_manifest(str(HOOKS))] == ["projrender-validate"]


def git(*args, cwd):
    subprocess.run(["git", "-c", "user.name=test", "-c", "user.email=test@example.invalid", *args], cwd=cwd,
                   check=True, capture_output=True, timeout=60)


@pytest.mark.slow
def test_pre_commit_runs_the_hook(tmp_path):
    """The real pre-commit: ``try-repo`` installs projrender from a git
    repository of this checkout into its own environment (``language:
    python``, pip with network) and runs the hook on a project's files."""
    repo = tmp_path / "projrender"  # what a commit of this checkout holds (try-repo reads commits)
    shutil.copytree(ROOT / "projrender", repo / "projrender", ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("pyproject.toml", "README.md", ".pre-commit-hooks.yaml"):
        shutil.copy(ROOT / name, repo / name)
    git("init", "-q", cwd=repo)
    git("add", "-A", cwd=repo)
    git("commit", "-q", "-m", "snapshot", cwd=repo)
    project = tmp_path / "project"
    (project / "configs").mkdir(parents=True)
    shutil.copy(GOOD, project / "configs" / "good.yaml")
    (project / "configs" / "bad.yaml").write_text(BAD)
    (project / "ci.yaml").write_text("on: push\n")  # YAML, not a config: not passed to the hook
    git("init", "-q", cwd=project)
    git("add", "-A", cwd=project)
    env = dict(os.environ, PRE_COMMIT_HOME=str(tmp_path / "cache"))
    r = subprocess.run([sys.executable, "-m", "pre_commit", "try-repo", str(repo), "projrender-validate", "--files",
                        "configs/good.yaml", "configs/bad.yaml", "ci.yaml"], cwd=project, env=env,
                       capture_output=True, text=True, timeout=1800)
    assert r.returncode == 1, r.stdout + r.stderr  # pre-commit's status for a failing hook
    assert "- exit code: 2" in r.stdout
    assert "configs/good.yaml: ok (" in r.stdout and f"error: configs/bad.yaml: {BAD_MESSAGE}" in r.stdout
    assert "ci.yaml" not in r.stdout.replace("configs/", "")
