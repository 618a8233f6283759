"""`skaterl play`: an mp4 of a policy skating (or walking) at a chosen speed, filmed by the
camera that follows the robot, and a strip of 8 frames as one PNG (like the paper's
Fig. 2). Runs in plain MuJoCo at the policy's training physics step, headless; after a fall
the next episode starts and filming goes on.
`skaterl view`: the same run in `mujoco.viewer` where a display exists."""

from __future__ import annotations

import os
import time
from pathlib import Path

import imageio.v3 as iio
import numpy as np

from skaterl import deploy, render

FPS = 25
STRIP_FRAMES = 8


def play(source, out_dir: Path, speed: float = 0.8, seconds: float = 10.0, width: int = 640,
         height: int = 480, camera: str = "follow") -> dict:
    """`camera`: "follow" (tracks the robot from its right side) or a camera of the scene."""
    policy = deploy.load_any(source)
    runner = deploy.Runner(policy, sim_dt=policy.meta["sim_dt"], command=(speed, 0.0, 0.0))
    cameras = ["follow"] + [runner.model.camera(i).name for i in range(runner.model.ncam)]
    if camera not in cameras:
        raise ValueError(f"unknown camera {camera!r}; choose one of {', '.join(cameras)}")
    if camera == "follow":
        camera = render.follow_camera(runner.model)
    renderer = render.make_renderer(runner.model, width, height)
    every = max(1, round(1.0 / (FPS * policy.meta["ctrl_dt"])))
    frames = [render.render_frame(renderer, runner.data, camera)]
    falls, first_fall = 0, None
    steps = int(round(seconds / policy.meta["ctrl_dt"]))
    for k in range(1, steps + 1):
        if runner.step()["done"]:              # keep filming: start the next episode
            falls += 1
            first_fall = first_fall or k * policy.meta["ctrl_dt"]
            runner.reset()
        if k % every == 0:
            frames.append(render.render_frame(renderer, runner.data, camera))
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    video = out_dir / f"{policy.meta['task']}_{speed:.1f}mps.mp4"
    iio.imwrite(video, np.stack(frames), fps=FPS, codec="libx264", macro_block_size=8)
    picks = np.linspace(0, len(frames) - 1, STRIP_FRAMES).round().astype(int)
    strip = render.write_png(out_dir / f"{policy.meta['task']}_{speed:.1f}mps_strip.png",
                             np.concatenate([frames[i][::2, ::2] for i in picks], axis=1))
    return {"video": str(video), "strip": str(strip), "frames": len(frames),
            "seconds": steps * policy.meta["ctrl_dt"], "falls": falls, "first_fall_s": first_fall}


def view(source, speed: float = 0.8) -> None:
    """Live `mujoco.viewer`; raises RuntimeError with the reason when there is no display."""
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise RuntimeError("no display here (DISPLAY and WAYLAND_DISPLAY are unset); use "
                           "`skaterl play` to render a video instead")
    import mujoco.viewer
    policy = deploy.load_any(source)
    runner = deploy.Runner(policy, sim_dt=policy.meta["sim_dt"], command=(speed, 0.0, 0.0))
    with mujoco.viewer.launch_passive(runner.model, runner.data) as viewer:
        while viewer.is_running():
            start = time.monotonic()
            if runner.step()["done"]:
                runner.reset()
            viewer.sync()
            time.sleep(max(0.0, policy.meta["ctrl_dt"] - (time.monotonic() - start)))
