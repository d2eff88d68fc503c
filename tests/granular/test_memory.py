"""The size guard: piles, lean piles and scenes whose estimated memory is
above the limit are refused before anything is allocated or written."""

import pytest

from granular import LeanPile, TriangularPile
from granular._validation import pile_memory
from granular.study.cli import main
from granular.study.planner import plan
from granular.study.run import run_scene
from granular.study.scenes import parse_scene
from rigidity.exceptions import InvalidInputError, MemoryLimitError
from rigidity.memory import ENV_VAR, check_memory, memory_limit, parse_bytes

HUGE = '[model]\nH = 1000000\n[observables]\ncompute = ["D_y"]\n[sweep]\nsamples = 1\n'


def test_pile_constructors_refuse_huge_sizes():
    with pytest.raises(MemoryLimitError, match=r"TriangularPile\(H=1000000.*TiB.*limit"):
        TriangularPile(10**6)
    with pytest.raises(MemoryError):                  # a MemoryError to generic handlers
        TriangularPile(10**6)
    with pytest.raises(MemoryLimitError, match=r"LeanPile\(H=1000000"):
        LeanPile(10**6, width=10**6)


def test_limit_from_environment_and_argument(monkeypatch):
    est = pile_memory(64, 64)
    monkeypatch.setenv(ENV_VAR, str(est // 2))
    assert memory_limit() == est // 2
    with pytest.raises(MemoryLimitError, match="H=64"):
        TriangularPile(64)
    monkeypatch.setenv(ENV_VAR, "none")
    assert TriangularPile(64).H == 64
    check_memory(10**30, "anything", limit="none")
    with pytest.raises(InvalidInputError, match="memory limit"):
        parse_bytes("lots")
    assert parse_bytes("1.5 GiB") == 1.5 * 2**30 and parse_bytes("2kB") == 2000


def test_scene_plans_then_run_refuses_before_writing(tmp_path):
    scene = parse_scene(HUGE)
    p = plan(scene)                                   # planning is free
    assert p.points[0].memory > 2**40 and "TiB" in p.describe()
    out = tmp_path / "out"
    with pytest.raises(MemoryLimitError, match=r"point 0 \(H = 1000000, W = 1000000"):
        run_scene(scene, out, quiet=True)
    assert not out.exists()
    # overridable
    small = parse_scene(HUGE.replace("1000000", "8"))
    with pytest.raises(MemoryLimitError):
        run_scene(small, tmp_path / "o2", quiet=True, memory_limit=1000)


def test_cli_reports_the_estimate(tmp_path, capsys):
    f = tmp_path / "huge.toml"
    f.write_text(HUGE)
    assert main(["run", str(f), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "point 0" in err and "TiB" in err and "ISOSTATIC_MEMORY_LIMIT" in err
    assert main(["run", str(f), "--out", str(tmp_path / "o"), "--quiet",
                 "--memory-limit", "bad"]) == 2
