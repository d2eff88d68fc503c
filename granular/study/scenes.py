"""Scene files: a study of the triangular pile described once, as data (TOML).

A scene names the model, the effects, the observables and the sweep.  It is
read with :mod:`tomllib` and validated completely before anything runs:
unknown tables or keys, wrong types and impossible combinations raise
:class:`~granular.exceptions.SceneError` naming the key and its line.  A scene
is data only: no value is ever evaluated or imported.

Schema (every key optional unless marked)
-----------------------------------------
``title``, ``description`` : str (top level).

``[model]``
    ``name = "triangular_pile"`` (the only model so far); ``H`` int >= 1
    (or ``[sweep] H``, not both; one of them required); ``width`` even int
    >= 4 (default: the pile's ``H x H`` default); ``p_S`` in [0, 1] (0.5);
    ``weight`` > 0 (1.0); ``overconstraint`` in [0, 1] (0.0; or ``[sweep]
    overconstraint``, not both); ``stiffness`` > 0 (1.0).
``[effects]``
    ``gravity = true`` (``false`` is rejected: the S/R/L construction is
    defined by the gravity loads); ``overconstraints`` bool (default: true
    iff some ``overconstraint > 0``; must agree with it);
    ``perturbation``: ``"bond_stretch"`` (default; the bond-response
    observables) or ``"point_overload"`` (an extra vertical force
    ``overload`` > 0 (1.0, in units of one site weight) on the site
    ``overload_site = [depth, column]``, depth 0 = the top layer, default
    ``[0, W // 2]``; the observable ``overload_response``);
    ``polydispersity`` >= 0 (0.0): ``p``, diameters uniform in ``[1 - p,
    1 + p]`` (unit mean diameter; the package's one meaning of the word), i.e.
    radius deviations ``dR_i`` uniform in ``[-p/2, p/2]`` per pile site,
    giving the bond mismatches ``eps_b = dR_i + dR_j`` used by
    ``critical_scale``; for ``O_v_of_I`` and ``D_y_of_I`` it is the stiff pile's
    polydispersity: :mod:`granular.observables.stiff_limit` radii ``(1 + p u) / 2``,
    ``u`` uniform in ``[-1, 1]`` (floor sites too).  (Scene format 1 read this
    key as the radius spread, ``p / 2``; see :data:`SCENE_FORMAT`.)  Only these
    observables use mismatches, so ``polydispersity > 0`` needs one of them;
    ``unilateral_contacts`` bool (default: true iff ``O_v_of_I`` or
    ``D_y_of_I`` is asked; must agree with it): push-only contacts, which open
    under tension (:func:`rigidity.solve_unilateral`); only those two model
    them so far.
``[observables]``
    ``compute`` (required): non-empty list among :data:`OBSERVABLES`
    (names in :data:`PLANNED_OBSERVABLES`, none at present, are reserved and
    rejected with the reason);
    ``heights``: list of int (required by ``"P_h"``, each < every H);
    ``bonds``: ``"all"`` (every bottom bond, default) or an int n (n bottom
    bonds drawn from the sample's seed; the S/R/L responses only: ``D_y_of_I``
    stretches every active bottom contact of the stiff pile); ``log_bins = [min, max, width]``
    edges in ``ln |dy|`` for P_h (default ``[-50, 1000, 0.5]``);
    ``stress_bins = [min, max, n]`` (default ``[0, 10, 40]``).
``[numerics]``
    ``precision``: ``"float"`` (default), ``"unscaled"`` or ``"exact"``;
    ``streaming``: ``"auto"`` (default: stream when no observable needs the
    field; ``P_h`` is binned inside the streaming propagation), true or
    false; ``method``: ``"local"`` (default) or ``"full"`` elastic solves
    for ``overconstraint > 0``; ``identity_precision`` (``response_identity``
    only): ``"auto"`` (default), ``"integer"``, ``"exact"``, ``"float"`` or
    ``"unscaled"`` (:func:`granular.observables.response_identities`).
    ``"auto"`` is ``"integer"`` (the exact check in integers: as exact as
    ``"exact"`` and fast at H = 2000) whenever ``weight = 1``, else
    ``"exact"`` if ``precision = "exact"``, else ``"float"``.
``[sweep]``
    ``H``, ``overconstraint``: lists (the points are their product, H outer);
    ``samples`` int >= 1 (1); ``seed`` int >= 0 (0), the base seed;
    ``I``: list of numbers > 0 (``inf`` allowed: the rigid limit), the
    isostaticity parameters of ``O_v_of_I`` and ``D_y_of_I`` (required by
    them, and only for them); every I is solved on each sample's
    configuration (both observables see the same candidate pile and radii).

Impossible combinations rejected: ``response_identity`` with
``overconstraint > 0``; the bond-response observables (``D_y``, ``D``,
``growth_statistics``, ``P_h``, ``response_identity``) with ``perturbation =
"point_overload"`` and ``overload_response`` without it;
``O_v_of_I`` or ``D_y_of_I`` without ``polydispersity > 0`` or ``I``, with ``overconstraint
> 0`` (it builds its own candidate network: every site on its three lower
neighbours), with ``weight`` or ``stiffness`` other than 1 (``I`` is defined
with unit weights and stiffness), or with ``unilateral_contacts = false``;
``critical_scale`` unless ``polydispersity > 0`` and ``overconstraint > 0``
at every point (without mismatches or redundant bonds there is no self
stress and lambda* is trivially infinite); streaming or
exact precision with ``overconstraint > 0``; streaming with exact
precision; ``P_h`` heights at or above the smallest H; ``bonds`` above the
number of bottom bonds ``2 W``.

Examples
--------
>>> from granular.study.scenes import parse_scene
>>> s = parse_scene('''
... [model]
... width = 8
... [observables]
... compute = ["D_y"]
... [sweep]
... H = [4, 8]
... samples = 2
... ''')
>>> s.points, s.samples, s.streaming
(((4, 0.0), (8, 0.0)), 2, 'auto')
>>> parse_scene('[model]\\nH = 4\\nheigth = 3\\n[observables]\\ncompute = ["D"]')
Traceback (most recent call last):
...
granular.exceptions.SceneError: <scene>:3: model.heigth: unknown key (known: name, H, ...
"""

