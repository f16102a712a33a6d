"""tools/tracked_files.py: `make test` and `make demo` fail, naming the files, when a tracked file changed (issue 20).

Each test builds its own small git repository in tmp_path (a clean clone in miniature) and runs the tool as
tools/test.sh and tools/demo.sh do.
"""
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
TOOL = ROOT / "tools" / "tracked_files.py"

pytestmark = pytest.mark.skipif(shutil.which("git") is None, reason="git is not installed")


def _tool(cwd, *args):
    return subprocess.run([sys.executable, str(TOOL), *args], cwd=cwd, capture_output=True, text=True, timeout=60)


def _git(cwd, *args):
    env = {**os.environ, "GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@localhost", "GIT_COMMITTER_NAME": "t",
           "GIT_COMMITTER_EMAIL": "t@localhost", "GIT_CONFIG_NOSYSTEM": "1", "HOME": str(cwd)}
    subprocess.run(["git", *args], cwd=cwd, env=env, check=True, capture_output=True, timeout=60)


@pytest.fixture
def clone(tmp_path):
    repo = tmp_path / "repo"
    (repo / "out" / "bench").mkdir(parents=True)
    (repo / "README.md").write_text("numbers\n")
    (repo / "out" / "bench" / "demo.json").write_text("{}\n")
    (repo / "notes.txt").write_text("a user's edit follows\n")
    _git(repo, "init", "-q")
    _git(repo, "add", "README.md", "out/bench/demo.json", "notes.txt")
    _git(repo, "commit", "-q", "-m", "initial")
    return repo


def test_nothing_changed_passes_and_untracked_outputs_do_not_count(clone, tmp_path):
    state = str(tmp_path / "state.json")
    assert _tool(clone, "snapshot", state).returncode == 0
    (clone / "out" / "demo").mkdir()
    (clone / "out" / "demo" / "summary.json").write_text("{}\n")   # untracked output: allowed
    os.utime(clone / "README.md")                                     # touched, same content: not a change
    proc = _tool(clone, "check", state)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout == ""


def test_a_tracked_file_written_by_the_command_fails_and_is_named(clone, tmp_path):
    state = str(tmp_path / "state.json")
    _tool(clone, "snapshot", state)
    (clone / "out" / "bench" / "demo.json").write_text('{"accuracy": 1}\n')
    (clone / "README.md").unlink()
    proc = _tool(clone, "check", state, "--what", "make demo")
    assert proc.returncode == 1
    assert "make demo changed 2 tracked file(s)" in proc.stdout
    assert "out/bench/demo.json: modified" in proc.stdout
    assert "README.md: deleted" in proc.stdout


def test_a_file_the_user_had_edited_counts_only_when_the_command_changes_it(clone, tmp_path):
    (clone / "notes.txt").write_text("edited by the user before the tests\n")
    state = str(tmp_path / "state.json")
    _tool(clone, "snapshot", state)
    assert _tool(clone, "check", state).returncode == 0   # already dirty, untouched since: fine
    (clone / "notes.txt").write_text("rewritten by a test\n")
    proc = _tool(clone, "check", state)
    assert proc.returncode == 1
    assert "notes.txt: modified again" in proc.stdout
    _git(clone, "checkout", "--", "notes.txt")              # restored to HEAD during the run: also a change
    proc = _tool(clone, "check", state)
    assert proc.returncode == 1 and "notes.txt: restored to its committed content" in proc.stdout


def test_outside_a_git_checkout_the_check_says_so_and_is_skipped(tmp_path):
    plain = tmp_path / "exported"
    plain.mkdir()
    env = {**os.environ, "GIT_CEILING_DIRECTORIES": str(tmp_path)}   # not the checkout this test runs from
    for action in ("snapshot", "check"):
        proc = subprocess.run([sys.executable, str(TOOL), action, str(tmp_path / "state.json")], cwd=plain, env=env,
                              capture_output=True, text=True, timeout=60)
        assert proc.returncode == 3, (action, proc.stdout, proc.stderr)
        assert "skipped" in proc.stdout and "not inside a git checkout" in proc.stdout


def test_a_missing_snapshot_is_an_error_not_a_pass(clone, tmp_path):
    proc = _tool(clone, "check", str(tmp_path / "never-written.json"))
    assert proc.returncode == 2 and "cannot read the snapshot" in proc.stderr


@pytest.mark.parametrize("writes, args, expected_rc", [
    ("out/demo/summary.json", [], 0),                                  # make demo: its own folder only
    ("out/bench/demo.json", [], 1),                                    # make demo wrote a committed result
    ("out/bench/demo.json", ["--bench-json", "out/bench/demo.json"], 0),   # make bench-demo: that one on purpose
    ("README.md", ["--bench-json", "out/bench/demo.json"], 1),         # ... and no other
])
def test_make_demo_fails_when_the_demo_wrote_a_tracked_file(clone, tmp_path, writes, args, expected_rc):
    """tools/demo.sh as `make demo` / `make bench-demo` run it, with a stand-in demo that writes one file, exits 0."""
    (clone / "tools").mkdir()
    for name in ("demo.sh", "tracked_files.py"):
        shutil.copy(ROOT / "tools" / name, clone / "tools" / name)
    stub = tmp_path / "stub" / "advanrobot_bringup"
    stub.mkdir(parents=True)
    (stub / "__init__.py").write_text("")
    (stub / "demo.py").write_text(f"import os\nos.makedirs(os.path.dirname({writes!r}) or '.', exist_ok=True)\n"
                                  f"open({writes!r}, 'w').write('{{\"run\": 2}}\\n')\n")
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "python").symlink_to(sys.executable)
    env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}",
           "PYTHONPATH": str(tmp_path / "stub")}
    proc = subprocess.run(["bash", "tools/demo.sh", *args], cwd=clone, env=env, capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == expected_rc, proc.stdout + proc.stderr
    assert (f"{writes}: modified" in proc.stdout) == (expected_rc == 1), proc.stdout


def test_make_test_runs_the_check_and_its_summary_names_it():
    """tools/test.sh snapshots before everything it runs and checks after; the summary line carries the result."""
    text = (ROOT / "tools" / "test.sh").read_text()
    snap, check = text.find("tracked_files.py snapshot"), text.find("tracked_files.py check")
    assert 0 <= snap < text.find("bash tools/lint.sh") and text.find("rostests.sh") < check, "snapshot/check order"
    assert "tracked files ${tracked_line}" in text
