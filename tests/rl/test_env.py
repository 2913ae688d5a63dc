"""The Gymnasium environment: checker, seeding, the cycle's own policy, vector envs."""

import functools
import subprocess
import sys
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from cocarry.errors import InvalidInputError  # noqa: E402
from cocarry.rl import ENV_ID, CoCarryEnv  # noqa: E402


@pytest.mark.parametrize("mode", ["twist", "weights"])
def test_the_env_checker_passes_in_both_action_modes(mode):
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make(ENV_ID, scenario="paper4", action_mode=mode, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # advice on unbounded boxes, not failures
        check_env(env.unwrapped)


def _rollout(env, seed, steps, policy):
    obs, info = env.reset(seed=seed)
    out = [obs]
    for k in range(steps):
        obs, reward, terminated, truncated, info = env.step(policy(k, info))
        out.append((obs, reward))
        if terminated or truncated:
            break
    return out


def _same(a, b):
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, tuple):
        return all(_same(x, y) for x, y in zip(a, b, strict=True))
    return np.array_equal(a, b)


def test_same_seed_same_rollout_and_another_seed_differs():
    env = CoCarryEnv("paper3", action_mode="weights")
    policy = lambda k, info: np.array([0.2 * np.sin(k / 20), 0.1], dtype=np.float32)  # noqa: E731
    first = _rollout(env, 7, 300, policy)
    second = _rollout(env, 7, 300, policy)
    assert _same(tuple(first), tuple(second))
    other = _rollout(env, 8, 300, policy)
    assert not _same(tuple(first), tuple(other))


def test_the_cycles_own_command_as_the_action_reaches_the_goal_in_paper1():
    env = gymnasium.make(ENV_ID, scenario="paper1")
    _, info = env.reset(seed=0)
    total = 0.0
    for _ in range(10_000):
        _, reward, terminated, truncated, info = env.step(info["pia_command"])
        total += reward
        if terminated or truncated:
            break
    assert terminated and not truncated and info["end_reason"] == "goal reached"
    result = env.unwrapped.result()
    assert result.metrics["success"] and result.metrics["collisions"] == 0
    assert total > 5.0  # progress to the goal plus the goal bonus, less a little effort


def test_commands_stay_within_the_limits_whatever_the_policy_asks():
    env = CoCarryEnv("paper1")
    env.reset(seed=1)
    lim = env.loaded.cycle_params.limits
    rng = np.random.default_rng(0)
    for _ in range(300):
        _, _, terminated, truncated, _ = env.step(rng.uniform(-5, 5, 2))
        if terminated or truncated:
            break
    trace = env.result().trace
    v = np.array([r["v_cmd"] for r in trace])
    w = np.array([r["omega_cmd"] for r in trace])
    assert v.max() <= lim.v_max_mps + 1e-9 and v.min() >= lim.v_min_mps - 1e-9
    assert np.abs(w).max() <= lim.omega_max_radps + 1e-9
    assert np.abs(np.diff(v)).max() <= lim.accel_max_mps2 * 0.01 + 1e-9
    assert np.abs(np.diff(w)).max() <= lim.alpha_max_radps2 * 0.01 + 1e-9


def test_a_collision_terminates_with_its_penalty():
    env = CoCarryEnv("paper1", reward_weights={"collision": 100.0, "progress": 0.0})
    env.reset(seed=0)
    for _ in range(3000):
        _, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0]))  # full ahead
        if terminated or truncated:
            break
    assert terminated and info["end_reason"] == "collision"
    assert reward <= -100.0 + 1e-6


def test_observation_fields_are_named_and_in_si_units():
    env = CoCarryEnv("paper4")
    obs, _ = env.reset(seed=0)
    start = env.loaded.start
    assert obs["robot_pose"] == pytest.approx([start.x, start.y, start.theta], abs=1e-6)
    assert np.linalg.norm(obs["route_direction"]) == pytest.approx(1.0, abs=1e-6)
    gx, gy = env.loaded.scenario.goal
    s = env.episode.state
    c = ((s.grasp[0] + s.handle[0]) / 2, (s.grasp[1] + s.handle[1]) / 2)
    assert obs["goal_vector"] == pytest.approx([gx - c[0], gy - c[1]], abs=1e-5)
    assert obs["obstacle_vectors"].shape == (4, 2)
    assert set(obs) == set(env.observation_space.spaces)
    flat = gymnasium.wrappers.FlattenObservation(env)
    vector, _ = flat.reset(seed=0)
    assert vector.shape == flat.observation_space.shape


def test_render_returns_a_frame_and_step_draws_nothing(monkeypatch):
    import cocarry.experiments.reports.figures as figures

    env = CoCarryEnv("paper1", render_mode="rgb_array", frame_size=(320, 240))
    env.reset(seed=0)
    calls = []
    original = figures.frame_rgb
    monkeypatch.setattr(figures, "frame_rgb", lambda *a, **k: calls.append(1) or original(*a, **k))
    for _ in range(5):
        env.step(np.zeros(2))
    assert calls == []
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    assert len(calls) == 1 and frame.std() > 10  # a picture, not a blank


@pytest.mark.parametrize("vector", ["sync", "async"])
def test_four_copies_step_in_lock_step(vector):
    make = functools.partial(CoCarryEnv, scenario="paper1", action_mode="weights")
    cls = gymnasium.vector.SyncVectorEnv if vector == "sync" else gymnasium.vector.AsyncVectorEnv
    envs = cls([make] * 4)
    try:
        obs, infos = envs.reset(seed=[0, 1, 2, 3])
        assert obs["robot_pose"].shape == (4, 3)
        for k in range(1, 51):
            obs, rewards, _, _, infos = envs.step(np.zeros((4, 2), np.float32))
            assert np.allclose(infos["t"], k * 0.01)
        assert rewards.shape == (4,)
        # different seeds: different people, different forces
        assert len({float(x) for x in obs["wrist_force"][:, 0]}) > 1
    finally:
        envs.close()


def test_bad_arguments_are_clear():
    with pytest.raises(InvalidInputError, match="action_mode"):
        CoCarryEnv("paper1", action_mode="torque")
    env = CoCarryEnv("paper1")
    env.reset(seed=0)
    with pytest.raises(InvalidInputError, match="two finite numbers"):
        env.step([np.nan, 0.0])


def test_without_gymnasium_the_import_says_how_to_install_it():
    code = "import sys; sys.modules['gymnasium'] = None\nimport cocarry.rl"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode != 0
    assert "pip install 'cocarry[rl]'" in r.stderr


def test_the_example_runs_a_policy_and_exports_its_data(tmp_path):
    pytest.importorskip("pyarrow")
    from pathlib import Path

    example = Path(__file__).parents[2] / "examples" / "learning.py"
    r = subprocess.run(
        [sys.executable, str(example), str(tmp_path / "out")], capture_output=True, text=True
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("goal reached") == 3
    with np.load(tmp_path / "out" / "dataset.npz") as z:
        assert set(z["episode"]) == {"seed0", "seed1", "seed2"}
        assert "human_fx_ahead" in z.files
