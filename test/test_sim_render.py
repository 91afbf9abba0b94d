"""`idiotypic render`: world pictures, a run's trajectory, bad run files."""

import json

import pytest

from idiotypic_robot.cli.main import main
from idiotypic_robot.cli.render import read_run
from idiotypic_robot.errors import InputError
from idiotypic_robot.paths import world_path


def _png_size(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def test_render_world(tmp_path):
    out = tmp_path / "maze.png"
    assert main(["render", str(world_path("maze.yaml")), "--out", str(out)]) == 0
    w, h = _png_size(out)
    assert w > 800 and h > 500


def test_render_run_with_stalls(tmp_path):
    traj = [[0.1 * i, 1.2 + 0.05 * i, 1.2, 0.0, [0, 3, 10, 15][i // 10]] for i in range(40)]
    sels = [{"period": p, "t": 1.0 * p, "dominant": d, "stage1_winner": 0, "winner": 0,
             "reward": 0.1} for p, d in enumerate([3, 5, 6, 1])]
    run = tmp_path / "run.json"
    run.write_text(json.dumps({"finished": False, "t": 4.0, "trajectory": traj,
                               "selections": sels}))
    plain = tmp_path / "plain.png"
    out = tmp_path / "run.png"
    assert main(["render", str(world_path("maze.yaml")), "--out", str(plain)]) == 0
    assert main(["render", str(world_path("maze.yaml")), "--run", str(run), "--out",
                 str(out)]) == 0
    assert out.read_bytes() != plain.read_bytes()
    assert len(read_run(str(run))["selections"]) == 4


@pytest.mark.parametrize(("content", "fragment"), [
    ("{", "not valid JSON"),
    ("[]", "expected a JSON object"),
    ('{"selections": []}', "'trajectory'"),
    ('{"trajectory": [[0, 1, 2, 3]]}', "'trajectory[0]'"),
    ('{"trajectory": [], "selections": [{"dominant": 5}]}', "'selections[0].t'"),
])
def test_bad_run_file(tmp_path, content, fragment):
    run = tmp_path / "bad.json"
    run.write_text(content)
    with pytest.raises(InputError, match=fragment.replace("[", r"\[").replace("]", r"\]")):
        read_run(str(run))


def test_bad_arguments_exit_2(tmp_path, capsys):
    assert main(["render", str(tmp_path / "none.yaml"), "--out", str(tmp_path / "a.png")]) == 2
    assert "none.yaml" in capsys.readouterr().err
    assert main(["render", str(world_path("maze.yaml")), "--out", str(tmp_path / "a.jpg")]) == 2
    assert "--out" in capsys.readouterr().err
