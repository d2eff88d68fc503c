"""Scene validation (errors name the key and its line) and the planner
(which steps run, and that the runner really runs only those)."""

import sys

import numpy as np
import pytest

import granular.model.elastic_response as oc
import granular.model.pile as pile_mod
import granular.study.run as run_mod
from granular import TriangularPile
from granular.exceptions import SceneError
from granular.observables import DisplacementHistogramEnsemble
from granular.study.planner import STEPS, plan
from granular.study.scenes import OBSERVABLES, PLANNED_OBSERVABLES, SCHEMA, load_scene, parse_scene
from rigidity.exceptions import RigidityError


def _line_marked(text):
    """1-based line carrying the ``# <-`` marker."""
    for n, line in enumerate(text.splitlines(), 1):
        if "# <-" in line:
            return n
    raise AssertionError("no marker")


BAD = {
    "unknown key": ("model.heigth", """
[model]
H = 8
heigth = 3   # <-
[observables]
compute = ["D_y"]
"""),
    "unknown table": ("modle", """
[modle]   # <-
H = 8
[observables]
compute = ["D_y"]
"""),
    "wrong type": ("model.H", """
[model]
H = "8"   # <-
[observables]
compute = ["D_y"]
"""),
    "wrong list type": ("sweep.H", """
[observables]
compute = ["D_y"]
[sweep]
samples = 2
H = [8, 16.5]   # <-
"""),
    "unknown observable": ("observables.compute", """
[model]
H = 8
[observables]
compute = ["D_y", "Dy"]   # <-
"""),
    "identity of an overconstrained pile": ("sweep.overconstraint", """
[model]
H = 8
[observables]
compute = ["response_identity"]
[sweep]
overconstraint = [0.0, 0.1]   # <-
"""),
    "heights beyond H": ("observables.heights", """
[observables]
compute = ["P_h"]
heights = [0, 8]   # <-
[sweep]
H = [8, 16]
"""),
    "H twice": ("sweep.H", """
[model]
H = 8
[observables]
compute = ["D"]
[sweep]
H = [4, 8]   # <-
"""),
    "gravity off": ("effects.gravity", """
[model]
H = 8
[effects]
gravity = false   # <-
[observables]
compute = ["D"]
"""),
    "bond response with a point overload": ("effects.perturbation", """
[model]
H = 8
[effects]
perturbation = "point_overload"   # <-
[observables]
compute = ["D"]
"""),
    "overload response without the overload": ("observables.compute", """
[model]
H = 8
[observables]
compute = ["overload_response"]   # <-
"""),
    "overload site outside the smallest pile": ("effects.overload_site", """
[effects]
perturbation = "point_overload"
overload_site = [8, 0]   # <-
[observables]
compute = ["overload_response"]
[sweep]
H = [8, 16]
"""),
    "overload key with a bond stretch": ("effects.overload", """
[model]
H = 8
[effects]
overload = 2.0   # <-
[observables]
compute = ["D_y"]
"""),
    "unknown perturbation": ("effects.perturbation", """
[model]
H = 8
[effects]
perturbation = "shear"   # <-
[observables]
compute = ["D_y"]
"""),
    "critical scale without mismatches": ("observables.compute", """
[model]
H = 8
overconstraint = 0.1
[observables]
compute = ["critical_scale"]   # <-
"""),
    "critical scale of an isostatic point": ("sweep.overconstraint", """
[model]
H = 8
[effects]
polydispersity = 0.002
[observables]
compute = ["critical_scale"]
[sweep]
overconstraint = [0.0, 0.1]   # <-
"""),
    "polydispersity unused": ("effects.polydispersity", """
[model]
H = 8
overconstraint = 0.1
[effects]
polydispersity = 0.002   # <-
[observables]
compute = ["D_y"]
"""),
    "O_v_of_I without I": ("observables.compute", """
[model]
H = 8
[effects]
polydispersity = 0.2
[observables]
compute = ["O_v_of_I"]   # <-
"""),
    "O_v_of_I without polydispersity": ("observables.compute", """
[model]
H = 8
[observables]
compute = ["O_v_of_I"]   # <-
[sweep]
I = [1.0]
"""),
    "O_v_of_I of an overconstrained pile": ("model.overconstraint", """
[model]
H = 8
overconstraint = 0.1   # <-
[effects]
polydispersity = 0.2
[observables]
compute = ["O_v_of_I"]
[sweep]
I = [1.0]
"""),
    "O_v_of_I with bilateral contacts": ("effects.unilateral_contacts", """
[model]
H = 8
[effects]
polydispersity = 0.2
unilateral_contacts = false   # <-
[observables]
compute = ["O_v_of_I"]
[sweep]
I = [1.0]
"""),
    "O_v_of_I with non-unit weight": ("model.weight", """
[model]
H = 8
weight = 2.0   # <-
[effects]
polydispersity = 0.2
[observables]
compute = ["O_v_of_I"]
[sweep]
I = [1.0]
"""),
    "D_y_of_I without I": ("observables.compute", """
[model]
H = 8
[effects]
polydispersity = 0.2
[observables]
compute = ["D_y_of_I"]   # <-
"""),
    "D_y_of_I without polydispersity": ("observables.compute", """
[model]
H = 8
[observables]
compute = ["D_y_of_I"]   # <-
[sweep]
I = [1.0]
"""),
    "D_y_of_I of an overconstrained pile": ("sweep.overconstraint", """
[model]
H = 8
[effects]
polydispersity = 0.2
[observables]
compute = ["D_y_of_I"]
[sweep]
I = [1.0]
overconstraint = [0.0, 0.1]   # <-
"""),
    "D_y_of_I with bilateral contacts": ("effects.unilateral_contacts", """
[model]
H = 8
[effects]
polydispersity = 0.2
unilateral_contacts = false   # <-
[observables]
compute = ["D_y_of_I", "D_y"]
[sweep]
I = [1.0]
"""),
    "D_y_of_I with non-unit stiffness": ("model.stiffness", """
[model]
H = 8
stiffness = 3.0   # <-
[effects]
polydispersity = 0.2
[observables]
compute = ["D_y_of_I"]
[sweep]
I = [inf]
"""),
    "D_y_of_I with I = 0": ("sweep.I", """
[model]
H = 8
[effects]
polydispersity = 0.2
[observables]
compute = ["D_y_of_I"]
[sweep]
I = [0.0, inf]   # <-
"""),
    "I not positive": ("sweep.I", """
[model]
H = 8
[effects]
polydispersity = 0.2
[observables]
compute = ["O_v_of_I"]
[sweep]
I = [1.0, 0.0]   # <-
"""),
    "I without O_v_of_I": ("sweep.I", """
[model]
H = 8
[observables]
compute = ["D_y"]
[sweep]
I = [1.0]   # <-
"""),
    "unilateral contacts without O_v_of_I": ("effects.unilateral_contacts", """
[model]
H = 8
[effects]
unilateral_contacts = true   # <-
[observables]
compute = ["D_y"]
"""),
    "integer identity with non-unit weight": ("numerics.identity_precision", """
[model]
H = 8
weight = 0.5
[observables]
compute = ["response_identity"]
[numerics]
identity_precision = "integer"   # <-
"""),
    "identity precision without the identity": ("numerics.identity_precision", """
[model]
H = 8
[observables]
compute = ["D_y"]
[numerics]
identity_precision = "float"   # <-
"""),
    "unknown identity precision": ("numerics.identity_precision", """
[model]
H = 8
[observables]
compute = ["response_identity"]
[numerics]
identity_precision = "rational"   # <-
"""),
    "overconstraints flag contradicts": ("effects.overconstraints", """
[model]
H = 8
[effects]
overconstraints = true   # <-
[observables]
compute = ["D"]
"""),
    "exact precision when overconstrained": ("numerics.precision", """
[model]
H = 8
overconstraint = 0.1
[observables]
compute = ["D_y"]
[numerics]
precision = "exact"   # <-
"""),
    "odd width": ("model.width", """
[model]
H = 8
width = 7   # <-
[observables]
compute = ["D"]
"""),
    "too many bonds": ("observables.bonds", """
[model]
H = 8
width = 4
[observables]
compute = ["D"]
bonds = 9   # <-
"""),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_invalid_scene_names_key_and_line(case):
    key, text = BAD[case]
    with pytest.raises(SceneError) as info:
        parse_scene(text, source="bad.toml")
    err = info.value
    line = _line_marked(text)
    assert err.key == key
    assert err.line == line
    assert f"bad.toml:{line}:" in str(err) and key in str(err)
    assert isinstance(err, ValueError) and isinstance(err, RigidityError)


def test_missing_required_and_toml_syntax():
    with pytest.raises(SceneError, match="H is required"):
        parse_scene('[observables]\ncompute = ["D"]')
    with pytest.raises(SceneError, match="compute"):
        parse_scene("[model]\nH = 4")
    with pytest.raises(SceneError, match="invalid TOML.*line 2"):
        parse_scene('[model]\nH = = 4\n')


def test_scenes_are_data_only(tmp_path):
    marker = tmp_path / "executed"
    text = (f'[model]\nH = "__import__(\'os\').system(\'touch {marker}\')"\n'
            '[observables]\ncompute = ["D"]\n')
    with pytest.raises(SceneError, match="must be a integer"):
        parse_scene(text)
    assert not marker.exists()


def test_O_v_of_I_is_wired_and_identity_precision_resolves():
    assert "O_v_of_I" in OBSERVABLES and not set(PLANNED_OBSERVABLES) & set(OBSERVABLES)
    s = parse_scene('[model]\nH = 6\n[effects]\npolydispersity = 0.1\n'
                    '[observables]\ncompute = ["O_v_of_I"]\n[sweep]\nI = [1.0, inf]\n')
    assert s.I == (1.0, float("inf")) and s.dR == 0.1 and s.unilateral_contacts
    ident = '[model]\nH = 6\n{w}[observables]\ncompute = ["response_identity"]\n{n}'
    res = {(w, n): parse_scene(ident.format(w=w, n=n)).identity_precision
           for w in ("", "weight = 2.0\n")
           for n in ("", '[numerics]\nprecision = "exact"\n',
                     '[numerics]\nidentity_precision = "float"\n')}
    assert res == {("", ""): "integer", ("", '[numerics]\nprecision = "exact"\n'): "integer",
                   ("", '[numerics]\nidentity_precision = "float"\n'): "float",
                   ("weight = 2.0\n", ""): "float",
                   ("weight = 2.0\n", '[numerics]\nprecision = "exact"\n'): "exact",
                   ("weight = 2.0\n", '[numerics]\nidentity_precision = "float"\n'): "float"}


def test_schema_and_builtin_scenes_load():
    from pathlib import Path

    from granular.study.cli import DEFAULT_SCENE
    here = Path(__file__).resolve().parents[3] / "examples" / "scenes"
    scenes = sorted(here.glob("*.toml"))
    names = {p.stem for p in scenes}
    assert {"default", "fig2a_Dy_vs_H", "fig2b_Ph", "stress", "identity", "pantograph",
            "point_overload", "critical_scale", "stiff_limit", "D_y_of_I"} <= names
    asked = set()
    for p in scenes:
        s = load_scene(p)
        asked |= set(s.observables)
        assert set(s.observables) <= set(OBSERVABLES)
        assert plan(s).n_samples == len(s.points) * s.samples
    assert asked == set(OBSERVABLES)          # every observable has a built-in scene
    assert "compute" in SCHEMA["observables"]
    # the packaged default scene (what `python -m granular` runs) is the example file
    assert DEFAULT_SCENE.read_text() == (here / "default.toml").read_text()
    stiff = load_scene(here / "stiff_limit.toml")
    assert stiff.H == (8,) and stiff.samples == 2 and float("inf") in stiff.I
    assert {p.steps for p in plan(stiff).points} == {("stiff_pile",)}
    assert load_scene(here / "identity.toml").identity_precision == "integer"
    assert plan(load_scene(here / "fig2b_Ph.toml")).runs("response_streaming")
    fig2a = load_scene(here / "fig2a_Dy_vs_H.toml")
    assert len(fig2a.overconstraint) > 1 and 0.0 in fig2a.overconstraint


def _scene(compute, extra="", H=8, over=0.0, numerics="", effects="", sweep=""):
    return parse_scene(f"[model]\nH = {H}\nwidth = 6\noverconstraint = {over}\n"
                       f"[effects]\n{effects}\n"
                       f"[observables]\ncompute = {compute!r}\n{extra}\n"
                       f"[numerics]\n{numerics}\n[sweep]\nseed = 5\n{sweep}\n"
                       .replace("'", '"'))


SCENES = {
    "D_y isostatic": _scene(["D_y"]),
    "D and growth": _scene(["D", "growth_statistics"], "bonds = 5"),
    "P_h": _scene(["P_h", "D_y"], "heights = [0, 7]\nlog_bins = [-20.0, 40.0, 1.0]"),
    "P_h only": _scene(["P_h"], "heights = [0, 3, 7]\nlog_bins = [-20.0, 40.0, 1.0]"),
    "P_h field": _scene(["P_h", "D_y"], "heights = [0, 7]\nlog_bins = [-20.0, 40.0, 1.0]",
                        numerics="streaming = false"),
    "no streaming": _scene(["D_y"], numerics="streaming = false"),
    "exact": _scene(["D_y"], numerics='precision = "exact"'),
    "decomposition": _scene(["decomposition_summary"]),
    "stress isostatic": _scene(["stress_distribution"]),
    "stress overconstrained": _scene(["stress_distribution"], over=0.2),
    "D_y overconstrained local": _scene(["D_y"], over=0.2),
    "D_y overconstrained full": _scene(["D_y", "decomposition_summary"], over=0.2,
                                       numerics='method = "full"'),
    "identity": _scene(["response_identity"], "bonds = 3"),
    "identity float": _scene(["response_identity"], "bonds = 3",
                             numerics='identity_precision = "float"'),
    "O_v(I)": _scene(["O_v_of_I"], effects="polydispersity = 0.1", sweep="I = [1.0, inf]"),
    "D_y(I)": _scene(["D_y_of_I"], effects="polydispersity = 0.1", sweep="I = [1.0, inf]"),
    "D_y(I), O_v(I) and D": _scene(["D_y_of_I", "O_v_of_I", "D"], effects="polydispersity = 0.1",
                                   sweep="I = [10.0]"),
    "O_v(I) and D_y": _scene(["O_v_of_I", "D_y"], effects="polydispersity = 0.1",
                             sweep="I = [10.0]"),
    "overload isostatic": _scene(["overload_response"], effects='perturbation = "point_overload"'),
    "overload overconstrained": _scene(["overload_response"], over=0.2,
                                       effects='perturbation = "point_overload"'),
    "critical scale": _scene(["critical_scale"], over=0.2, effects="polydispersity = 0.002"),
    "critical scale and decomposition": _scene(["critical_scale", "decomposition_summary"],
                                               over=0.2, effects="polydispersity = 0.002"),
    "pantograph": _scene(["pantograph_density"]),
    "picture": _scene(["network_picture"]),
}


def test_plan_steps():
    steps = {k: plan(s).points[0].steps for k, s in SCENES.items()}
    assert steps["D_y isostatic"] == ("build_pile", "response_streaming", "response_summary")
    # P_h alone (or with D_y) streams: binned inside the propagation, no field
    assert steps["P_h only"] == ("build_pile", "response_streaming", "P_h_histogram")
    assert "response_streaming" in steps["P_h"] and "response_field" not in steps["P_h"]
    assert "response_field" in steps["P_h field"] and "response_streaming" not in steps["P_h field"]
    assert "response_field" in steps["no streaming"]
    # O_v(I): stiff_pile builds and decomposes its own pile; nothing else runs
    assert steps["O_v(I)"] == ("stiff_pile",)
    assert steps["O_v(I) and D_y"] == ("build_pile", "stiff_pile", "response_streaming",
                                       "response_summary")
    assert plan(SCENES["O_v(I)"]).after_steps == ("figures",)
    # D_y(I): its own step on the same kind of pile; with O_v(I) both, with D the S/R/L pile too
    assert steps["D_y(I)"] == ("stiff_response",)
    assert steps["D_y(I), O_v(I) and D"] == ("build_pile", "stiff_pile", "stiff_response",
                                             "response_streaming", "response_summary")
    assert "D_y_vs_I" in plan(SCENES["D_y(I)"]).after[0][1]
    assert "response_field" in steps["exact"]
    assert steps["pantograph"] == ("build_pile", "pantograph_motifs")
    assert steps["picture"] == ("build_pile",)      # the picture is drawn once, after the sweep
    assert steps["overload isostatic"] == ("build_pile", "network", "overload_forces",
                                           "overload_displacements")
    assert steps["critical scale"] == ("build_pile", "network", "decompose",
                                       "stiffness_scaling")
    for k, st in steps.items():
        assert (st[0] == "build_pile") == (k not in ("O_v(I)", "D_y(I)")), k
        assert ("stiff_pile" in st) == ("O_v(I)" in k), k
        assert ("stiff_response" in st) == k.startswith("D_y(I)"), k
        assert list(st) == sorted(st, key=STEPS.index)      # execution order
        want_dec = k in ("decomposition", "D_y overconstrained local",
                         "D_y overconstrained full") or k.startswith("critical")
        assert ("decompose" in st) == want_dec, k
        assert ("stress_histogram" in st) == k.startswith("stress"), k
        assert ("elastic_forces" in st) == (k in ("stress overconstrained",
                                                  "overload overconstrained")), k
        assert ("local_solver" in st) == (k == "D_y overconstrained local"), k
        assert ("P_h_histogram" in st) == k.startswith("P_h"), k
        assert ("stiffness_scaling" in st) == k.startswith("critical"), k
        assert ("overload_forces" in st) == k.startswith("overload"), k
        assert ("pantograph_motifs" in st) == (k == "pantograph"), k
    for k in ("decomposition", "stress isostatic", "stress overconstrained", "identity",
              "overload isostatic", "critical scale", "pantograph", "picture", "O_v(I)", "D_y(I)"):
        assert not {"response_streaming", "response_field"} & set(steps[k]), k
    assert "network" not in steps["stress isostatic"]
    text = plan(SCENES["D_y isostatic"]).describe()
    assert "response_streaming" in text and "skipped:" in text and "decompose" in text
    assert "after the sweep: nothing" in text
    after = {k: plan(s).after_steps for k, s in SCENES.items()}
    assert after["picture"] == ("network_picture", "figures")
    assert after["P_h"] == ("figures",) and after["stress isostatic"] == ("figures",)
    assert after["D_y isostatic"] == ()         # a single H: no D_y-vs-H figure
    assert plan(SCENES["picture"]).runs("network_picture")
    assert not plan(SCENES["D_y isostatic"]).runs("network_picture")


@pytest.fixture
def counters(monkeypatch):
    """Count, per planner step, the calls the runner really makes."""
    c = dict.fromkeys(STEPS, 0)

    def wrap(obj, name, step, pred=None):
        orig = getattr(obj, name)

        def f(*a, **k):
            if pred is None or pred(a, k):
                c[step] += 1
            return orig(*a, **k)
        monkeypatch.setattr(obj, name, f)

    # the stiff pile's own candidate network (inside stiff_pile) is not the step "network"
    wrap(TriangularPile, "network", "network",
         lambda a, k: sys._getframe(2).f_globals["__name__"] not in (
             "granular.observables.stiff_limit", "granular.observables.stiff_response"))
    wrap(run_mod, "decompose", "decompose")
    wrap(oc, "decompose", "decompose")
    wrap(oc.LocalSolver, "__init__", "local_solver")
    wrap(pile_mod, "solve_elastic", "elastic_forces", lambda a, k: k.get("loads") is not None)
    orig_response = TriangularPile.response

    def response(self, *a, **k):
        if sys._getframe(1).f_code.co_name == "compute_sample":   # the runner's own calls
            c["response_streaming" if k.get("streaming") else "response_field"] += 1
        return orig_response(self, *a, **k)
    monkeypatch.setattr(TriangularPile, "response", response)
    wrap(DisplacementHistogramEnsemble, "add", "P_h_histogram")
    wrap(run_mod, "stiffness_scaling", "stiffness_scaling")
    wrap(run_mod, "overload_forces", "overload_forces")
    wrap(run_mod, "floor_reactions", "overload_forces")
    wrap(run_mod, "solve_elastic", "overload_displacements")
    wrap(run_mod, "amplifying_motifs", "pantograph_motifs")
    wrap(run_mod, "stress_distribution", "stress_histogram")
    wrap(run_mod, "response_identities", "response_identity")
    wrap(run_mod, "sample_pile", "build_pile")
    wrap(run_mod, "overconstraint_sweep", "stiff_pile")
    wrap(run_mod, "stiff_pile_responses", "stiff_response")
    return c


@pytest.mark.parametrize("name", sorted(SCENES))
def test_runner_runs_only_planned_steps(name, counters):
    scene = SCENES[name]
    pp = plan(scene).points[0]
    rec = run_mod.compute_sample(scene, pp, 0)
    for step in ("build_pile", "stiff_pile", "stiff_response", "network", "decompose",
                 "local_solver", "elastic_forces",
                 "stiffness_scaling", "overload_forces", "overload_displacements",
                 "response_streaming", "response_field", "P_h_histogram",
                 "stress_histogram", "response_identity", "pantograph_motifs"):
        assert (counters[step] > 0) == pp.runs(step), (name, step, counters)
    n_resp = counters["response_streaming"] + counters["response_field"]
    if n_resp:
        assert n_resp == len(rec["bonds"]) == len(rec["log_Dy"])
    assert ("decomposition" in rec) == pp.runs("decomposition_summary")
    assert ("P_h" in rec) == pp.runs("P_h_histogram")
    assert ("critical" in rec) == pp.runs("stiffness_scaling")
    assert ("overload" in rec) == pp.runs("overload_forces")
    assert ("pantograph" in rec) == pp.runs("pantograph_motifs")
    assert ("stiff" in rec) == pp.runs("stiff_pile")
    assert ("stiff_response" in rec) == pp.runs("stiff_response")
    if "identity" in rec:
        assert rec["identity"]["precision"] == scene.identity_precision
    if name.startswith("critical"):            # one pebble game, shared
        assert counters["decompose"] == 1
    assert counters["elastic_forces"] <= 1


def test_sample_independent_of_order():
    scene = parse_scene('[model]\nH = 8\n[observables]\ncompute = ["D_y"]\nbonds = 4\n'
                        "[sweep]\nsamples = 3\nseed = 9\n")
    pp = plan(scene).points[0]
    fwd = [run_mod.compute_sample(scene, pp, s) for s in range(3)]
    back = [run_mod.compute_sample(scene, pp, s) for s in reversed(range(3))][::-1]
    assert fwd == back
    assert fwd[0]["log_Dy"] != fwd[1]["log_Dy"] or fwd[0]["bonds"] != fwd[1]["bonds"]
    assert np.isfinite([x for x in fwd[0]["log_Dy"] if x != -np.inf]).all()


def test_streamed_P_h_equals_the_field_path():
    """The streaming plan (P_h binned inside the propagation) gives the same
    record as the field path, count for count."""
    text = ('[model]\nH = 12\nwidth = 8\n[observables]\ncompute = ["P_h", "D_y"]\n'
            'heights = [0, 4, 11]\nlog_bins = [-30.0, 30.0, 0.5]\n[numerics]\n{}\n'
            '[sweep]\nseed = 11\nsamples = 3\n')
    streamed, field = parse_scene(text.format("")), parse_scene(text.format("streaming = false"))
    assert plan(streamed).runs("response_streaming") and not plan(streamed).runs("response_field")
    assert plan(field).runs("response_field") and not plan(field).runs("response_streaming")
    for s in range(3):
        a = run_mod.compute_sample(streamed, plan(streamed).points[0], s)
        b = run_mod.compute_sample(field, plan(field).points[0], s)
        assert a["P_h"] == b["P_h"] and a["log_Dy"] == b["log_Dy"]
        assert sum(map(sum, a["P_h"]["positive"])) + sum(map(sum, a["P_h"]["negative"])) > 0
        # every site of each height counted once per perturbed bond: nothing dropped
        per_h = (np.sum(a["P_h"]["positive"], 1) + np.sum(a["P_h"]["negative"], 1)
                 + np.asarray(a["P_h"]["zeros"]) + np.sum(a["P_h"]["below"], 1)
                 + np.sum(a["P_h"]["above"], 1) + np.asarray(a["P_h"]["nonfinite"]))
        assert per_h.tolist() == [8 * len(a["bonds"])] * 3


def test_O_v_of_I_sample_matches_stiff_pile_and_is_reproducible():
    from granular.observables.stiff_limit import overconstraint_sweep
    scene = SCENES["O_v(I)"]
    pp = plan(scene).points[0]
    rec = run_mod.compute_sample(scene, pp, 1)
    again = run_mod.compute_sample(scene, pp, 1)
    assert rec == again and rec["seed"] == [5, 0, 1]
    assert run_mod.compute_sample(scene, pp, 0)["stiff"] != rec["stiff"]   # own seed
    ss = run_mod.sample_seed(scene, 0, 1)
    ref = overconstraint_sweep(8, [1.0, float("inf")], 6, 0.1, np.random.default_rng(
        np.random.SeedSequence(ss.entropy, spawn_key=(3,))))
    st = rec["stiff"]
    assert st["I"] == [1.0, float("inf")] and st["dR"] == 0.1
    assert st["O_v"] == [r.O_v for r in ref] and st["n_redundant"] == [r.n_redundant for r in ref]
    assert st["method"] == [r.method for r in ref]
    assert st["n_sites"] == 48 and st["n_candidates"] == 3 * 48
    assert 0 <= st["O_v"][1] <= st["O_v"][0] <= 1
    assert [r * 48 for r in st["O_v"]] == st["n_redundant"]
    # the pile of the other observables does not change the O_v(I) stream
    both = SCENES["O_v(I) and D_y"]
    rb = run_mod.compute_sample(both, plan(both).points[0], 1)
    ref10 = overconstraint_sweep(8, [10.0], 6, 0.1, np.random.default_rng(
        np.random.SeedSequence(ss.entropy, spawn_key=(3,))))
    assert rb["stiff"]["O_v"] == [ref10[0].O_v] and len(rb["log_Dy"]) == 12
