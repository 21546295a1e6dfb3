"""The rows of reproduce's grids, and the named variants among them: a method plus settings,
reported as a row (and run folder) of its own by reproduce, report and sweep."""

from __future__ import annotations

import dataclasses

from novelty_pursuit.config import EXPLORE_METHODS, env_reads
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.paper import FAMILIES, OURS, OURS_MARK, PAPER, config_family, ours_settings


# A named variant is a method plus settings, reported as a row (and run folder) of its own. Those
# of ours (``OURS_VARIANTS``) first take ours' settings of the run's family (``paper.ours_settings``:
# novelty-pursuit-plus's), then their own; the others vary the paper's row. Settings are fields
# of the config's ``pursuit`` part (ACER envs hold novelty-pursuit's settings there), of the
# config itself, or ``part.field`` of another part, whichever holds them; a key ending in
# OPTIONAL is set only on the configs that have it; a settings dict keyed by family
# (``paper.FAMILIES``) gives each family its own.
OPTIONAL = "?"
_PLUS_ORACLES = {f"{OURS}-{oracle}": (f"novelty-pursuit-{oracle}", {})
                 for oracle in ("planning-oracle", "counts-oracle", "oracles")}
_SPHERE_VARIANTS = {
    # pi_e leads each of pi_g's episodes for 0-25 steps before pi_g pursues its goal, and pi_g's
    # targets move after every gradient step as explore's do (ours: docs/methods.md)
    "novelty-pursuit-pi-e-leads": ("novelty-pursuit", {"task.pi_e_leads": 25, "learner.target_update": "step",
                                                       "task.pi_g_reward": "her"}),
    # ours with A.5's DDPG for pi_e (its action penalty still ours, 0.02)
    **{f"{method}-paper-ddpg": (method, {"task.pi_e_learner": "paper"}) for method in ("vanilla", "bonus",
                                                                                  "novelty-pursuit")},
}
NAMED_VARIANTS = {
    # ours: every deviation of docs/methods.md, on every family
    OURS: ("novelty-pursuit", {}),
    **_PLUS_ORACLES,
    # A.5's other sentence on pi_g: Eq. 3 (the paper's l2) and the env's rewards, where the paper's
    # row takes HER's, with which A.5 reports the mazes' and FetchReach's returns
    "novelty-pursuit-eq3": ("novelty-pursuit", {"mazes": {"goal_reward": "shaping"},
                                                "spheres": {"task.pi_g_reward": "shaping"}}),
    # the bonus baseline with RND on ours' achieved goal (ours; 0.5.0's bonus)
    "bonus-achieved-goal": ("bonus", {"bonus_inputs": "achieved-goal"}),
    # ours with MEGA's goal selection (Pitis et al., 2020; a peer, not the paper's), on a goal env
    # with MEGA's own sparse goal reward (HER's) and so its value cut-off
    "novelty-pursuit-min-density": ("novelty-pursuit", {"goal_selection": "min-density",
                                                        "pi_g_shaping" + OPTIONAL: "none"}),
    # ours on a goal env with pi_g on HER's reward alone (0.9.0's row of that name)
    "novelty-pursuit-her": ("novelty-pursuit", {"pi_g_shaping": "none"}),
    **_SPHERE_VARIANTS,
}
OURS_VARIANTS = tuple(label for label in NAMED_VARIANTS if label != "novelty-pursuit-eq3")
SPHERE_VARIANTS = tuple(_SPHERE_VARIANTS)
_NOTES = {
    OURS: "our best settings, on every family (docs/methods.md)",
    "novelty-pursuit-eq3": "the paper's row with pi_g on Eq. 3 (l2) and the env's rewards, A.5's other sentence",
    "bonus-achieved-goal": "ours, with the bonus's RND on ours' achieved goal (the agent's cell)",
    "novelty-pursuit-min-density": "ours, with MEGA's goal selection (Pitis et al., 2020), a peer's",
    "novelty-pursuit-her": "ours on a goal env, pi_g on HER's reward alone",
    "novelty-pursuit-pi-e-leads": "ours on the sphere task, pi_e leading pi_g's episodes for 0-25 steps",
    **{label: f"ours, with the {label[len(OURS) + 1:].replace('-', ' ')}" for label in _PLUS_ORACLES},
    **{f"{m}-paper-ddpg": f"ours on the sphere task, {m} with A.5's DDPG for pi_e (its action penalty 0.02)"
       for m in ("vanilla", "bonus", "novelty-pursuit")},
}