from __future__ import annotations

import hashlib
import itertools
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from granular.exceptions import SceneError

__all__ = ["Scene", "parse_scene", "load_scene", "OBSERVABLES", "PLANNED_OBSERVABLES",
           "BOND_RESPONSE_OBSERVABLES", "STIFF_OBSERVABLES", "SCHEMA", "IDENTITY_PRECISIONS"]

#: Version of the scene format, part of :attr:`Scene.digest`: a run directory
#: made from an older format is refused on ``--resume``.  Format 2:
#: ``[effects] polydispersity`` is the diameter spread ``p`` (diameters in
#: ``[1 - p, 1 + p]``); format 1 read it as the radius spread ``p / 2``.
SCENE_FORMAT = 2

#: Observable names a scene may ask for.
OBSERVABLES = ("decomposition_summary", "D_y", "D", "P_h", "stress_distribution",
               "response_identity", "growth_statistics", "overload_response",
               "critical_scale", "pantograph_density", "network_picture", "O_v_of_I",
               "D_y_of_I")
#: Observables of the stiff pile (:mod:`granular.observables.stiff_limit`): they build
#: their own candidate pile and need ``[sweep] I`` and ``polydispersity > 0``.
STIFF_OBSERVABLES = ("O_v_of_I", "D_y_of_I")
#: Observables defined by the response to one stretched bond.
BOND_RESPONSE_OBSERVABLES = ("D_y", "D", "growth_statistics", "P_h", "response_identity")
#: Reserved names, not wired yet: asking for one is an error giving the reason.
#: Extension point: to wire one, add it to OBSERVABLES, give it a step in
#: granular.study.planner (STEPS and _point_steps), compute it in
#: granular.study.run.compute_sample and summarise it in granular.study.results.summarise.
PLANNED_OBSERVABLES: dict = {}
#: Precisions of the response identity (``[numerics] identity_precision``).
IDENTITY_PRECISIONS = ("auto", "integer", "exact", "float", "unscaled")

_INT, _NUM, _BOOL, _STR = "integer", "number", "boolean", "string"
_INTS, _NUMS, _STRS = "list of integers", "list of numbers", "list of strings"

