"""Pictures of a trained run: `python -m mjx_quad.analysis.render runs/<folder>`.

The best policy of the run's best seed (highest best evaluation return) walks at each desired
speed (default 1-5 m/s) in the MJX env it was trained on, without early stop, so a fall shows
as one. Native MuJoCo then draws the recorded poses offscreen (`MUJOCO_GL`, which `mjx_quad`
sets to `egl` unless given: a GPU driver's EGL, or Mesa's software EGL on a CPU machine) with a
camera that follows the torso and a brighter headlight (the XML's lamp stays at the start), and
writes to `<folder>/render/` (or `--out`): `gait.gif` (the speeds one after another, a caption
in the window title's place) and `filmstrip.png` (one row per speed, `--frames` poses spread over
the clip). Bad input ends in one sentence and exit code 2.
"""

import argparse
import dataclasses
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from PIL import Image, ImageDraw

from mjx_quad.errors import ConfigError, check_path_kind, error_line
from mjx_quad.run import run_folder
from mjx_quad.sim import robot
from mjx_quad.sim.env import QuadrupedEnv, VelocitySchedule


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    """The run folder and the clip's settings."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run_dir", help="a run folder written by mjx_quad.train")
    p.add_argument("--speeds", default="1,2,3,4,5", help="comma list of v_d (m/s)")
    p.add_argument("--seconds", type=float, default=3.0, help="clip length per speed")
    p.add_argument("--fps", type=int, default=20, help="frames per second of the GIF")
    p.add_argument("--width", type=int, default=320)
    p.add_argument("--height", type=int, default=180)
    p.add_argument("--frames", type=int, default=6, help="poses per row of the filmstrip")
    p.add_argument("--out", default="", help="output folder (default <run_dir>/render)")
    return p.parse_args(argv)


def check_args(args: argparse.Namespace) -> list[float]:
    """The speeds, or a ConfigError naming the bad flag."""
    try:
        speeds = [float(s) for s in args.speeds.split(",") if s.strip()]
    except ValueError:
        raise ConfigError(
            f"--speeds must be a comma list of numbers, got {args.speeds!r}"
        ) from None
    if not speeds or min(speeds) <= 0:
        raise ConfigError("--speeds needs at least one positive speed")
    for name in ("seconds", "fps", "width", "height", "frames"):
        if getattr(args, name) <= 0:
            raise ConfigError(f"--{name} must be positive, got {getattr(args, name)}")
    check_path_kind("", args.run_dir, "run folder")
    if args.out:
        check_path_kind("--out", args.out)
    if not (Path(args.run_dir) / "best_policy").exists():
        raise ConfigError(f"{args.run_dir} holds no best_policy/: is it a finished run folder?")
    return speeds


def best_seed(run_dir: Path) -> int:
    """The seed with the highest best evaluation return (0 where the summary does not say)."""
    summary = run_dir / "summary.json"
    if not summary.exists():
        return 0
    best = json.loads(summary.read_text()).get("best_return_per_seed") or []
    scores = [-np.inf if b is None else b for b in best]
    return int(np.argmax(scores)) if scores else 0


def record_poses(run_dir: Path, speeds: list[float], steps: int) -> np.ndarray:
    """qpos (speeds, steps + 1, nq) of the run's best policy at each constant speed."""
    act, env_config = run_folder.load_policy(run_dir, best_seed(run_dir))
    env = QuadrupedEnv(dataclasses.replace(env_config, early_stop=False))
    keys = jax.random.split(jax.random.PRNGKey(0), len(speeds))
    schedules = jax.vmap(VelocitySchedule.constant)(jnp.asarray(speeds, jnp.float32))
    starts = jax.vmap(lambda k, v: env.reset(k, velocity=v))(keys, schedules)

    def one_step(state, _):
        state = jax.vmap(env.step)(state, act(state.obs))
        return state, state.data.qpos

    _, qpos = jax.jit(lambda s: jax.lax.scan(one_step, s, None, length=steps))(starts)
    return np.concatenate([np.asarray(starts.data.qpos)[None], np.asarray(qpos)], 0).swapaxes(0, 1)


def draw(model: mujoco.MjModel, poses: np.ndarray, width: int, height: int) -> np.ndarray:
    """RGB frames (n, height, width, 3) of `poses` (n, nq), the camera following the torso."""
    data = mujoco.MjData(model)
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    camera.trackbodyid = robot.torso_id(model)
    camera.distance, camera.elevation, camera.azimuth = 1.6, -8.0, 90.0
    model.vis.headlight.ambient[:] = 0.45
    model.vis.headlight.diffuse[:] = 0.6
    with mujoco.Renderer(model, height, width) as renderer:
        frames = []
        for qpos in poses:
            data.qpos[:] = qpos
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera)
            frames.append(renderer.render().copy())
    return np.stack(frames)


def write_gif(frames: list[np.ndarray], captions: list[str], fps: int, path: Path) -> None:
    """An animated GIF of the frames, each with its caption drawn at the top left."""
    images = []
    for frame, caption in zip(frames, captions, strict=True):
        image = Image.fromarray(frame)
        ImageDraw.Draw(image).text((8, 6), caption, fill=(0, 0, 0))
        images.append(image)
    images[0].save(path, save_all=True, append_images=images[1:], duration=1000 // fps, loop=0)


def main(argv: Sequence[str] | None = None) -> int:
    """Render the run; 2 on bad input."""
    args = parse_args(argv)
    try:
        speeds = check_args(args)
        run_dir = Path(args.run_dir)
        cfg = run_folder.read_config(run_dir)
        model = robot.load_model(cfg.physics)
        control_dt = cfg.physics.control_dt
        steps = max(1, round(args.seconds / control_dt))
        poses = record_poses(run_dir, speeds, steps)
        every = max(1, round(1.0 / (args.fps * control_dt)))
        out = Path(args.out) if args.out else run_dir / "render"
        out.mkdir(parents=True, exist_ok=True)
    except (ConfigError, OSError) as err:
        print(error_line(err), file=sys.stderr)
        return 2
    clips, captions, rows = [], [], []
    for v, clip_poses in zip(speeds, poses, strict=True):
        clip = draw(model, clip_poses[::every], args.width, args.height)
        clips += list(clip)
        captions += [
            f"v_d = {v:g} m/s, t = {i * every * control_dt:.2f} s" for i in range(len(clip))
        ]
        picks = np.linspace(0, len(clip) - 1, args.frames).round().astype(int)
        rows.append(np.concatenate(list(clip[picks]), axis=1))
    write_gif(clips, captions, args.fps, out / "gait.gif")
    Image.fromarray(np.concatenate(rows, axis=0)).save(out / "filmstrip.png")
    print(f"{len(clips)} frames at {len(speeds)} speeds -> {out}/gait.gif, {out}/filmstrip.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
