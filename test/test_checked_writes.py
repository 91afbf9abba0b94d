"""Every output that cannot be written is an error: on a full device (/dev/full, ENOSPC) and in
a read-only folder, `bag recover`, `bag report`, `report`, `render`, `world generate`,
`run --save-paratope` and a bag writer's close exit non-zero with one line naming the file and
the reason, and leave no partial file (or, for a live bag, name it as partial)."""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from test_bad_inputs import results_dir
from test_bag_damage import write_run_bag

from idiotypic_robot.cli.main import main
from idiotypic_robot.paths import config_path, world_path

FULL = Path("/dev/full")
MAZE = str(world_path("maze.yaml"))
P1 = str(config_path("paratope", "P1.csv"))


@pytest.fixture
def readonly(tmp_path: Path) -> Iterator[Path]:
    """A folder no file can be created in: mode 0555, or (as root, who ignores the mode)
    immutable (chattr +i); skipped where neither holds."""
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    immutable = False
    if os.access(folder, os.W_OK) and shutil.which("chattr"):
        done = subprocess.run(["chattr", "+i", str(folder)], capture_output=True, check=False)
        immutable = done.returncode == 0
    probe = folder / "probe"
    try:
        probe.write_text("x")
    except OSError:
        pass
    else:
        probe.unlink()
        pytest.skip("no way to make a read-only folder here")
    try:
        yield folder
    finally:
        if immutable:
            subprocess.run(["chattr", "-i", str(folder)], check=False)
        folder.chmod(0o755)


def _bag(tmp: Path) -> str:
    path = tmp / "in" / "run.mcap"
    path.parent.mkdir()
    write_run_bag(path)
    return str(path)


def _results(tmp: Path) -> str:
    (tmp / "in").mkdir(exist_ok=True)
    return results_dir(tmp / "in")


# command -> argv writing the file `out` (a path to a file) or into the folder `dir`
FileCommand = Callable[[Path, Path], list[str]]
FILE_COMMANDS: dict[str, tuple[FileCommand, str]] = {  # and the output's file name
    "bag-recover": (lambda t, out: ["bag", "recover", _bag(t), "-o", str(out), "-f"],
                    "out.mcap"),
    "render": (lambda t, out: ["render", MAZE, "--out", str(out)], "out.png"),
    "world-generate": (lambda t, out: ["world", "generate", "--seed", "1", "--out", str(out)],
                       "out.yaml"),
    "run-save-paratope": (lambda t, out: ["run", "--world", MAZE, "--paratope", P1,
                                          "--timeout", "2", "--save-paratope", str(out)],
                          "out.csv"),
}
DIR_COMMANDS: dict[str, tuple[Callable[[Path, Path], list[str]], str]] = {
    # the folder's file that is made a full device in the ENOSPC case
    "bag-report": (lambda t, d: ["bag", "report", _bag(t), "--out", str(d)], "summary.json"),
    "report": (lambda t, d: ["report", _results(t), "--out", str(d)], "report.md"),
}


def run_cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err, err
    return code, err.splitlines()[-1] if err else ""


def files_in(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


@pytest.mark.parametrize("command", list(FILE_COMMANDS))
def test_full_device_is_an_error(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                 command: str) -> None:
    make, name = FILE_COMMANDS[command]
    out = tmp_path / name  # the full device under the name the command expects
    out.symlink_to(FULL)
    code, line = run_cli(make(tmp_path, out), capsys)
    assert code == 2, line
    assert str(out) in line and "No space left on device" in line, line
    assert out.is_symlink() and stat.S_ISCHR(FULL.stat().st_mode)  # written in place
    assert not list(tmp_path.glob("*.partial*"))


@pytest.mark.parametrize("command", list(FILE_COMMANDS))
def test_read_only_folder_is_an_error(tmp_path: Path, readonly: Path,
                                      capsys: pytest.CaptureFixture[str], command: str) -> None:
    make, name = FILE_COMMANDS[command]
    code, line = run_cli(make(tmp_path, readonly / name), capsys)
    assert code == 2, line
    assert str(readonly) in line, line
    assert files_in(readonly) == []  # no partial output


@pytest.mark.parametrize("command", list(DIR_COMMANDS))
def test_full_device_in_an_output_folder_is_an_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str
) -> None:
    make, name = DIR_COMMANDS[command]
    out = tmp_path / "out"
    out.mkdir()
    (out / name).symlink_to(FULL)
    code, line = run_cli(make(tmp_path, out), capsys)
    assert code == 2, line
    assert str(out / name) in line and "No space left on device" in line, line
    assert not [n for n in files_in(out) if ".partial" in n]


@pytest.mark.parametrize("command", list(DIR_COMMANDS))
def test_read_only_output_folder_is_an_error(
    tmp_path: Path, readonly: Path, capsys: pytest.CaptureFixture[str], command: str
) -> None:
    make, _ = DIR_COMMANDS[command]
    code, line = run_cli(make(tmp_path, readonly), capsys)
    assert code == 2, line
    assert str(readonly) in line, line
    assert files_in(readonly) == []


WRITER_SCRIPT = """
import os, resource, signal, sys
from idiotypic_robot.bag import qos
from idiotypic_robot.bag.writer import BagWriter
from idiotypic_robot.errors import InputError
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # EFBIG instead of a kill past the size limit
resource.setrlimit(resource.RLIMIT_FSIZE, (64 * 1024, 64 * 1024))
w = BagWriter(sys.argv[1], chunk_size=1 << 30, flush_period=1e9, min_free=0)
w.add_topic("/blob", "std_msgs/msg/String", [qos.default_profile()])
for i in range(64):
    w.write("/blob", os.urandom(16384), i, i)  # 1 MiB in all (incompressible), held in memory
try:
    w.close()
except InputError as exc:
    print(exc, file=sys.stderr)
    sys.exit(2)
"""


def test_bag_writer_close_that_cannot_write_names_the_bag_partial(tmp_path: Path) -> None:
    """The recorder's close: its bag streams to its final name, so a close that fails (here
    the file-size limit, EFBIG) is one line naming the file as partial and how to recover."""
    bag = tmp_path / "live.mcap"
    res = subprocess.run([sys.executable, "-c", WRITER_SCRIPT, str(bag)], capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 2, res.stderr
    line = res.stderr.strip()
    assert line.count("\n") == 0 and "Traceback" not in line, line
    assert f"bag output {bag}: partial" in line and "File too large" in line, line
    assert f"idiotypic bag recover {bag}" in line, line


def test_bag_writer_on_a_full_device_is_an_error() -> None:
    from idiotypic_robot.bag.writer import BagWriter
    from idiotypic_robot.outputs import WriteError

    with pytest.raises(WriteError, match="No space left on device"):
        BagWriter(FULL, overwrite=True, min_free=0).close()