#: Tables, their keys and expected kinds.
SCHEMA = {
    "model": {"name": _STR, "H": _INT, "width": _INT, "p_S": _NUM, "weight": _NUM,
              "overconstraint": _NUM, "stiffness": _NUM},
    "effects": {"gravity": _BOOL, "overconstraints": _BOOL, "perturbation": _STR,
                "overload": _NUM, "overload_site": _INTS, "polydispersity": _NUM,
                "unilateral_contacts": _BOOL},
    "observables": {"compute": _STRS, "heights": _INTS, "bonds": "'all' or integer",
                    "log_bins": _NUMS, "stress_bins": _NUMS},
    "numerics": {"precision": _STR, "streaming": "'auto' or boolean", "method": _STR,
                 "identity_precision": _STR},
    "sweep": {"H": _INTS, "overconstraint": _NUMS, "samples": _INT, "seed": _INT,
              "I": _NUMS},
}
_TOP = {"title": _STR, "description": _STR}


def _is_int(v):
    return isinstance(v, int) and not isinstance(v, bool)


def _is_num(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


_CHECK = {
    _INT: _is_int, _NUM: _is_num, _BOOL: lambda v: isinstance(v, bool),
    _STR: lambda v: isinstance(v, str),
    _INTS: lambda v: isinstance(v, list) and all(_is_int(x) for x in v),
    _NUMS: lambda v: isinstance(v, list) and all(_is_num(x) for x in v),
    _STRS: lambda v: isinstance(v, list) and all(isinstance(x, str) for x in v),
    "'all' or integer": lambda v: v == "all" or _is_int(v),
    "'auto' or boolean": lambda v: v == "auto" or isinstance(v, bool),
}

_HEADER = re.compile(r"^\s*\[\s*([^\[\]]+?)\s*\]")


def _line_of(text, table, key=None):
    """1-based line of ``key`` inside ``[table]`` (or of the header when
    ``key`` is None; top-level keys with ``table`` None); None if not found."""
    current = None
    pat = None if key is None else re.compile(
        r"^\s*(?:" + re.escape(key) + r'|"' + re.escape(key) + r'")\s*=')
    for n, line in enumerate(text.splitlines(), 1):
        m = _HEADER.match(line)
        if m:
            current = m.group(1).strip().strip('"')
            if key is None and current == table:
                return n
            continue
        if pat is not None and current == table and pat.match(line):
            return n
    return None


@dataclass(frozen=True)
class Scene:
    """A validated scene (see the module docstring for the schema).

    ``points`` is the tuple of sweep points ``(H, overconstraint)``, H outer;
    ``digest`` the SHA-256 of the file text (a resumed run checks it);
    ``identity_precision`` is resolved (never ``"auto"``).
    """

    H: tuple
    overconstraint: tuple
    observables: tuple
    model: str = "triangular_pile"
    width: int | None = None
    p_S: float = 0.5
    weight: float = 1.0
    stiffness: float = 1.0
    gravity: bool = True
    overconstraints: bool = False
    perturbation: str = "bond_stretch"
    overload: float = 1.0
    overload_site: tuple | None = None
    polydispersity: float = 0.0
    unilateral_contacts: bool = False
    I: tuple = ()
    heights: tuple = ()
    bonds: object = "all"
    log_bins: tuple = (-50.0, 1000.0, 0.5)
    stress_bins: tuple = (0.0, 10.0, 40)
    precision: str = "float"
    streaming: object = "auto"
    method: str = "local"
    identity_precision: str = "float"
    samples: int = 1
    seed: int = 0
    title: str = ""
    source: str | None = None
    digest: str = ""
    text: str = field(default="", repr=False)

    @property
    def dR(self):
        """The polydispersity of :mod:`granular.observables.stiff_limit`
        (``O_v_of_I``): ``polydispersity`` itself."""
        return self.polydispersity

    @property
    def points(self):
        """Sweep points ``(H, overconstraint)``: the product, H outer."""
        return tuple(itertools.product(self.H, self.overconstraint))

    def width_of(self, H):
        """Number of columns of the pile of height ``H``."""
        return self.width if self.width is not None else max(4, H + (H % 2))

    def overload_site_of(self, H):
        """Site index of the point overload in the pile of height ``H``:
        ``overload_site = [depth, column]`` (depth 0 = top layer; default
        ``[0, W // 2]``), i.e. layer ``H - 1 - depth``."""
        W = self.width_of(H)
        depth, col = self.overload_site if self.overload_site is not None else (0, W // 2)
        return (H - 1 - depth) * W + col


def load_scene(path) -> Scene:
    """Read and validate the scene file ``path`` (see :func:`parse_scene`).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "s.toml"
    >>> _ = p.write_text('[model]\\nH = 6\\n[observables]\\ncompute = ["D_y"]\\n')
    >>> load_scene(p).H
    (6,)
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise SceneError(f"cannot read the scene: {exc}", source=str(p)) from exc
    return parse_scene(text, source=str(p))


def parse_scene(text, source=None) -> Scene:
    """Validate the TOML ``text`` of a scene and return the :class:`Scene`.

    Raises
    ------
    SceneError
        Invalid TOML, unknown table or key, wrong type or value, or an
        impossible combination; the message names the key and its line.
    """
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"invalid TOML: {exc}", source=source) from exc

    def fail(msg, table=None, key=None):
        line = _line_of(text, table, key) if (table or key) else None
        dotted = ".".join(x for x in (table, key) if x) or None
        raise SceneError(msg, key=dotted, line=line, source=source)

    for name, value in raw.items():
        if name in _TOP:
            if not _CHECK[_TOP[name]](value):
                fail(f"must be a {_TOP[name]}; got {value!r}", None, name)
            continue
        if name not in SCHEMA:
            fail(f"unknown table (known: {', '.join(SCHEMA)})", name)
        if not isinstance(value, dict):
            fail("must be a table [" + name + "]", None, name)
        for key, v in value.items():
            kind = SCHEMA[name].get(key)
            if kind is None:
                fail(f"unknown key (known: {', '.join(SCHEMA[name])})", name, key)
            if not _CHECK[kind](v):
                fail(f"must be a {kind}; got {v!r}", name, key)
    model = raw.get("model", {})
    eff = raw.get("effects", {})
    obs = raw.get("observables", {})
    num = raw.get("numerics", {})
    sweep = raw.get("sweep", {})

    if model.get("name", "triangular_pile") != "triangular_pile":
        fail(f'unknown model {model["name"]!r} (known: "triangular_pile")', "model", "name")
    for key in ("H", "overconstraint"):
        if key in model and key in sweep:
            fail(f"given both here and in [model] (line {_line_of(text, 'model', key)})",
                 "sweep", key)
    if "H" in sweep:
        Hs, H_where = tuple(sweep["H"]), ("sweep", "H")
    elif "H" in model:
        Hs, H_where = (model["H"],), ("model", "H")
    else:
        fail("H is required, in [model] or as a list in [sweep]", "model")
    if not Hs or any(h < 1 for h in Hs):
        fail(f"H must be a non-empty list of integers >= 1; got {list(Hs)}", *H_where)
    if "overconstraint" in sweep:
        Ov, O_where = tuple(float(x) for x in sweep["overconstraint"]), ("sweep", "overconstraint")
    else:
        Ov, O_where = (float(model.get("overconstraint", 0.0)),), ("model", "overconstraint")
    if not Ov or any(not 0 <= x <= 1 for x in Ov):
        fail(f"overconstraint must be in [0, 1]; got {list(Ov)}", *O_where)
    width = model.get("width")
    if width is not None and (width < 4 or width % 2):
        fail(f"width must be even and >= 4 (periodic sides); got {width}", "model", "width")
    p_S = float(model.get("p_S", 0.5))
    if not 0 <= p_S <= 1:
        fail(f"must be in [0, 1]; got {p_S}", "model", "p_S")
    for key in ("weight", "stiffness"):
        v = float(model.get(key, 1.0))
        if not (v > 0 and v < float("inf")):
            fail(f"must be finite and > 0; got {v}", "model", key)

    if not eff.get("gravity", True):
        fail("gravity = false is not supported: the S/R/L construction of the pile is "
             "defined by its gravity loads", "effects", "gravity")
    over = any(x > 0 for x in Ov)
    if "overconstraints" in eff and eff["overconstraints"] != over:
        fail(f"overconstraints = {str(eff['overconstraints']).lower()} contradicts "
             f"overconstraint = {list(Ov)}", "effects", "overconstraints")
    pert = eff.get("perturbation", "bond_stretch")
    if pert not in ("bond_stretch", "point_overload"):
        fail(f'perturbation {pert!r}: must be "bond_stretch" or "point_overload"',
             "effects", "perturbation")
    overload = float(eff.get("overload", 1.0))
    if not (0 < overload < float("inf")):
        fail(f"must be finite and > 0; got {overload}", "effects", "overload")
    site = eff.get("overload_site")
    min_w = min(width if width is not None else max(4, h + h % 2) for h in Hs)
    if site is not None:
        if len(site) != 2 or not (0 <= site[0] < min(Hs) and 0 <= site[1] < min_w):
            fail(f"must be [depth, column] with 0 <= depth < {min(Hs)} (the smallest H) and "
                 f"0 <= column < {min_w}; got {site}", "effects", "overload_site")
        site = tuple(site)
    for key in ("overload", "overload_site"):
        if key in eff and pert != "point_overload":
            fail('is only for perturbation = "point_overload"', "effects", key)
    poly = float(eff.get("polydispersity", 0.0))
    if not (0 <= poly < 0.5):
        fail(f"must be in [0, 0.5) (radius deviation, diameters as unit); got {poly}",
             "effects", "polydispersity")

    if "compute" not in obs:
        fail("compute = [...] (the observables wanted) is required", "observables")
    names = tuple(obs["compute"])
    if not names:
        fail("must name at least one observable", "observables", "compute")
    for n in names:
        if n in PLANNED_OBSERVABLES:
            fail(f"{n!r} is {PLANNED_OBSERVABLES[n]}", "observables", "compute")
        if n not in OBSERVABLES:
            fail(f"unknown observable {n!r} (known: {', '.join(OBSERVABLES)})",
                 "observables", "compute")
    if len(set(names)) != len(names):
        fail("lists an observable twice", "observables", "compute")
    if pert == "point_overload":
        bad = [n for n in names if n in BOND_RESPONSE_OBSERVABLES]
        if bad:
            fail(f"{', '.join(bad)} need perturbation = \"bond_stretch\" (the response to "
                 'one stretched bond); with "point_overload" ask for overload_response',
                 "effects", "perturbation")
    elif "overload_response" in names:
        fail('overload_response needs perturbation = "point_overload" in [effects]',
             "observables", "compute")
    if "critical_scale" in names:
        if poly <= 0:
            fail("critical_scale needs polydispersity > 0 in [effects] (mismatches cause the "
                 "self stresses whose scale lambda* is)", "observables", "compute")
        if any(x <= 0 for x in Ov):
            fail("critical_scale needs overconstraint > 0 at every point (an isostatic pile "
                 f"has no self stress); got {list(Ov)}", *O_where)
    stiff_asked = [n for n in names if n in STIFF_OBSERVABLES]
    stiff = bool(stiff_asked)
    sname = " and ".join(stiff_asked) if stiff else "O_v_of_I or D_y_of_I"
    if "critical_scale" not in names and poly > 0 and not stiff:
        fail("polydispersity is used only by critical_scale, O_v_of_I and D_y_of_I so far; "
             "add one to compute or remove polydispersity", "effects", "polydispersity")
    I_values = tuple(float(x) for x in sweep.get("I", ()))
    if "unilateral_contacts" in eff and eff["unilateral_contacts"] != stiff:
        fail("unilateral (push-only) contacts are modelled by O_v_of_I and D_y_of_I only so far"
             if eff["unilateral_contacts"] else
             f"{sname} needs unilateral (push-only) contacts: they are what opens as I grows",
             "effects", "unilateral_contacts")
    if stiff:
        if poly <= 0:
            fail(f"{sname} needs polydispersity > 0 in [effects] (the radius spread, "
                 "dR = 2 polydispersity, whose overlaps the contacts carry)",
                 "observables", "compute")
        if not I_values:
            fail(f"{sname} needs I = [...] in [sweep] (the isostaticity parameters)",
                 "observables", "compute")
        if any(x > 0 for x in Ov):
            fail(f"{sname} builds its own candidate network (every site on its three lower "
                 f"neighbours): overconstraint must be 0; got {list(Ov)}", *O_where)
        for key in ("weight", "stiffness"):
            if float(model.get(key, 1.0)) != 1.0:
                fail(f"{sname} defines I = lambda k dR / (w H) with unit weights w and "
                     f"stiffness: {key} must be 1", "model", key)
    elif I_values:
        fail("I is only for the O_v_of_I and D_y_of_I observables", "sweep", "I")
    if any(not x > 0 for x in I_values):
        fail(f"I must be > 0 (inf: the rigid limit); got {list(I_values)}", "sweep", "I")
    heights = tuple(obs.get("heights", ()))
    if "P_h" in names:
        if not heights:
            fail('"P_h" needs heights = [...]', "observables", "compute")
        if any(h < 0 or h >= min(Hs) for h in heights):
            fail(f"heights must be in [0, {min(Hs)}) (the smallest H); got {list(heights)}",
                 "observables", "heights")
    elif heights:
        fail('heights is only for the "P_h" observable', "observables", "heights")
    bonds = obs.get("bonds", "all")
    if bonds != "all":
        n_bottom = 2 * min(w if (w := width) is not None else max(4, h + h % 2) for h in Hs)
        if not 1 <= bonds <= n_bottom:
            fail(f"must be in [1, {n_bottom}] (the bottom bonds of the smallest pile) or "
                 f'"all"; got {bonds}', "observables", "bonds")
    log_bins = tuple(float(x) for x in obs.get("log_bins", (-50.0, 1000.0, 0.5)))
    if len(log_bins) != 3 or not (log_bins[0] < log_bins[1] and log_bins[2] > 0):
        fail("must be [min, max, width] with min < max, width > 0", "observables", "log_bins")
    sb = obs.get("stress_bins", (0.0, 10.0, 40))
    if len(sb) != 3 or not (sb[0] < sb[1] and _is_int(sb[2]) and sb[2] >= 1):
        fail("must be [min, max, n] with min < max and an integer n >= 1",
             "observables", "stress_bins")

    precision = num.get("precision", "float")
    if precision not in ("float", "unscaled", "exact"):
        fail(f'must be "float", "unscaled" or "exact"; got {precision!r}', "numerics",
             "precision")
    method = num.get("method", "local")
    if method not in ("local", "full"):
        fail(f'must be "local" or "full"; got {method!r}', "numerics", "method")
    streaming = num.get("streaming", "auto")
    id_prec = num.get("identity_precision", "auto")
    if id_prec not in IDENTITY_PRECISIONS:
        fail(f"must be one of {', '.join(map(repr, IDENTITY_PRECISIONS))}; got {id_prec!r}",
             "numerics", "identity_precision")
    if "identity_precision" in num and "response_identity" not in names:
        fail("identity_precision is only for the response_identity observable",
             "numerics", "identity_precision")
    unit_weight = float(model.get("weight", 1.0)) == 1.0
    if id_prec == "integer" and not unit_weight:
        fail('"integer" needs unit weights (weight = 1): the forces are integers then',
             "numerics", "identity_precision")
    if id_prec == "auto":
        id_prec = ("integer" if unit_weight else "exact" if precision == "exact"
                   else "float")
    if streaming is True and precision == "exact":
        fail('streaming = true needs precision "float" or "unscaled"', "numerics", "streaming")
    if over:
        if "response_identity" in names:
            fail("response_identity holds for isostatic piles only; overconstraint must be 0",
                 *O_where)
        if streaming is True:
            fail("overconstrained piles (overconstraint > 0) have no streaming response",
                 "numerics", "streaming")
        if precision != "float":
            fail('overconstrained piles (overconstraint > 0) need precision "float"',
                 "numerics", "precision")

    samples, seed = sweep.get("samples", 1), sweep.get("seed", 0)
    if samples < 1:
        fail(f"must be >= 1; got {samples}", "sweep", "samples")
    if seed < 0:
        fail(f"must be >= 0; got {seed}", "sweep", "seed")
    return Scene(
        H=Hs, overconstraint=Ov, observables=names, width=width, p_S=p_S,
        weight=float(model.get("weight", 1.0)), stiffness=float(model.get("stiffness", 1.0)),
        overconstraints=over, perturbation=pert, overload=overload, overload_site=site,
        polydispersity=poly, unilateral_contacts=stiff, I=I_values, heights=heights,
        bonds=bonds, identity_precision=id_prec,
        log_bins=log_bins, stress_bins=(float(sb[0]), float(sb[1]), int(sb[2])),
        precision=precision, streaming=streaming, method=method, samples=samples, seed=seed,
        title=raw.get("title", ""), source=source,
        digest=hashlib.sha256(f"scene format {SCENE_FORMAT}\n{text}".encode()).hexdigest(),
        text=text)
