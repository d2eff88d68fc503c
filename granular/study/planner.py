"""The planner: the computation steps a scene's observables need, and no other.

:func:`plan` turns a :class:`~granular.study.scenes.Scene` into a :class:`Plan`,
one :class:`PointPlan` per sweep point (the steps can differ between points,
e.g. an isostatic and an overconstrained point of one sweep).  The runner
(:mod:`granular.study.run`) executes exactly these steps.

Steps (:data:`STEPS`, in execution order)
-----------------------------------------
``build_pile``
    :class:`~granular.TriangularPile` (configuration and the top-down
    forces, which are exact for isostatic piles): for every observable but
    ``O_v_of_I`` and ``D_y_of_I``, which build their own pile.
``network``
    :meth:`~granular.TriangularPile.network`: only for a decomposition or an
    elastic solve (``overconstraint > 0``).
``decompose``
    The pebble game (:func:`rigidity.decompose`): only if
    ``decomposition_summary`` is asked, or the local elastic solver needs it
    (overconstrained point, responses, ``method = "local"``; then the solver's
    decomposition is the one reported).
``local_solver``
    :class:`~granular.model.elastic_response.LocalSolver`: overconstrained point with
    responses and ``method = "local"``.
``elastic_forces``
    :func:`rigidity.solve_elastic` of the loads: only for
    ``stress_distribution`` or ``overload_response`` (contacts opened by the
    overload) on an overconstrained point.
``stiffness_scaling``
    :func:`rigidity.stiffness_scaling` of the gravity loads and the
    polydispersity mismatches (shares the decomposition): ``critical_scale``.
``overload_forces``
    The extra bond forces of a point overload: exact top-down propagation
    (:func:`granular.model._rational.exact_forces` of the configuration with the
    overload as the only weight; forces are linear in the weights at fixed
    configuration) on an isostatic point; on an overconstrained one, the
    forces of the elastic solve below (one solve).
``overload_displacements``
    :func:`rigidity.solve_elastic` of the overload alone (stiffness
    ``stiffness``): displacements (and, on an isostatic point, a float check
    of the exact forces).
``stiff_pile``
    :func:`granular.observables.stiff_limit.overconstraint_sweep` (``O_v_of_I``): the
    candidate network of the ``overconstraint = 1`` pile with radius spread
    ``dR = polydispersity``, push-only contacts solved at every ``I`` of
    ``[sweep] I`` (:func:`rigidity.solve_unilateral`; ``inf``:
    :func:`rigidity.rigid_limit`) and the pebble game of each active network
    (inside that function: no other step touches that pile).
``stiff_response``
    :func:`granular.observables.stiff_response.stiff_pile_responses`
    (``D_y_of_I``): the same candidate pile and radii as ``stiff_pile`` (the
    same seed stream), its active network at every ``I`` (a cold contact
    solve per ``I``, not shared with ``stiff_pile``) and the elastic
    response of that network to a unit stretch of each active bottom
    contact: ``ln D_y`` and its growth verdict per contact.
``response_streaming``
    The O(N) propagation keeping two layers and no field: isostatic point,
    float precision, responses asked and ``streaming`` not false; ``P_h`` is
    then binned inside the propagation.
``response_field``
    Responses keeping the field: ``streaming = false``, exact precision, or
    an overconstrained point (elastic response).
``P_h_histogram``, ``stress_histogram``, ``response_identity``,
``response_summary`` (``D_y``, ``D``, ``growth_statistics``),
``pantograph_motifs`` (:func:`granular.observables.pantograph.amplifying_motifs`),
``decomposition_summary``
    One per observable asked.

After the sweep (:attr:`Plan.after`, :data:`AFTER_STEPS`)
---------------------------------------------------------
``network_picture``
    Only if ``network_picture`` is asked: the pile of sample 0 at the point
    with the smallest H (largest O_v among those) is rebuilt from its seed,
    decomposed, and its response (perturbed bond of largest D_y, or the
    overload) computed once, for the picture.
``figures``
    PNGs of the observables that have one (``D_y`` over several H, ``P_h``,
    ``stress_distribution``, ``network_picture``, ``O_v_of_I``, ``D_y_of_I``);
    skipped, with a message, without matplotlib or with ``figures=False``.

Examples
--------
>>> from granular.study.scenes import parse_scene
>>> from granular.study.planner import plan
>>> p = plan(parse_scene('[model]\\nH = 8\\n[observables]\\ncompute = ["D_y"]'))
>>> p.points[0].steps
('build_pile', 'response_streaming', 'response_summary')
>>> p.runs("decompose"), p.runs("response_field")
(False, False)
"""

