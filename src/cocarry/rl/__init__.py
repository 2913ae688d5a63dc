"""Learning interfaces: the Gymnasium environment ``cocarry/CoCarry-v0`` (extra ``rl``).

``import cocarry.rl`` registers the environment::

    import gymnasium
    import cocarry.rl

    env = gymnasium.make("cocarry/CoCarry-v0", scenario="paper1", human="volunteer1")

The documentation of observation, actions and reward is in :mod:`cocarry.rl.env` and
``docs/learning.md``.
"""

try:
    import gymnasium
except ImportError:  # pragma: no cover - exercised in a test with gymnasium hidden
    raise ImportError(
        "cocarry.rl needs the rl extra (Gymnasium): pip install 'cocarry[rl]'"
    ) from None

from cocarry.rl.env import ENV_ID, CoCarryEnv, RewardWeights

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="cocarry.rl.env:CoCarryEnv")

__all__ = ["ENV_ID", "CoCarryEnv", "RewardWeights"]