def variant_note(label: str) -> str:
    return _NOTES.get(label, "")


def _row(label) -> str:
    """A label's row: a figure's label may follow it with ", MODE" (its evaluation mode) and a
    printed one with " (ours)"."""
    return str(label).partition(", ")[0].removesuffix(OURS_MARK)


def is_ours(label) -> bool:
    return isinstance(label, str) and _row(label) in OURS_VARIANTS


def display(label) -> str:
    """A row's label as tables, CSVs, legends and the report print it: ours marked "(ours)"."""
    label = str(label)
    head, sep, tail = label.partition(", ")
    if is_ours(head) and not head.endswith(OURS_MARK):
        return f"{head}{OURS_MARK}{sep}{tail}"
    return label


def deviations(label, family: str, why: bool = True) -> list[str]:
    """One line per setting in which a row differs from the paper's (``paper.PAPER``), with the
    reason where ``why``; none for the paper's rows and the peers."""
    label = _row(label)
    lines = []
    if is_ours(label):
        own = {key.removesuffix(OPTIONAL) for key in _family_settings(NAMED_VARIANTS[label][1], family)}
        method = NAMED_VARIANTS[label][0]
        lines += [f"{s.key} {s.ours} (paper {s.paper})" + (f": {s.why}" if why else "")
                  for s in PAPER[family] if s.deviates and s.key not in own and _reads(method, s.key, family)]
    if label in NAMED_VARIANTS and applies(label, family):
        for key, value in _family_settings(NAMED_VARIANTS[label][1], family).items():
            lines.append(f"{key.removesuffix(OPTIONAL)} {value}" + (f": {variant_note(label)}" if why else ""))
    return lines


def _reads(method: str, key: str, family: str) -> bool:
    """Whether a method's runs read a setting: those without pi_g (random, vanilla, bonus) read
    none of pi_g's or novelty-pursuit's RND (only the bonus's), nor explore's pi_g's DDPG."""
    if method not in ("random", "vanilla", "bonus"):
        return True
    if key.startswith("pursuit."):
        return key.startswith("pursuit.bonus_")
    return not (key.rpartition(".")[2].startswith("pi_g_") or (family == "goal-envs" and key.startswith("learner.")))


def row_note(label, family: str) -> str:
    """A row's footnote as tables and CSVs print it: what it runs other than the paper's
    settings (docs/methods.md says why); "" for the paper's rows."""
    lines = deviations(label, family, why=False)
    if not lines:
        return ""
    what = variant_note(_row(label))
    return (f"{what}: " if what else "") + "; ".join(lines)


# the line above a table's footnotes: the rows without one run the paper's settings
PAPER_ROWS_LINE = "the rows named after the paper's methods run its settings (docs/methods.md)"


def footnote_lines(labelled_notes) -> list[str]:
    """A printed table's footnotes from its rows' (label as printed, note) pairs: the line saying
    the other rows run the paper's settings, then one line per row with a note; none when no row
    has one. Every table (reproduce's, Table 2's, the final returns', the report's) prints them so."""
    notes = [f"{label}: {note}" for label, note in dict.fromkeys(labelled_notes) if note]
    return [PAPER_ROWS_LINE, *notes] if notes else []


# the rows of reproduce's grids: the paper's methods, then ours and the named variants beside the
# method they vary; Table 1's also MEGA's goal selection, the peer that selects goals another way
TABLE1_ROWS = (*EXPLORE_METHODS, OURS, "bonus-achieved-goal", "novelty-pursuit-min-density")
FIG4_ROWS = ("vanilla", "bonus", "novelty-pursuit", OURS)
# the four-sphere task's: also pi_g on Eq. 3's shaping and our variant that leads pi_g with pi_e;
# the paper-DDPG rows of ours run where named
SPHERE_FIG4_ROWS = (*FIG4_ROWS, "novelty-pursuit-eq3", "novelty-pursuit-pi-e-leads")
TABLE1_CHOICES = (*TABLE1_ROWS, "novelty-pursuit-eq3", *_PLUS_ORACLES, "novelty-pursuit-her")
FIG4_CHOICES = (*FIG4_ROWS, "bonus-achieved-goal", "novelty-pursuit-eq3", "novelty-pursuit-min-density",
                *SPHERE_VARIANTS)


# a row trained by another library (benchmarks/peers.py); a figure's label may follow it with a mode
PEER_MARK = " (peer)"