from __future__ import annotations

from dataclasses import dataclass

from granular._validation import pile_memory
from rigidity.memory import check_memory, format_bytes

from .scenes import STIFF_OBSERVABLES, Scene

__all__ = ["Plan", "PointPlan", "plan", "STEPS", "AFTER_STEPS", "RESPONSE_OBSERVABLES",
           "figures_of"]

STEPS = ("build_pile", "network", "decompose", "local_solver", "elastic_forces",
         "stiffness_scaling", "overload_forces", "overload_displacements", "stiff_pile",
         "stiff_response", "response_streaming", "response_field", "P_h_histogram",
         "stress_histogram", "response_identity", "response_summary", "pantograph_motifs",
         "decomposition_summary")
AFTER_STEPS = ("network_picture", "figures")
#: Observables computed from the responses of the perturbed bottom bonds.
RESPONSE_OBSERVABLES = ("D_y", "D", "growth_statistics", "P_h")


@dataclass(frozen=True)
class PointPlan:
    """The steps of one sweep point.

    Attributes
    ----------
    index : int
        Position of the point in :attr:`Scene.points` (part of every seed).
    H, width : int
    overconstraint : float
    steps : tuple of str
        Steps in execution order (a subset of :data:`STEPS`).
    reasons : tuple of str
        Why each step runs (same length as ``steps``).
    memory : int
        Estimated peak bytes of one sample of the point
        (:func:`granular._validation.pile_memory`); :func:`granular.run_scene`
        refuses a scene any of whose points exceeds the memory limit.
    """

    index: int
    H: int
    width: int
    overconstraint: float
    steps: tuple
    reasons: tuple
    memory: int = 0

    def runs(self, step) -> bool:
        """Whether ``step`` is part of this point's plan."""
        return step in self.steps


@dataclass(frozen=True)
class Plan:
    """The plan of a scene: one :class:`PointPlan` per sweep point, and the
    steps run once after the sweep (``after``: pairs ``(step, reason)``)."""

    scene: Scene
    points: tuple
    after: tuple = ()

    @property
    def after_steps(self) -> tuple:
        """Names of the steps run after the sweep."""
        return tuple(s for s, _ in self.after)

    @property
    def n_samples(self) -> int:
        """Total number of samples (points times samples per point)."""
        return len(self.points) * self.scene.samples

    def runs(self, step) -> bool:
        """Whether ``step`` runs at any point (or after the sweep)."""
        return any(p.runs(step) for p in self.points) or step in self.after_steps

    def describe(self) -> str:
        """Human-readable plan (what ``granular plan SCENE`` prints)."""
        s = self.scene
        lines = [f"scene {s.source or '<scene>'}" + (f": {s.title}" if s.title else ""),
                 f"observables: {', '.join(s.observables)}",
                 f"{len(self.points)} point(s) x {s.samples} sample(s) = {self.n_samples} "
                 f"samples, base seed {s.seed}"]
        groups = {}
        for p in self.points:
            groups.setdefault((p.steps, p.reasons), []).append(p)
        for (steps, reasons), pts in groups.items():
            where = ", ".join(f"H={p.H} W={p.width} O_v={p.overconstraint:g} "
                              f"(~{format_bytes(p.memory)})" for p in pts)
            lines.append(f"points [{where}]:")
            for i, (st, why) in enumerate(zip(steps, reasons), 1):
                lines.append(f"  {i}. {st:<22} {why}")
            skipped = [x for x in STEPS if x not in steps]
            lines.append(f"  skipped: {', '.join(skipped) if skipped else 'none'}")
        lines.append("after the sweep:" + ("" if self.after else " nothing"))
        for st, why in self.after:
            lines.append(f"  - {st:<22} {why}")
        return "\n".join(lines)


