"""A residual learner on top of a condition rule: the rule says *where*, the learner *when*.

``../shared/reference/RL.md`` ("why deep RL loses to simple rules") names the cure this module
builds: macro-actions, where the learner decides when (and how deep) and a rule decides where.
The v1 action (``MultiDiscrete([3] + [5] * n)``) makes a learner discover, head by head, what
the tuned rule already knows (which segments to lift, re-shim or grout); the hindsight study
(:mod:`agents.hindsight`) found that the *timing* of the possessions is what is worth most. So
the learner here makes one residual choice per decision, from one of two heads of a
``MultiDiscrete([3, 3])`` action, picked by what the rule proposes (the other head is masked to
its first choice, so it adds nothing to the log-probability):

* where the rule proposes a possession: ``FOLLOW`` (0, the possession with its recipe),
  ``SKIP`` (1, nothing: a veto; the trigger usually fires again at the next decision, so a
  skip is also a delay), ``DEEP`` (2, the possession with a deeper recipe);
* where it does not: ``FOLLOW`` (0, what the rule does: nothing, or its inspection),
  ``POSSESS`` (1, a possession now with the rule's recipe, :func:`possession_action`),
  ``DEEP`` (2, one with the deeper recipe).

The deeper recipe lifts and re-shims every segment whose measured deviation exceeds
``deep_work_deviation_mm`` instead of the rule's threshold. The policy observes the flat v1
observation plus one flag: whether the rule proposes a possession now. The rule's one state
(the years of the last possession, for its cooldown) follows the *effective* actions, so a
vetoed proposal does not start a cooldown and a forced possession does.

The initial logits of each head are the logarithms of ``proposal_probabilities`` and
``idle_probabilities``, with ``FOLLOW`` the most likely in both: the untrained policy, played
deterministically, *is* the rule, and PPO's exploration samples departures from it, often
where a departure is cheap to try and plausible (a skip at a proposal: 20 % by default) and
rarely where it costs a possession (1 % an idle decision). Residual policy learning (Silver et
al. 2018, Johannink et al. 2019) with the masks of sb3-contrib's MaskablePPO.

* :class:`ResidualSpec` — the rule, its parameters and the two residual settings; written as
  ``residual.json`` beside a trained model (:data:`RESIDUAL_FILE`), which
  :func:`agents.policy.load_policy` reads to wrap the model in :class:`ResidualPolicy`.
* :class:`ResidualVecEnvV1` — an SB3 ``VecEnvWrapper`` of a v1 ``VecEnv`` (flat observations):
  the two-head actions and their masks (``env_method("action_masks")``), observations with the
  flag appended; the inner env's action masks are applied to the composed v1 action.
* :class:`ResidualPolicy` — a trained model as a v1 policy (SB3's ``predict``, raw v1
  observations in, v1 actions out) for :mod:`agents.evaluate_v1`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnvWrapper

from agents.obs_v1 import ObsV1, apply_masks_v1, view_observation
from agents.rules_v1 import (
    CAMPAIGN_NONE,
    CAMPAIGN_POSSESSION,
    RULES_V1,
    ConditionRuleV1,
    make_rule_v1,
    possession_action,
)

__all__ = [
    "DEEP",
    "FOLLOW",
    "ACTION_NVEC",
    "N_CHOICES",
    "POSSESS",
    "RESIDUAL_FILE",
    "SKIP",
    "ResidualPolicy",
    "ResidualSpec",
    "ResidualVecEnvV1",
    "compose",
    "follow_bias",
    "head_masks",
    "propose",
]

FOLLOW, DEEP = 0, 2  # both heads
SKIP = 1  # the head used where the rule proposes a possession
POSSESS = 1  # the head used where it does not
N_CHOICES = 3
ACTION_NVEC = (N_CHOICES, N_CHOICES)
RESIDUAL_FILE = "residual.json"
"""The spec's file beside a trained residual model (``model.zip``, ``best_model.zip``)."""

_CONDITION_RULES = tuple(k for k, v in RULES_V1.items() if issubclass(v, ConditionRuleV1))


