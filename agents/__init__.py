"""Maintenance agents: hand-written rules and learned policies, trained and evaluated.

Modules, one job each (``track_env`` never imports this package):

* :mod:`agents.rules`: do-nothing, threshold and periodic rules (SB3's ``predict``);
* :mod:`agents.policy`: the :class:`~agents.policy.Policy` protocol and the one loader of
  saved PPO / MaskablePPO models (:func:`~agents.policy.load_policy`,
  :func:`~agents.policy.load_agent`);
* :mod:`agents.seeds`: training, validation and evaluation seeds (disjoint by construction);
* :mod:`agents.config`: the agent config (:class:`~agents.config.AgentConfig`, RL Zoo keys);
* :mod:`agents.callbacks`, :mod:`agents.run_folder`, :mod:`agents.train`: training;
* :mod:`agents.episodes`, :mod:`agents.backends`, :mod:`agents.evaluate`: running policies on
  seeded episodes (local processes or Ray);
* :mod:`agents.stats`, :mod:`agents.report`, :mod:`agents.plots`: tables, files, figures;
* :mod:`agents.tuning`: grid search of rule parameters on training seeds;
* :mod:`agents.cli`: the ``train``, ``evaluate`` and ``tune-rules`` commands of ``track-env``.
"""
