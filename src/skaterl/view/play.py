"""`skaterl play`: an mp4 of a policy skating (or walking) at a chosen speed, filmed by a camera
that follows the robot from behind-left (both feet and the board in view), and a strip of 8
frames as one PNG (like the paper's Fig. 2). Runs in plain MuJoCo at the policy's training
physics step, headless; after a fall the next episode starts and filming goes on.
`skaterl view`: the same run in `mujoco.viewer` where a display exists."""

from __future__ import annotations

import os
import time
from pathlib import Path

from skaterl.view import render

FPS = 25
STRIP_FRAMES = 8


def free_stem(out_dir: Path, stem: str, suffixes=(".mp4", "_strip.png")) -> str:
    """`stem`, or `stem-2`, `stem-3` … : the first whose files do not exist yet in `out_dir`."""
    n, name = 1, stem
    while any((out_dir / f"{name}{s}").exists() for s in suffixes):
        n += 1
        name = f"{stem}-{n}"
    return name


def play(source, out_dir: Path, speed: float = 0.8, seconds: float = 10.0, width: int = 640,
         height: int = 480, camera: str = "follow", progress: bool = True,
         course: str | None = None, radius: float = 2.5) -> dict:
    """`camera`: "follow" (tracks the robot from behind-left), "follow-side" (from its right)
    or a camera of the scene. Never overwrites: a taken name gets a `-2`, `-3` … suffix.
    `course` (`eval.course`): the whole course at `speed`, its turns of `radius`, driven by its
    scripted joystick (its clock waiting at the lead-in's end for the deck; a fall starts it
    again), until the first ride is through it, and a plot of that ride's path over it."""
    import numpy as np

    render.gl_backend()                      # fail in one line before simulating anything
    from skaterl.deploy import sim2sim
    from skaterl.eval import course as courses
    policy = sim2sim.load_any(source)
    drive = None
    if course is not None:
        drive = courses.make(course, speed, radius, policy.meta["ctrl_dt"])
        courses.check_turns(drive, policy.meta)
        seconds = drive.longest_steps * drive.dt
    check_command(policy.meta, speed, seconds)
    runner = sim2sim.Runner(policy, sim_dt=policy.meta["sim_dt"], command=(speed, 0.0, 0.0))
    cameras = list(render.CAMERA_VIEWS) + [runner.model.camera(i).name
                                           for i in range(runner.model.ncam)]
    if camera not in cameras:
        raise ValueError(f"unknown camera {camera!r}; choose one of {', '.join(cameras)}")
    view = camera if camera in render.CAMERA_VIEWS else None
    if view:
        camera = render.follow_camera(runner.model, view)
        render.aim(camera, runner.data, view, smoothing=1.0)
    renderer = render.make_renderer(runner.model, width, height)
    ctrl_dt = policy.meta["ctrl_dt"]
    every = max(1, round(1.0 / (FPS * ctrl_dt)))
    steps = int(round(seconds / ctrl_dt))
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=steps // every + 1, unit="frame", desc="rendering", leave=False)

    def film():
        if view:
            render.aim(camera, runner.data, view)
        frames.append(render.render_frame(renderer, runner.data, camera))
        if bar is not None:
            bar.update()

    frames, ride = [], []
    falls, first_fall, at, origin, ridden = 0, None, 0, None, 0
    try:
        film()
        for k in range(1, steps + 1):
            if drive is not None:                  # the joystick's speed and turn this step
                runner.info["command"][0], runner.info["turn_rate"] = drive.command(at)
            record = runner.step()
            if not falls:
                ride.append(record)
            if drive is not None:
                ridden += 1
                origin = origin or (record["deck_x"], record["deck_y"], record["heading"])
                at = int(drive.next_step(at, origin, record["deck_x"], record["deck_y"], ridden))
            if record["done"]:                     # keep filming: start the next episode
                falls += 1
                first_fall = first_fall or k * ctrl_dt
                runner.reset()
                at, origin, ridden = 0, None, 0
            if k % every == 0:
                film()
            if drive is not None and not falls and at == len(drive.speed):
                break                              # the first ride is through the course
    finally:
        if bar is not None:
            bar.close()
        renderer.close()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    name = f"{policy.meta['task']}_{speed:.1f}mps" + (f"_{course}" if course else "")
    stem = free_stem(out_dir, name)
    video = out_dir / f"{stem}.mp4"
    render.write_mp4(video, np.stack(frames), FPS)
    picks = np.linspace(0, len(frames) - 1, STRIP_FRAMES).round().astype(int)
    strip = render.write_png(out_dir / f"{stem}_strip.png",
                             np.concatenate([frames[i][::2, ::2] for i in picks], axis=1))
    result = {"video": str(video), "strip": str(strip), "frames": len(frames),
              "seconds": k * ctrl_dt, "falls": falls, "first_fall_s": first_fall}
    if drive is not None:                          # the first ride's path over the course
        from skaterl.eval import plots
        records = {k: np.array([[r[k] for r in ride]]) for k in ("deck_x", "deck_y",
                                                                 "heading")}
        records["terminated"] = np.array([[float(r["done"]) for r in ride]])
        start = (records["deck_x"][0, 0], records["deck_y"][0, 0])
        path = drive.path(start, float(records["heading"][0, 0]))
        result["path_plot"] = str(plots.course_paths(
            drive, [path], records, np.ones((1, len(ride))), out_dir / f"{stem}_path.png"))
    return result


def check_command(meta: dict, speed: float | None = None, seconds: float | None = None) -> None:
    """ValueError (one line) for a speed outside the policy's trained command range or an
    episode shorter than one control step."""
    low, high = meta["command"]["lin_vel_x"]
    if speed is not None and not low <= speed <= high:
        raise ValueError(f"speed {speed} m/s is outside the {meta['task']} policy's command "
                         f"range: {low}…{high} m/s")
    if seconds is not None and seconds < meta["ctrl_dt"]:
        raise ValueError(f"{seconds} s is shorter than one control step "
                         f"({meta['ctrl_dt']} s)")


def view(source, speed: float = 0.8) -> None:
    """Live `mujoco.viewer`; raises RuntimeError with the reason when there is no display."""
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise RuntimeError("no display here (DISPLAY and WAYLAND_DISPLAY are unset); use "
                           "`skaterl play` to render a video instead")
    import mujoco.viewer

    from skaterl.deploy import sim2sim
    policy = sim2sim.load_any(source)
    check_command(policy.meta, speed)
    runner = sim2sim.Runner(policy, sim_dt=policy.meta["sim_dt"], command=(speed, 0.0, 0.0))
    with mujoco.viewer.launch_passive(runner.model, runner.data) as viewer:
        while viewer.is_running():
            start = time.monotonic()
            if runner.step()["done"]:
                runner.reset()
            viewer.sync()
            time.sleep(max(0.0, policy.meta["ctrl_dt"] - (time.monotonic() - start)))
