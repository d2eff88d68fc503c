"""Figures of `granular run`: PNG + the numbers behind them as JSON; without
matplotlib the run still completes and says the figures were skipped."""

import json

import pytest

import granular.study.figures as figures_mod
from granular.study.figures import MATPLOTLIB_MISSING
from granular.study.run import run_scene
from granular.study.scenes import parse_scene

SCENE = """
[model]
width = 6
[observables]
compute = ["D_y", "growth_statistics", "P_h", "stress_distribution", "network_picture"]
heights = [0, 4]
log_bins = [-20.0, 30.0, 1.0]
bonds = 4
[sweep]
H = [5, 8]
overconstraint = [0.0, 0.2]
samples = 2
seed = 13
"""


def test_figures_and_their_numbers(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    scene = parse_scene(SCENE)
    res = run_scene(scene, tmp_path, figures=True)
    names = sorted(p.rsplit("/", 1)[-1] for p in res.figures)
    assert names == ["D_y_vs_H.png", "P_h.png", "network.png", "stress.png"]
    for p in res.figures:
        png = tmp_path / "figures" / p.rsplit("/", 1)[-1]
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 2000
        assert png.with_suffix(".json").exists()
    assert "figures:" in capsys.readouterr().out
    dy = json.loads((tmp_path / "figures" / "D_y_vs_H.json").read_text())
    for ov in scene.overconstraint:
        rows = [r for r in res.rows if r["overconstraint"] == ov]
        assert dy[f"O_v={ov:g}"]["H"] == [r["H"] for r in rows]
        assert dy[f"O_v={ov:g}"]["mean_log_Dy"] == [r["mean_log_Dy"] for r in rows]
    net = json.loads((tmp_path / "figures" / "network.json").read_text())
    # the smallest H, largest O_v point: overconstrained regions drawn
    assert net["H"] == 5 and net["overconstraint"] == 0.2 and net["overconstrained_bonds"] > 0
    assert net["max_abs_displacement"] > net["min_nonzero_displacement"] > 0
    ph = json.loads((tmp_path / "figures" / "P_h.json").read_text())
    assert set(ph) == {"point 0", "point 1", "point 2", "point 3"}


def test_without_matplotlib_the_run_completes(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(figures_mod, "_pyplot", lambda: None)
    called = []
    monkeypatch.setattr(figures_mod, "network_picture_data",
                        lambda *a: called.append(a))       # nothing computed for figures
    res = run_scene(parse_scene(SCENE), tmp_path)
    assert res.figures == () and not called
    assert MATPLOTLIB_MISSING in capsys.readouterr().out
    assert (tmp_path / "results.csv").exists() and not (tmp_path / "figures").exists()
    meta = json.loads((tmp_path / "run.json").read_text())
    assert meta["status"] == "complete" and meta["figures"] == []


def _dy_rows(growing_b):
    rows = []
    for ov, grow in ((0.0, [1.0, 2.0]), (0.2, growing_b)):
        for H, m, g in zip((8, 16), (1.0, 1.5), grow):
            rows.append({"H": H, "overconstraint": ov, "mean_log_Dy": m, "sem_log_Dy": 0.1,
                         "mean_log_Dy_growing": g, "n_zero_Dy": 0})
    return rows


def test_dy_vs_h_legend_has_no_entry_without_a_line():
    plt = figures_mod._pyplot()
    if plt is None:
        pytest.skip("matplotlib missing")
    from types import SimpleNamespace
    scene = SimpleNamespace(overconstraint=[0.0, 0.2])
    nan = float("nan")
    fig, data = figures_mod._dy_vs_h(plt, scene, _dy_rows([nan, nan]))
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    plt.close(fig)
    assert "growing, O_v = 0" in labels and "growing, O_v = 0.2" not in labels
    assert data["O_v=0.2"]["mean_log_Dy_growing"] == [None, None] and "note" in data["O_v=0.2"]
    fig, _ = figures_mod._dy_vs_h(plt, scene, _dy_rows([nan, 3.0]))
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    plt.close(fig)
    assert "growing, O_v = 0.2" in labels


def test_elastic_roundoff_responses_count_as_zeros():
    """O_v > 0: a response with D_y below CHECK_RTOL^2 (every |dy| below the
    elastic solve's accuracy for dl = 1) is a zero, not a sample of ln D_y;
    at O_v = 0 (exact propagation) only -inf is a zero."""
    import math
    from types import SimpleNamespace

    from granular.model.elastic_response import CHECK_RTOL
    from granular.study.results import summarise
    scene = SimpleNamespace(observables=("D_y", "growth_statistics"))
    below = 2 * math.log(CHECK_RTOL) - 1.0          # e.g. -70: roundoff of a zero response
    recs = [{"log_Dy": [1.0, 2.0, below], "grows": [True, False, False]}]
    for ov, n_zero, mean in ((0.2, 1, 1.5), (0.0, 0, (3.0 + below) / 3)):
        pp = SimpleNamespace(index=0, H=8, width=8, overconstraint=ov)
        row = summarise(scene, pp, recs, {})
        assert row["n_zero_Dy"] == n_zero
        assert row["mean_log_Dy"] == pytest.approx(mean, rel=1e-12)
    recs = [{"log_Dy": [1.0, 2.0 * math.log(CHECK_RTOL) + 1.0], "grows": [True, False]}]
    row = summarise(scene, SimpleNamespace(index=0, H=8, width=8, overconstraint=0.2), recs, {})
    assert row["n_zero_Dy"] == 0