@dataclass(frozen=True)
class ResidualSpec:
    """The rule under a residual learner, and the residual settings.

    Args:
        rule: a condition-family rule of :data:`agents.rules_v1.RULES_V1` (its state is the
            years of the last possession, which the residual env keeps).
        params: the rule's parameters (``horizon_years`` comes from ``horizon_years``).
        horizon_years: the env's horizon [year].
        deep_work_deviation_mm: the ``DEEP`` choices' lift + re-shim threshold [mm].
        proposal_probabilities: the untrained policy's ``FOLLOW``, ``SKIP``, ``DEEP``
            probabilities where the rule proposes a possession.
        idle_probabilities: its ``FOLLOW``, ``POSSESS``, ``DEEP`` probabilities elsewhere.

    Raises:
        ValueError: naming the key, for an unknown or non-condition rule, a bad parameter, a
            threshold < 0, or probabilities that are not three positive numbers summing to 1
            with ``FOLLOW`` the largest.
    """

    rule: str = "condition_horizon"
    params: Mapping[str, Any] = field(default_factory=dict)
    horizon_years: float = 30.0
    deep_work_deviation_mm: float = 1.5
    proposal_probabilities: tuple[float, float, float] = (0.75, 0.2, 0.05)
    idle_probabilities: tuple[float, float, float] = (0.99, 0.005, 0.005)

    def __post_init__(self) -> None:
        if self.rule not in _CONDITION_RULES:
            raise ValueError(
                f"residual.rule = {self.rule!r}: must be one of {', '.join(_CONDITION_RULES)}"
            )
        if not isinstance(self.params, Mapping) or "horizon_years" in self.params:
            raise ValueError(
                f"residual.params = {self.params!r}: a mapping of the rule's parameters, "
                "without horizon_years (the env's)"
            )
        d = self.deep_work_deviation_mm
        if not (isinstance(d, int | float) and math.isfinite(d) and d >= 0):
            raise ValueError(f"residual.deep_work_deviation_mm = {d!r}: must be a number ≥ 0")
        for key in ("proposal_probabilities", "idle_probabilities"):
            p = getattr(self, key)
            ok = (
                isinstance(p, tuple | list)
                and len(p) == N_CHOICES
                and all(isinstance(x, int | float) and 0 < x < 1 for x in p)
                and math.isclose(sum(p), 1.0, abs_tol=1e-6)
                and p[FOLLOW] == max(p)
            )
            if not ok:
                raise ValueError(
                    f"residual.{key} = {p!r}: must be 3 numbers in (0, 1) summing to 1, the "
                    "first (follow the rule) the largest"
                )
            object.__setattr__(self, key, tuple(float(x) for x in p))
        try:
            self.build_rule()
        except (TypeError, ValueError) as err:
            raise ValueError(f"residual.params = {dict(self.params)!r}: {err}") from None

    def build_rule(self) -> ConditionRuleV1:
        """The rule, with the spec's horizon."""
        rule = make_rule_v1(self.rule, horizon_years=self.horizon_years, **dict(self.params))
        assert isinstance(rule, ConditionRuleV1)
        return rule

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready mapping (:meth:`from_json` reads it back)."""
        return {
            "rule": self.rule,
            "params": dict(self.params),
            "horizon_years": self.horizon_years,
            "deep_work_deviation_mm": self.deep_work_deviation_mm,
            "proposal_probabilities": list(self.proposal_probabilities),
            "idle_probabilities": list(self.idle_probabilities),
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> ResidualSpec:
        """The spec of :meth:`to_json` (or of a config's ``residual`` block plus the horizon)."""
        known = {"rule", "params", "horizon_years", *_BLOCK_KEYS[3:]}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"residual: unknown keys {sorted(unknown)}; allowed {sorted(known)}")
        return cls(**dict(data))

    def save(self, folder: str | Path) -> Path:
        """Write :data:`RESIDUAL_FILE` into ``folder``; returns its path."""
        path = Path(folder) / RESIDUAL_FILE
        path.write_text(json.dumps(self.to_json(), indent=2) + "\n", encoding="utf-8")
        return path


def follow_bias(spec: ResidualSpec) -> np.ndarray:
    """Initial logits of both heads ``(6,)``: each head's softmax is its probabilities."""
    return np.log(np.concatenate([spec.proposal_probabilities, spec.idle_probabilities]))


