"""Input and output: config resolution and loading (YAML → validated dataclasses), results.

Layer: imports :mod:`track_env.physics` and yaml; never the environment, the CLI or agents.
"""