def peer_label(method: str) -> str:
    return f"{method}{PEER_MARK}"


def is_peer(label) -> bool:
    return PEER_MARK in str(label)


def variant_method(label: str) -> str:
    """The method a row's label runs: a named variant's method, else the label itself."""
    return NAMED_VARIANTS[label][0] if isinstance(label, str) and label in NAMED_VARIANTS else label


def _family_settings(settings: dict, family: str) -> dict:
    """A variant's own settings on ``family``: a dict keyed by family gives each its own."""
    if settings and all(key in FAMILIES for key in settings):
        return settings.get(family, {})
    return settings


def applies(label: str, family: str) -> bool:
    """Whether a named variant is a row on ``family``: one whose settings are given per family
    is a row only where it names the family (the paper's row is itself elsewhere)."""
    settings = NAMED_VARIANTS[label][1]
    return not (settings and all(key in FAMILIES for key in settings)) or family in settings


def variant_settings(label: str, family: str) -> dict:
    """Everything a named variant sets on ``family``: ours' settings first where it is ours."""
    own = _family_settings(NAMED_VARIANTS[label][1], family)
    bare = {key.removesuffix(OPTIONAL) for key in own}
    ours = ours_settings(family) if label in OURS_VARIANTS else {}
    return {**{k: v for k, v in ours.items() if k not in bare}, **own}


def with_variant(config, label: str, keep=()):
    """``config`` running ``label``: a method, or a named variant's method and settings, but
    for the settings named in ``keep`` (``part.field`` or a field of the config: the user's own)."""
    if not isinstance(label, str) or label not in NAMED_VARIANTS:
        return dataclasses.replace(config, method=label)
    method, family = NAMED_VARIANTS[label][0], config_family(config)
    if not applies(label, family):
        raise NoveltyPursuitError(f"{label} is no row for {config.env}: the paper's {method} there is the same run")
    config = dataclasses.replace(config, method=method)
    keep = set(keep)
    for key, value in variant_settings(label, family).items():
        bare = key.removesuffix(OPTIONAL)
        if bare in keep:
            continue
        config = _with_setting(config, key, value, label)
    return config


def _placed(key: str, in_pursuit) -> tuple[str, str]:
    """Where a variant's setting lives: (part, field); part "" is the config itself. A plain
    name is the ``pursuit`` part's where that part has it (``in_pursuit(name)``)."""
    part, _, name = key.rpartition(".")
    return ("pursuit" if not part and in_pursuit(name) else part), name


def _with_setting(config, key: str, value, label: str):
    optional, key = key.endswith(OPTIONAL), key.removesuffix(OPTIONAL)
    pursuit = getattr(config, "pursuit", None)
    part, name = _placed(key, lambda n: pursuit is not None and hasattr(pursuit, n))
    holder = getattr(config, part, None) if part else config
    if holder is None or not hasattr(holder, name) or (not part and not env_reads(config, name)):
        if optional:
            return config
        raise NoveltyPursuitError(f"{label} is no row for {getattr(config, 'env', 'this env')}: its runs have no "
                                  f"setting {key}")
    if not part:
        return dataclasses.replace(config, **{name: value})
    return dataclasses.replace(config, **{part: dataclasses.replace(holder, **{name: value})})


def _saved_setting(config: dict, key: str):
    """A setting of a saved config, found as ``with_variant`` sets it (None if it has none)."""
    key = key.removesuffix(OPTIONAL)
    pursuit = config.get("pursuit")
    part, name = _placed(key, lambda n: isinstance(pursuit, dict) and n in pursuit)
    holder = config.get(part) if part else config
    if not part and not env_reads(config, name):  # a setting of the other kind of env: none of its runs'
        return None
    return holder.get(name) if isinstance(holder, dict) else None


def _holds(config: dict, key: str, value) -> bool:
    saved = _saved_setting(config, key)
    return saved == value or (saved is None and key.endswith(OPTIONAL))


def variant_label(config: dict) -> str:
    """A saved config's row label: the named variant it runs (the one that sets the most, where
    several hold), else its method."""
    try:
        family = config_family(config)
    except NoveltyPursuitError:  # an env this version does not know: its method
        return str(config.get("method"))
    found = []
    for label, (method, _) in NAMED_VARIANTS.items():
        settings = variant_settings(label, family)
        if applies(label, family) and config.get("method") == method and all(_holds(config, k, v) for k, v in settings.items()):
            found.append((len(settings), label))
    return max(found)[1] if found else str(config.get("method"))