def figures_of(scene) -> tuple:
    """Names of the figures ``granular run`` draws for ``scene``."""
    obs = set(scene.observables)
    out = []
    if "D_y" in obs and len(set(scene.H)) > 1:
        out.append("D_y_vs_H")
    if "P_h" in obs:
        out.append("P_h")
    if "stress_distribution" in obs:
        out.append("stress")
    if "network_picture" in obs:
        out.append("network")
    if "O_v_of_I" in obs:
        out.append("O_v_vs_I")
    if "D_y_of_I" in obs:
        out.append("D_y_vs_I")
    if "critical_scale" in obs:
        out.append("critical_scale")
    return tuple(out)


def _point_steps(scene, H, ov):
    obs = set(scene.observables)
    over = ov > 0
    resp = bool(obs & set(RESPONSE_OBSERVABLES))
    field = scene.streaming is False or scene.precision == "exact" or over
    local = over and resp and scene.method == "local"
    crit = "critical_scale" in obs
    load = "overload_response" in obs
    out = []
    if obs - set(STIFF_OBSERVABLES):
        out.append(("build_pile", "TriangularPile: S/R/L configuration and top-down forces"))
    need = [n for n, c in (("decompose", "decomposition_summary" in obs or crit),
                           ("elastic solves", over and (resp or "stress_distribution" in obs)),
                           ("stiffness_scaling", crit), ("the overload solve", load)) if c]
    if need:
        out.append(("network", "rigidity.Network for " + " and ".join(need)))
    users = [n for n, c in (("decomposition_summary", "decomposition_summary" in obs),
                            ("the local solver", local), ("stiffness_scaling", crit)) if c]
    if users:
        why = "pebble game for " + (users[0] if len(users) == 1 else
                                    "(shared) " + ", ".join(users))
        out.append(("decompose", why))
    if local:
        out.append(("local_solver", "elastic solves on each bond's overconstrained region"))
    if over and ("stress_distribution" in obs or load):
        users = " and ".join(n for n, c in (("stress_distribution", "stress_distribution" in obs),
                                            ("the opened contacts", load)) if c)
        out.append(("elastic_forces", f"solve_elastic of the gravity loads (O_v > 0) for {users}"))
    if crit:
        out.append(("stiffness_scaling", f"f_load + lambda f_self with mismatches from "
                    f"polydispersity {scene.polydispersity:g}: lambda*, I"))
    if load:
        out.append(("overload_forces",
                    "from the elastic solve of the overload (O_v > 0)" if over else
                    "exact top-down propagation of the overload (isostatic)"))
        out.append(("overload_displacements", "solve_elastic of the overload: displacements"
                    + ("" if over else ", float check of the exact forces")))
    if "O_v_of_I" in obs:
        Is = ", ".join(f"{x:g}" for x in scene.I)
        out.append(("stiff_pile", f"overconstraint_sweep: push-only contacts of the full "
                    f"candidate pile, dR = {scene.dR:g}, I = [{Is}]; its own pebble games"))
    if "D_y_of_I" in obs:
        Is = ", ".join(f"{x:g}" for x in scene.I)
        out.append(("stiff_response", f"stiff_pile_responses: active network at I = [{Is}] "
                    "(own contact solves), unit stretch of every active bottom contact"))
    if resp:
        if field:
            why = ("overconstrained: elastic response" if over else
                   "exact precision" if scene.precision == "exact" else "streaming = false")
            kind = (f"elastic ({scene.method})" if over else scene.precision)
            out.append(("response_field", f"{kind} response per bond, field kept: {why}"))
        else:
            out.append(("response_streaming",
                        f"{scene.precision} propagation per bond, memory O(W), no field"
                        + (" (P_h binned inside)" if "P_h" in obs else "")))
    if "P_h" in obs:
        out.append(("P_h_histogram", f"log-binned dy at heights {list(scene.heights)}"
                    + (" (streamed)" if not field else " (from the field)")))
    if "stress_distribution" in obs:
        out.append(("stress_histogram", "forces over their layer mean, per depth"))
    if "response_identity" in obs:
        out.append(("response_identity",
                    f"f_b = sum_i W_i dy_i per bond ({scene.identity_precision})"))
    rs = [n for n in ("D_y", "D", "growth_statistics") if n in obs]
    if rs:
        out.append(("response_summary", ", ".join(rs) + " from the responses"))
    if "pantograph_density" in obs:
        out.append(("pantograph_motifs", "amplifying_motifs: Fig. 3 motifs per layer"))
    if "decomposition_summary" in obs:
        out.append(("decomposition_summary", "counts of the decomposition"))
    return tuple(s for s, _ in out), tuple(r for _, r in out)


