import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from visreward.errors import UnknownNameError
from visreward.tasks import TASKS, episode_length, episode_success, get_task
from visreward.tasks.rendering import render_rgb

ALL = TASKS.names()


def test_unknown_task_names_closest():
    with pytest.raises(UnknownNameError, match=r"'pushr'.*Did you mean 'pusher'"):
        get_task("pushr")


def test_four_builtin_tasks():
    # the paper's four; Fetch through two stacked views (fixed, or following the goal) and
    # Reacher through a camera that follows its target (from 0.4 m and from 0.2 m), Pusher
    # from closer in
    assert set(ALL) == {"pendulum", "reacher", "pusher", "fetch-reach", "fetch-reach-2v",
                        "fetch-reach-goal", "reacher-goal", "reacher-close",
                        "fetch-reach-close", "pusher-close"}
    assert get_task("pendulum").threshold == 0.15
    for name in ("reacher", "pusher", "fetch-reach"):
        assert get_task(name).threshold == 0.01


def test_threshold_override_is_explicit():
    assert get_task("reacher", threshold=0.02).threshold == 0.02
    assert get_task("reacher").threshold == 0.01
    with pytest.raises(ValueError, match="threshold must be > 0"):
        get_task("reacher", threshold=-1.0)


@pytest.mark.parametrize("name", ALL)
def test_env_checker_and_frames(name):
    task = get_task(name)
    env = task.make_env()
    check_env(env.unwrapped, skip_render_check=True)
    env = task.make_env()
    env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(3):
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        assert not terminated and not truncated
    frame = render_rgb(env)
    assert frame.shape == (160, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 1.0  # not blank
    m = task.measure(env)
    # the oracle measure, recomputed from the observation the env returned
    assert m == pytest.approx(_measure_from_obs(name, obs), abs=1e-5)
    assert m > task.threshold  # 3 random steps from reset do not solve a task
    assert task.dense_reward(m) == -m
    assert task.sparse_reward(m) == -1.0
    env.close()


def _measure_from_obs(name, obs):
    """Table 1's measure from a Gymnasium observation (not from the simulator state)."""
    if name == "pendulum":  # [cos phi, sin phi, phi dot]
        return abs(float(np.arctan2(obs[1], obs[0])))
    if name.startswith("reacher"):  # [..., fingertip - target (x, y)]
        return float(np.linalg.norm(obs[8:10]))
    if name.startswith("pusher"):  # [qpos 7, qvel 7, tips_arm, object, goal (x, y, z each)]
        return float(np.linalg.norm(obs[17:19] - obs[20:22]))
    assert name.startswith("fetch-reach")  # achieved_goal is the grip site's position
    return float(np.linalg.norm(obs["achieved_goal"] - obs["desired_goal"]))


@pytest.mark.parametrize("name", ALL)
def test_episode_is_100_steps_without_early_termination(name):
    env = get_task(name).make_env(render=False)
    env.reset(seed=1)
    for t in range(100):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        assert not terminated
        assert truncated == (t == 99)


def test_sparse_reward_sign_is_zero_on_success():
    t = get_task("reacher")
    assert t.sparse_reward(0.005) == 0.0
    assert t.sparse_reward(0.05) == -1.0
    p = get_task("pendulum")
    assert p.sparse_reward(0.1) == 0.0 and p.sparse_reward(0.2) == -1.0


def test_episode_metrics():
    m = np.r_[np.full(50, 1.0), np.full(50, 0.001)]
    assert episode_success(m, 0.01)
    assert episode_length(m, 0.01) == 51
    never = np.full(100, 1.0)
    assert not episode_success(never, 0.01) and episode_length(never, 0.01) == 100
    # the mean of the last 10 steps decides, not the last step alone
    spiky = np.r_[np.full(91, 0.0), np.full(9, 0.02)]
    assert not episode_success(spiky, 0.01)
    with pytest.raises(ValueError):
        episode_success(np.array([]), 0.01)


def test_two_mujoco_envs_in_one_process_render_their_own_frames():
    """Gymnasium does not make each env's GL context current; visreward does."""
    a_task, b_task = get_task("reacher"), get_task("pusher")

    def frames_alone(task):
        env = task.make_env()
        env.reset(seed=3)
        out = []
        for i in range(3):
            env.step(np.full(env.action_space.shape, 0.1 * (i + 1), dtype=np.float32))
            out.append(render_rgb(env))
        env.close()
        return out

    alone_a, alone_b = frames_alone(a_task), frames_alone(b_task)
    ea, eb = a_task.make_env(), b_task.make_env()
    ea.reset(seed=3)
    eb.reset(seed=3)
    for i in range(3):
        ea.step(np.full(ea.action_space.shape, 0.1 * (i + 1), dtype=np.float32))
        eb.step(np.full(eb.action_space.shape, 0.1 * (i + 1), dtype=np.float32))
        fb = render_rgb(eb)
        fa = render_rgb(ea)
        np.testing.assert_array_equal(fa, alone_a[i])
        np.testing.assert_array_equal(fb, alone_b[i])
    ea.close()
    eb.close()


def test_register_own_task():
    import dataclasses

    from visreward.tasks import register_task

    base = get_task("reacher")
    mine = dataclasses.replace(base, name="my-reacher", threshold=0.02)
    register_task(mine)
    try:
        assert get_task("my-reacher").threshold == 0.02
    finally:
        TASKS._entries.pop("my-reacher")


def test_segmentation_finds_the_goal_markers_and_leaves_rgb_unchanged():
    from visreward.tasks.rendering import marker_pixels

    task = get_task("pusher")
    env = task.make_env()
    env.reset(seed=0)
    before = render_rgb(env)
    goal, obj = marker_pixels(env, task.goal_markers)
    assert goal > 100 and obj > 50  # both visible at reset in the pusher camera
    np.testing.assert_array_equal(render_rgb(env), before)  # flags restored
    fetch = get_task("fetch-reach")
    fenv = fetch.make_env()
    fenv.reset(seed=1)
    assert marker_pixels(fenv, fetch.goal_markers)[0] > 0
    env.close()
    fenv.close()


def test_pusher_close_is_pusher_through_a_closer_camera():
    """pusher-close changes the camera alone (and its name): the same env, observation and
    measure; at a reset its goal disc covers about four times the pixels (twice the pixels
    per cm) and the object is in view."""
    import dataclasses

    from visreward.tasks.rendering import marker_pixels

    paper, close = get_task("pusher"), get_task("pusher-close")
    assert dataclasses.replace(close, name="pusher", camera=paper.camera,
                               hyperparams_task=None) == paper
    px = []
    for task in (paper, close):
        env = task.make_env()
        obs, _ = env.reset(seed=0)
        px.append((marker_pixels(env, task.goal_markers), obs, task.measure(env)))
        env.close()
    (goal_p, _), (goal_c, obj_c) = px[0][0], px[1][0]
    assert goal_c > 3.5 * goal_p and obj_c > 200
    np.testing.assert_array_equal(px[0][1], px[1][1])
    assert px[0][2] == px[1][2]


def test_pendulum_frames_with_cached_arrow_image_equal_gymnasiums():
    """render_rgb serves Pendulum's arrow image from memory; the frames stay identical."""
    import pygame

    task = get_task("pendulum")
    env = task.make_env()
    env.reset(seed=3)
    for u in (-2.0, 0.5, 2.0):
        env.step(np.array([u], dtype=np.float32))
        ours = render_rgb(env)
        assert pygame.image.load.__name__ == "load"  # the cache is gone after rendering
        np.testing.assert_array_equal(ours, env.unwrapped.render())
    env.close()


def test_fetch_goals_are_reachable_and_seeded():
    from visreward.tasks.builtin import FETCH_GOAL_MIN_Z

    task = get_task("fetch-reach")
    assert task.revision == 4 and task.revision_tag == ":rev4"
    assert get_task("reacher").revision_tag == ""  # unrevised tasks keep their old hashes
    env = task.make_env(render=False)
    raw = gym.make("FetchReach-v4")  # gymnasium-robotics as shipped, for comparison
    low = 0
    for seed in range(40):  # seed 0's raw goal is below the floor (z = 0.397)
        obs, _ = env.reset(seed=seed)
        goal = env.unwrapped.goal.copy()
        assert goal[2] >= FETCH_GOAL_MIN_Z
        np.testing.assert_array_equal(obs["desired_goal"], goal)
        raw_obs, _ = raw.reset(seed=seed)
        if raw_obs["desired_goal"][2] < FETCH_GOAL_MIN_Z:
            low += 1
        else:  # a reachable goal is left as gymnasium-robotics drew it
            np.testing.assert_array_equal(raw_obs["desired_goal"], goal)
        obs2, _ = env.reset(seed=seed)
        np.testing.assert_array_equal(obs2["desired_goal"], goal)
    assert low >= 1
    env.close()
    raw.close()


def test_fetch_observations_equal_the_librarys_with_joints_indexed():
    """Fetch's env reads its robot joints at addresses looked up once (JointIndexedUtils):
    its observations equal gymnasium-robotics' own, bit for bit, step for step."""
    from visreward.tasks.builtin import JointIndexedUtils, ReachableGoal

    env = get_task("fetch-reach").make_env(render=False)
    assert isinstance(env.unwrapped._utils, JointIndexedUtils) and env.unwrapped._utils.indexed
    raw = ReachableGoal(gym.make("FetchReach-v4"))  # the library's utils, the same goals
    rng = np.random.default_rng(0)
    for seed in (0, 1):
        pairs = [(env.reset(seed=seed)[0], raw.reset(seed=seed)[0])]
        for _ in range(60):
            act = rng.uniform(-1, 1, 4).astype(np.float32)
            pairs.append((env.step(act)[0], raw.step(act)[0]))
        for ours, theirs in pairs:
            for key in theirs:
                assert ours[key].dtype == theirs[key].dtype
                np.testing.assert_array_equal(ours[key], theirs[key])
    env.close()
    raw.close()


def test_fetch_xray_draws_the_target_through_the_arm():
    import dataclasses

    import mujoco

    from visreward.tasks.rendering import XRAY_ATTR, _draw, render_segmentation, xray_pixels

    assert not get_task("fetch-reach").xray  # available, off by default
    task = dataclasses.replace(get_task("fetch-reach"), xray=True)
    env = task.make_env()
    sid = mujoco.mj_name2id(env.unwrapped.model, mujoco.mjtObj.mjOBJ_SITE, "target0")
    env.reset(seed=10_000)
    seg = render_segmentation(env)
    seen = (seg[..., 0] == int(mujoco.mjtObj.mjOBJ_SITE)) & (seg[..., 1] == sid)
    assert seen.sum() > 20  # an unoccluded target at reset
    with_xray = render_rgb(env)
    cfg = getattr(env.unwrapped, XRAY_ATTR)
    delattr(env.unwrapped, XRAY_ATTR)
    plain = render_rgb(env)
    setattr(env.unwrapped, XRAY_ATTR, cfg)
    changed = (with_xray != plain).any(axis=-1)
    # the projected disc lies on the rendered sphere: it changes pixels only there and at
    # its rim, and its pixel count matches the sphere's
    assert changed.sum() > 0 and (changed & ~seen).sum() <= 0.25 * seen.sum()
    assert abs(xray_pixels(env) - int(seen.sum())) <= 0.25 * seen.sum()
    # every pixel of the (unoccluded) sphere is the half-and-half blend of the plain frame
    # and the site's colour, whatever the sphere's shading there: a wrong alpha or colour,
    # or a disc off by a pixel, leaves some of them unblended
    colour = 255.0 * env.unwrapped.model.site_rgba[sid, :3]
    blend = np.rint(0.5 * plain.astype(np.float64) + 0.5 * colour).astype(np.uint8)
    # (the sphere's highlight is already pure red; elsewhere the blend brightens it)
    assert (plain[seen] != blend[seen]).any(axis=-1).mean() >= 0.75
    np.testing.assert_array_equal(with_xray[seen], blend[seen])
    # move the goal behind the gripper, as seen from the camera
    u = env.unwrapped
    grip = u._utils.get_site_xpos(u.model, u.data, "robot0:grip").copy()
    v, _ = _draw(env)
    cam = mujoco.mjv_averageCamera(v.scn.camera[0], v.scn.camera[1])
    u.goal = grip + 0.08 * np.asarray(cam.forward)  # 8 cm behind the gripper, seen from the camera
    seg = render_segmentation(env)
    hidden = (seg[..., 0] == int(mujoco.mjtObj.mjOBJ_SITE)) & (seg[..., 1] == sid)
    frame = render_rgb(env)
    assert hidden.sum() < xray_pixels(env)  # (partly) hidden, yet drawn through
    red = frame[..., 0].astype(int) - frame[..., 2].astype(int) > 60
    assert red.sum() >= 0.8 * xray_pixels(env)
    env.close()


def test_a_stacked_camera_draws_each_view_into_its_strip():
    """Fetch's two-view camera: each strip of the frame is what that view alone renders
    (same pose and aspect), top to bottom; the goal is segmented in both strips."""
    import dataclasses

    from visreward.tasks.builtin import FETCH_TWO_VIEWS
    from visreward.tasks.camera import CameraSpec
    from visreward.tasks.rendering import marker_pixels, render_segmentation

    base = get_task("fetch-reach")
    stacked = dataclasses.replace(base, camera=FETCH_TWO_VIEWS)
    env = stacked.make_env()
    env.reset(seed=3)
    frame = render_rgb(env)
    assert frame.shape == (160, 160, 3)
    for k, view in enumerate(FETCH_TWO_VIEWS.views):
        alone = dataclasses.replace(base, camera=view, render_fit=None)
        e = alone.make_env()
        e.reset(seed=3)
        strip = render_rgb(e)
        assert strip.shape == (80, 160, 3)
        diff = np.abs(frame[80 * k: 80 * (k + 1)].astype(int) - strip)
        # equal but for a few edge pixels the GL rasteriser rounds a level apart in a
        # viewport drawn at an offset; a strip drawn in the wrong place differs everywhere
        assert (diff != 0).mean() < 1e-3 and diff.max() <= 8, ((diff != 0).mean(), diff.max())
        e.close()
    seg = render_segmentation(env)
    assert seg.shape[:2] == (160, 160)
    assert marker_pixels(env, stacked.goal_markers)[0] > 0
    env.close()
    # records: a single view's dict is as before; a stacked one round-trips
    assert "views" not in base.camera.to_dict()
    assert CameraSpec.from_dict(FETCH_TWO_VIEWS.to_dict()) == FETCH_TWO_VIEWS
    with pytest.raises(ValueError, match="heights adding up to 160"):
        CameraSpec(1.0, 0.0, 0.0, (0.0, 0.0, 0.0), height=160,
                   views=(FETCH_TWO_VIEWS.views[0],))
    from visreward.errors import ConfigError

    with pytest.raises(ConfigError, match="x-ray markers are drawn for one view"):
        dataclasses.replace(stacked, xray=True)
    # the builtin variant: fetch-reach's env and expert, its tuned hyperparameter entries
    from visreward.agents.algos import hyperparams

    variant = get_task("fetch-reach-2v")
    assert variant.camera == FETCH_TWO_VIEWS and variant.env_id == base.env_id
    for algo in ("sac", "td3"):
        assert hyperparams(algo, "fetch-reach-2v") == hyperparams(algo, "fetch-reach")
    assert hyperparams("sac", "fetch-reach") != hyperparams("sac", "__none__")


def test_a_tracking_camera_keeps_the_goal_at_the_centre_of_each_view():
    """fetch-reach-goal's views follow the goal site: the goal marker's pixels are centred
    in both strips whatever the episode's goal, while in fetch-reach-2v's fixed views they
    move with it; an unknown site is one clear error naming the model's sites."""
    import dataclasses

    from visreward.errors import ConfigError
    from visreward.tasks.camera import CameraSpec
    from visreward.tasks.rendering import render_segmentation

    def goal_centres(task, seed):
        env = task.make_env()
        env.reset(seed=seed)
        u = env.unwrapped
        sid = mujoco.mj_name2id(u.model, mujoco.mjtObj.mjOBJ_SITE, "target0")
        seg = render_segmentation(env)
        env.close()
        mask = (seg[..., 0] == int(mujoco.mjtObj.mjOBJ_SITE)) & (seg[..., 1] == sid)
        out = []
        for k in range(2):
            rows, cols = np.nonzero(mask[80 * k: 80 * (k + 1)])
            assert rows.size > 0, (task.name, seed, k)
            out.append((rows.mean(), cols.mean()))
        return np.asarray(out)

    tracked, fixed = get_task("fetch-reach-goal"), get_task("fetch-reach-2v")
    assert tracked.env_id == fixed.env_id and tracked.camera.tracks and not fixed.camera.tracks
    seeds = (0, 1, 3)  # goals the gripper does not hide in the first frame (seed 2's does)
    on = np.stack([goal_centres(tracked, s) for s in seeds])
    off = np.stack([goal_centres(fixed, s) for s in seeds])
    assert np.abs(on - [39.5, 79.5]).max() < 1.0, on  # strip centre (pixel centres)
    assert np.ptp(off, axis=0).max() > 10.0, off  # the fixed views see the goal move
    # records round-trip; an untracked camera's dict has no track key
    assert CameraSpec.from_dict(tracked.camera.to_dict()) == tracked.camera
    assert "track" not in fixed.camera.views[0].to_dict()
    # one view alone can follow a body: Reacher's target stays at the frame's centre
    reacher = get_task("reacher-goal")
    centres = []
    for seed in seeds:
        env = reacher.make_env()
        env.reset(seed=seed)
        frame = render_rgb(env).astype(int)
        env.close()
        red = (frame[..., 0] - frame[..., 2] > 60) & (frame[..., 0] > 120)
        rows, cols = np.nonzero(red)
        centres.append((rows.mean(), cols.mean()))
    assert np.abs(np.asarray(centres) - [79.5, 79.5]).max() < 1.5, centres
    bad = dataclasses.replace(tracked, camera=dataclasses.replace(
        tracked.camera.views[0], track="no-such-site", height=160))
    with pytest.raises(ConfigError, match=r"'no-such-site'.*sites: .*target0.*bodies: "):
        bad.make_env()