def head_masks(proposal: np.ndarray) -> np.ndarray:
    """``(B, 6)`` masks: the head that applies open, the other held at its first choice."""
    proposed = proposal[:, 0] == CAMPAIGN_POSSESSION
    masks = np.ones((len(proposal), 2 * N_CHOICES), dtype=bool)
    masks[proposed, N_CHOICES + 1 :] = False
    masks[~proposed, 1:N_CHOICES] = False
    return masks


def propose(
    rule: ConditionRuleV1, obs: ObsV1, last: np.ndarray, starts: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    """The rule's proposal for a batch: ``(actions (B, 1 + n), last)``.

    ``last`` (years of the last possession; ``-inf``: none) is returned with the entries of a
    new episode (``starts``) reset, as the rule's own state handling does.
    """
    last = np.array(last, dtype=np.float64).reshape(obs.batch)
    if starts is not None:
        last[np.asarray(starts, dtype=bool).reshape(obs.batch)] = -np.inf
    actions, _ = rule.decide(obs, last, None)
    return np.asarray(actions, dtype=np.int64), last


def compose(
    rule: ConditionRuleV1,
    spec: ResidualSpec,
    obs: ObsV1,
    proposal: np.ndarray,
    last: np.ndarray,
    choice: np.ndarray,
    masks: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The v1 actions of residual choices, and the rule's state after them.

    Args:
        rule: the rule (its recipe thresholds).
        spec: the residual settings (the deep recipe).
        obs: the observation the proposal was made on.
        proposal: ``(B, 1 + n)`` the rule's actions (:func:`propose`).
        last: ``(B,)`` years of the last possession before this decision.
        choice: ``(B, 2)`` residual actions (the head of the rule's proposal applies).
        masks: the env's action masks (one row per entry), or ``None``.

    Returns:
        ``(actions (B, 1 + n) int64, last (B,))``: ``last`` is the decision's time where the
        effective action is a possession.

    Raises:
        ValueError: a choice outside ``0 … 2``.
    """
    choice = np.asarray(choice, dtype=np.int64).reshape(obs.batch, 2)
    if choice.size and (choice.min() < 0 or choice.max() >= N_CHOICES):
        raise ValueError(f"residual actions {choice.tolist()}: must be in 0 … 2")
    proposed = proposal[:, 0] == CAMPAIGN_POSSESSION
    chosen = np.where(proposed, choice[:, 0], choice[:, 1])
    everywhere = np.ones(obs.batch, dtype=bool)
    now = possession_action(obs, everywhere, rule.work_deviation_mm, rule.work_gap_mm)
    deep = possession_action(obs, everywhere, spec.deep_work_deviation_mm, rule.work_gap_mm)
    actions = np.array(proposal, dtype=np.int64, copy=True)
    actions[proposed & (chosen == SKIP)] = CAMPAIGN_NONE  # campaign and segments all 0
    forced = ~proposed & (chosen == POSSESS)
    actions[forced] = now[forced]
    actions[chosen == DEEP] = deep[chosen == DEEP]
    if masks is not None:
        actions = apply_masks_v1(actions, masks)
    years = obs.elapsed_fraction * rule.horizon_years
    possessed = actions[:, 0] == CAMPAIGN_POSSESSION
    return actions, np.where(possessed, years, last)


def _augment(flat: np.ndarray, proposal: np.ndarray) -> np.ndarray:
    """The flat observation with the flag "the rule proposes a possession" appended."""
    flag = (proposal[:, 0] == CAMPAIGN_POSSESSION).astype(flat.dtype)[:, None]
    return np.concatenate([flat, flag], axis=1)


class ResidualVecEnvV1(VecEnvWrapper):
    """Residual actions on a v1 ``VecEnv`` with flat observations (module docstring).

    The observation space is the inner one with one more entry in [0, 1]; the action space
    ``MultiDiscrete([3, 3])``, with :func:`head_masks` as ``env_method("action_masks")``
    (what MaskablePPO asks for). An episode's terminal observation
    (``infos[i]["terminal_observation"]``, which PPO bootstraps a *truncated* episode from)
    gets a 0 flag: the rule's proposal there is never acted on.

    Args:
        venv: the v1 ``VecEnv`` (e.g. ``VecMonitor(BatchedVecEnvV1(...))``).
        spec: the rule and residual settings; its ``horizon_years`` must be the env's.

    Raises:
        ValueError: a non-flat observation space, or a horizon other than the env's.
    """

    def __init__(self, venv: Any, spec: ResidualSpec) -> None:
        inner = venv.observation_space
        if not isinstance(inner, spaces.Box) or len(inner.shape) != 1:
            raise ValueError(
                f"residual: the env's observation space is {inner}; needs observation_mode flat"
            )
        horizon = float(venv.get_attr("env_config", [0])[0].horizon_years)
        if not math.isclose(horizon, spec.horizon_years):
            raise ValueError(
                f"residual.horizon_years = {spec.horizon_years}: the env's is {horizon}"
            )
        space = spaces.Box(
            low=np.append(inner.low, 0.0).astype(inner.dtype),
            high=np.append(inner.high, 1.0).astype(inner.dtype),
            dtype=inner.dtype,
        )
        super().__init__(
            venv, observation_space=space, action_space=spaces.MultiDiscrete(list(ACTION_NVEC))
        )
        self.spec = spec
        self.rule = spec.build_rule()
        self._last = np.full(venv.num_envs, -np.inf)
        self._view: ObsV1 | None = None
        self._proposal: np.ndarray | None = None

    def _observe(self, raw: np.ndarray, starts: np.ndarray) -> np.ndarray:
        self._view, _ = view_observation(raw)
        self._proposal, self._last = propose(self.rule, self._view, self._last, starts)
        return _augment(np.asarray(raw), self._proposal)

    def env_method(self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any):
        """The residual heads' masks for ``"action_masks"``; anything else: the inner env's."""
        if method_name != "action_masks":
            return self.venv.env_method(method_name, *args, indices=indices, **kwargs)
        if self._proposal is None:
            raise RuntimeError("residual env: reset() before action_masks()")
        masks = head_masks(self._proposal)
        return [masks[i] for i in self._get_indices(indices)]

    def reset(self) -> np.ndarray:  # noqa: D102
        return self._observe(self.venv.reset(), np.ones(self.num_envs, dtype=bool))

    def step_async(self, actions: np.ndarray) -> None:  # noqa: D102
        if self._view is None or self._proposal is None:
            raise RuntimeError("residual env: reset() before step()")
        masks = np.stack(self.venv.env_method("action_masks"))
        v1, self._last = compose(
            self.rule, self.spec, self._view, self._proposal, self._last, actions, masks
        )
        self.venv.step_async(v1)

    def step_wait(self) -> Any:  # noqa: D102
        raw, rewards, dones, infos = self.venv.step_wait()
        for i in np.flatnonzero(dones):
            term = infos[i].get("terminal_observation")
            if term is not None:
                infos[i]["terminal_observation"] = np.append(term, 0.0).astype(term.dtype)
        return self._observe(raw, np.asarray(dones, dtype=bool)), rewards, dones, infos


class ResidualPolicy:
    """A trained residual model as a v1 policy: raw v1 observations in, v1 actions out.

    Args:
        saved: the model with its normalisation (:class:`agents.policy.SavedPolicy`), trained
            on :class:`ResidualVecEnvV1`.
        spec: the residual spec it was trained with (its ``residual.json``).

    ``state`` (SB3's ``predict`` convention) carries the rule's state: the years of the last
    possession per batch entry.
    """

    observation_mode = "flat"

    def __init__(self, saved: Any, spec: ResidualSpec) -> None:
        self.saved = saved
        self.spec = spec
        self.rule = spec.build_rule()
        self.path = saved.path
        self.run = saved.run

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
        action_masks: np.ndarray | None = None,
    ) -> tuple[np.ndarray, Any]:
        """The v1 action for a flat v1 observation (batched or not), and the new state.

        Raises:
            ValueError: an observation of another size than the model was trained on.
        """
        obs, batched = view_observation(observation)
        flat = np.asarray(observation, dtype=np.float32).reshape(obs.batch, -1)
        want = self.saved.model.observation_space.shape[0]
        if flat.shape[1] + 1 != want:
            raise ValueError(
                f"residual model {self.path}: trained on {want - 1} observation values, "
                f"given {flat.shape[1]}"
            )
        last = np.full(obs.batch, -np.inf) if state is None else state
        proposal, last = propose(self.rule, obs, last, episode_start)
        choice, _ = self.saved.predict(
            _augment(flat, proposal), deterministic=deterministic, action_masks=head_masks(proposal)
        )
        masks = None
        if action_masks is not None:
            masks = np.asarray(action_masks, dtype=bool).reshape(obs.batch, -1)
        actions, last = compose(self.rule, self.spec, obs, proposal, last, choice, masks)
        return (actions if batched else actions[0]), last


_BLOCK_KEYS = (
    "rule",
    "params",
    "tuned",
    "deep_work_deviation_mm",
    "proposal_probabilities",
    "idle_probabilities",
)


def residual_from_config(
    data: Any, horizon_years: float, algo: str, env_id: str, env_kwargs: Mapping[str, Any]
) -> ResidualSpec | None:
    """The spec of an agent config's ``residual`` block (``None``: not a residual learner).

    The block: ``rule`` (default ``condition_horizon``), its ``params`` or ``tuned`` (a
    tuned-rules JSON holding the rule), and :class:`ResidualSpec`'s ``deep_work_deviation_mm``,
    ``proposal_probabilities``, ``idle_probabilities``.

    Raises:
        ConfigError: naming ``residual.KEY``: an unknown key, a bad value, a missing tuned
            file or rule, or a config the residual learner cannot serve (an algorithm other
            than ``maskable_ppo``, which the two heads' masks need; a v0 id; the ``dict``
            observation).
    """
    from track_env.physics.validation import ConfigError  # noqa: PLC0415
    from track_env.registration import ENV_IDS_V1  # noqa: PLC0415

    if data is None:
        return None
    if algo != "maskable_ppo":
        raise ConfigError("residual", data, f"null for algo {algo!r} (maskable_ppo only)")
    if env_id not in ENV_IDS_V1:
        raise ConfigError("residual", data, f"null for env_id {env_id} (v1 ids only)")
    if env_kwargs.get("observation_mode", "dict") != "flat":
        raise ConfigError("residual", data, "null unless env_kwargs.observation_mode is 'flat'")
    if not isinstance(data, Mapping):
        raise ConfigError("residual", data, "null or a mapping (rule, params or tuned, …)")
    unknown = set(data) - set(_BLOCK_KEYS)
    if unknown:
        raise ConfigError("residual", dict(data), f"keys among {', '.join(_BLOCK_KEYS)}")
    block = dict(data)
    rule = block.pop("rule", "condition_horizon")
    tuned = block.pop("tuned", None)
    params = dict(block.pop("params", None) or {})
    if tuned is not None:
        if params:
            raise ConfigError("residual.tuned", tuned, "left out when params are given")
        from agents.tune_v1 import load_tuned_rules_v1  # noqa: PLC0415

        try:
            rules, _ = load_tuned_rules_v1(tuned)
        except (OSError, ValueError) as err:
            raise ConfigError("residual.tuned", tuned, f"a v1 tuned-rules JSON ({err})") from None
        if rule not in rules:
            why = f"a tuned-rules JSON with rule {rule!r} (found: {sorted(rules) or 'none'})"
            raise ConfigError("residual.tuned", tuned, why)
        params = {k: v for k, v in rules[rule].items() if k != "horizon_years"}
    try:
        return ResidualSpec(rule=rule, params=params, horizon_years=horizon_years, **block)
    except (TypeError, ValueError) as err:
        raise ConfigError("residual", dict(data), str(err)) from None


def find_residual_spec(model_path: str | Path) -> ResidualSpec | None:
    """The :data:`RESIDUAL_FILE` of a saved model: in its folder or (a checkpoint) the one above."""
    path = Path(model_path)
    for folder in (path.parent, path.parent.parent):
        spec_file = folder / RESIDUAL_FILE
        if spec_file.is_file():
            return ResidualSpec.from_json(json.loads(spec_file.read_text(encoding="utf-8")))
    return None


def set_follow_bias(model: Any, spec: ResidualSpec) -> None:
    """Give a fresh PPO model's action head the initial logits of :func:`follow_bias`."""
    import torch  # noqa: PLC0415

    head = model.policy.action_net
    with torch.no_grad():
        head.bias.copy_(torch.as_tensor(follow_bias(spec), dtype=head.bias.dtype))
