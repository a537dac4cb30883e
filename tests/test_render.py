"""The 3D renderer through the env: frames come from the simulation (legs move between frames of
a walking tripod, a fall shows as the body's tilt), the render modes, arguments and RecordVideo."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import hexcpg
from hexcpg import _core


def tripod_action(env) -> np.ndarray:
    return env.unwrapped.params_to_action(_core.gait_params("tripod"))


def purple(img: np.ndarray) -> np.ndarray:
    """The left legs' femur and tibia pixels (blue above red above green; nothing else in the
    scene is purple: the path is blue with red below green, the trail red)."""
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return (b > r + 15) & (r > g + 25)


def body_pixels(img: np.ndarray, fallen: bool) -> np.ndarray:
    r, g, b = (img[..., k].astype(int) for k in range(3))
    if fallen:  # magenta
        return (r > 100) & (g < 60) & (b > 0.4 * r) & (b < 0.95 * r)
    return (r > 150) & (g > 60) & (g < 170) & (b < 70)  # orange


def axis_angle_deg(mask: np.ndarray) -> float:
    """The angle of the mask's principal axis to the image's horizontal (degrees, 0-90)."""
    ys, xs = np.nonzero(mask)
    c = np.cov(np.stack([xs, -ys]).astype(float))
    ang = 0.5 * np.degrees(np.arctan2(2 * c[0, 1], c[0, 0] - c[1, 1]))
    return abs(ang)


def test_the_legs_move_between_frames_of_a_walking_tripod():
    env = gymnasium.make("HexCPG-v0", render_mode="rgb_array_list", camera="chase", width=240, height=240)
    env.reset(seed=0)
    env.step(tripod_action(env))
    env.render()  # drop the first period's frames (the start)
    env.step(tripod_action(env))
    frames = env.render()
    assert len(frames) == 15  # 0.5 s at 30 frames/s
    assert all(f.shape == (240, 240, 3) and f.dtype == np.uint8 for f in frames)
    masks = [purple(f) for f in frames]
    assert min(m.sum() for m in masks) > 100, [int(m.sum()) for m in masks]
    # The chase camera follows the body, so the body stays where it is on the image while the
    # legs swing: the legs' pixels overlap far less between frames than the body's.
    def iou(a, b):
        return (a & b).sum() / max((a | b).sum(), 1)
    leg_iou = min(iou(masks[0], m) for m in masks[1:])
    bodies = [body_pixels(f, False) for f in frames]
    body_iou = min(iou(bodies[0], m) for m in bodies[1:])
    assert leg_iou < 0.6, leg_iou
    assert body_iou > leg_iou + 0.15, (body_iou, leg_iou)
    # The stance feet (green) change with the gait within the period.
    greens = [((f[..., 1] > 150) & (f[..., 0] < 80) & (f[..., 2] < 120)) for f in frames]
    assert max(abs(int(g.sum()) - int(greens[0].sum())) for g in greens) > 10


def test_a_fall_is_visible_as_the_body_tilt():
    """Random gaits on 0.15 m boxes until one tips the body over (a "tilt" fall); from the side
    the body's long axis is level at the start and steep after the fall, and magenta."""
    env = gymnasium.make("HexCPG-v0", terrain="obstacles", obstacle_height=0.15, density=4.0,
                         render_mode="rgb_array", camera="side", width=320, height=240)
    rng = np.random.default_rng(0)
    for seed in range(40):
        env.reset(seed=seed)
        standing = env.render()
        a = rng.uniform(-1, 1, 18).astype(np.float32)
        info = {}
        for _ in range(40):
            _, _, terminated, _, info = env.step(a)
            if terminated:
                break
        if info.get("fall_cause") == "tilt" and abs(info["pose"]["pitch"]) > 0.8:
            break
    else:
        pytest.fail("no tilt fall found")
    fallen = env.render()
    up = body_pixels(standing, False)
    down = body_pixels(fallen, True)
    assert up.sum() > 300 and down.sum() > 300, (int(up.sum()), int(down.sum()))
    assert not body_pixels(fallen, False).sum() > 0.2 * down.sum()
    assert axis_angle_deg(up) < 10, axis_angle_deg(up)
    assert axis_angle_deg(down) > 25, (axis_angle_deg(down), info["pose"])


