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

* :class:`~agents.residual_config.ResidualSpec` — the rule, its parameters and the residual
  settings (:mod:`agents.residual_config`, with the config key); written as ``residual.json``
  beside a trained model, which :func:`agents.policy.load_policy` reads to wrap the model in
  :class:`ResidualPolicy`.
* :class:`ResidualVecEnvV1` — an SB3 ``VecEnvWrapper`` of a v1 ``VecEnv`` (flat observations):
  the two-head actions and their masks (``env_method("action_masks")``), observations with the
  flag appended; the inner env's action masks are applied to the composed v1 action.
* :class:`ResidualPolicy` — a trained model as a v1 policy (SB3's ``predict``, raw v1
  observations in, v1 actions out) for :mod:`agents.evaluate_v1`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnvWrapper

from agents.obs_v1 import ObsV1, apply_masks_v1, view_observation
from agents.residual_config import (
    ACTION_NVEC,
    DEEP,
    N_CHOICES,
    POSSESS,
    SKIP,
    ResidualSpec,
)
from agents.rules_v1 import (
    CAMPAIGN_NONE,
    CAMPAIGN_POSSESSION,
    ConditionRuleV1,
    possession_action,
)

__all__ = [
    "ResidualPolicy",
    "ResidualVecEnvV1",
    "compose",
    "follow_bias",
    "head_masks",
    "propose",
    "set_follow_bias",
]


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
        flat = self._flat(observation, obs.batch)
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

    def _flat(self, observation: Any, batch: int) -> np.ndarray:
        flat = np.asarray(observation, dtype=np.float32).reshape(batch, -1)
        want = self.saved.model.observation_space.shape[0]
        if flat.shape[1] + 1 != want:
            raise ValueError(
                f"residual model {self.path}: trained on {want - 1} observation values, "
                f"given {flat.shape[1]}"
            )
        return flat

    def probabilities(self, observation: Any, proposal: np.ndarray) -> np.ndarray:
        """``(B, 3)`` probabilities of the choices of the head that applies at each state.

        At a proposal (``proposal[:, 0]`` is a possession) follow / skip / deep, elsewhere
        follow / possess / deep; ``proposal`` as :func:`propose` returns it for these states.
        What a stochastic policy would play, and what moves before the deterministic one does.
        """
        import torch  # noqa: PLC0415

        obs, _ = view_observation(observation)
        aug = _augment(self._flat(observation, obs.batch), proposal)
        if self.saved.vecnormalize is not None:
            aug = self.saved.vecnormalize.normalize_obs(aug)
        policy = self.saved.model.policy
        obs_t, _ = policy.obs_to_tensor(aug)
        with torch.no_grad():
            dist = policy.get_distribution(obs_t, action_masks=head_masks(proposal))
        at_proposal, idle = (d.probs.cpu().numpy() for d in dist.distributions)
        return np.where((proposal[:, 0] == CAMPAIGN_POSSESSION)[:, None], at_proposal, idle)


def set_follow_bias(model: Any, spec: ResidualSpec) -> None:
    """Give a fresh PPO model's action head the initial logits of :func:`follow_bias`."""
    import torch  # noqa: PLC0415

    head = model.policy.action_net
    with torch.no_grad():
        head.bias.copy_(torch.as_tensor(follow_bias(spec), dtype=head.bias.dtype))