def _after_steps(scene):
    out = []
    if "network_picture" in scene.observables:
        H = min(scene.H)
        what = ("the overload" if scene.perturbation == "point_overload"
                else "its perturbed bond of largest D_y")
        ov = max(o for h, o in scene.points if h == H)
        out.append(("network_picture", f"sample 0 of the H={H} O_v={ov:g} point rebuilt from "
                    "its seed: "
                    f"pebble game and the response to {what}, once"))
    figs = figures_of(scene)
    if figs:
        out.append(("figures", "PNG + JSON: " + ", ".join(figs)
                    + " (matplotlib; skipped without it)"))
    return tuple(out)


#: steps that build a Network (pebble game, elastic or contact solves)
NETWORK_STEPS = ("network", "decompose", "local_solver", "elastic_forces", "stiffness_scaling",
                 "overload_displacements", "stiff_pile", "stiff_response")


def check_plan_memory(p, limit=None) -> None:
    """Refuse a plan any of whose points needs more than the memory limit
    (:class:`rigidity.exceptions.MemoryLimitError` naming the point)."""
    for pt in p.points:
        check_memory(pt.memory, f"point {pt.index} (H = {pt.H}, W = {pt.width}, "
                     f"O_v = {pt.overconstraint:g}) of {p.scene.source or 'the scene'}", limit)


def plan(scene) -> Plan:
    """The :class:`Plan` of ``scene``: per point, only the steps its
    observables need (see the module docstring for the rules).

    Examples
    --------
    >>> from granular.study.scenes import parse_scene
    >>> s = parse_scene('[observables]\\ncompute = ["stress_distribution"]\\n'
    ...                 '[sweep]\\nH = [8]\\noverconstraint = [0.0, 0.1]')
    >>> [p.runs("elastic_forces") for p in plan(s).points]
    [False, True]
    """
    if not isinstance(scene, Scene):
        from rigidity.exceptions import InvalidNetworkTypeError
        raise InvalidNetworkTypeError(f"expected a Scene; got {type(scene).__name__}")
    pts = []
    for i, (H, ov) in enumerate(scene.points):
        steps, reasons = _point_steps(scene, H, ov)
        W = scene.width_of(H)
        stiff = "stiff_pile" in steps or "stiff_response" in steps
        mem = pile_memory(H, W, ov, "polydisperse" if stiff else "lattice",
                          response=True,
                          network=any(s in steps for s in NETWORK_STEPS))
        pts.append(PointPlan(i, H, W, ov, steps, reasons, mem))
    return Plan(scene, tuple(pts), _after_steps(scene))