@pytest.mark.parametrize("camera", ["chase", "side", "top"])
def test_every_camera_renders_the_robot(camera):
    env = gymnasium.make("HexCPG-v0", task="path", path=1, terrain="course", render_mode="rgb_array",
                         camera=camera, width=200, height=150)
    env.reset(seed=1)
    env.step(tripod_action(env))
    img = env.render()
    assert img.shape == (150, 200, 3) and img.dtype == np.uint8
    assert body_pixels(img, False).sum() > 50
    # The desired path (blue) is on the picture.
    r, g, b = (img[..., k].astype(int) for k in range(3))
    assert ((b > 170) & (r < 90) & (g < 140)).sum() > 20


def test_render_list_holds_the_frames_since_the_last_call_and_reset_starts_a_new_list():
    env = gymnasium.make("HexCPG-v0", render_mode="rgb_array_list", render_fps=10, width=32, height=32)
    assert env.metadata["render_fps"] == 10
    assert env.unwrapped.render() == []  # before reset (the OrderEnforcing wrapper refuses)
    env.reset(seed=0)
    assert len(env.render()) == 1  # the reset frame
    assert env.render() == []
    for _ in range(3):
        env.step(tripod_action(env))
    assert len(env.render()) == 15  # 1.5 s at 10 frames/s
    env.step(tripod_action(env))
    env.reset(seed=1)
    assert len(env.render()) == 1


def test_rgb_array_metadata_is_one_frame_per_step_and_no_render_mode_renders_nothing():
    env = gymnasium.make("HexCPG-v0", render_mode="rgb_array", control_period=0.25)
    assert env.metadata["render_fps"] == 4
    plain = gymnasium.make("HexCPG-v0")
    plain.reset(seed=0)
    assert plain.render() is None


@pytest.mark.parametrize("kwargs, name", [
    (dict(width=8), "width"), (dict(height=5000), "height"), (dict(camera="front"), "camera"),
    (dict(render_fps=0), "render_fps"), (dict(render_fps=float("nan")), "render_fps"),
    (dict(render_mode="human"), "render_mode"),
])
def test_bad_render_arguments_name_the_argument(kwargs, name):
    with pytest.raises(ValueError, match=name):
        hexcpg.HexCPGEnv(**kwargs)


@pytest.mark.parametrize("kwargs, name", [(dict(width=1.5), "width"), (dict(camera=3), "camera")])
def test_render_arguments_of_the_wrong_type_are_type_errors(kwargs, name):
    with pytest.raises(TypeError, match=name):
        hexcpg.HexCPGEnv(**kwargs)


def test_frames_are_the_same_for_the_same_seed():
    def frames():
        env = gymnasium.make("HexCPG-v0", terrain="obstacles", render_mode="rgb_array_list", width=64, height=64)
        env.reset(seed=5)
        env.step(tripod_action(env))
        return np.stack(env.render())
    assert np.array_equal(frames(), frames())


def test_record_video_writes_an_mp4(tmp_path):
    pytest.importorskip("moviepy")
    from gymnasium.wrappers import RecordVideo

    env = RecordVideo(gymnasium.make("HexCPG-v0", render_mode="rgb_array", width=96, height=96, max_episode_steps=4),
                      str(tmp_path), episode_trigger=lambda e: True, disable_logger=True)
    env.reset(seed=0)
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(tripod_action(env))
        done = terminated or truncated
    env.close()
    videos = list(tmp_path.glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000


def test_save_video_takes_the_frame_list(tmp_path):
    pytest.importorskip("moviepy")
    from gymnasium.utils.save_video import save_video

    env = gymnasium.make("HexCPG-v0", render_mode="rgb_array_list", width=96, height=96)
    env.reset(seed=0)
    env.step(tripod_action(env))
    frames = env.render()
    save_video(frames, str(tmp_path), fps=env.metadata["render_fps"], name_prefix="walk")
    assert [p.name for p in tmp_path.glob("*.mp4")]
