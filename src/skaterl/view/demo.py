"""The main job until a trained policy ships: picture the scene, then hold the default pose on
the board for a few seconds and report what the sensors measured."""

from __future__ import annotations

import dataclasses
import math
import pathlib

import mujoco
import numpy as np

from skaterl.view import render
from skaterl.models import scene
from skaterl.specs import skateboard as board


@dataclasses.dataclass(frozen=True)
class StandReport:
    seconds: float
    realtime_factor: float
    pelvis_height_start: float
    pelvis_height_end: float
    pelvis_tilt_max_deg: float
    pelvis_drift_m: float
    deck_drift_m: float
    right_foot_on_deck_fraction: float
    left_foot_on_ground_fraction: float
    mean_left_foot_force_n: float
    mean_right_foot_force_n: float
    max_leg_torque_nm: float
    stood: bool

    def lines(self) -> list[str]:
        return [
            f"simulated {self.seconds:.1f} s at {self.realtime_factor:.0f}× real time",
            f"pelvis height {self.pelvis_height_start:.3f} → {self.pelvis_height_end:.3f} m, "
            f"max tilt {self.pelvis_tilt_max_deg:.2f}°, drift {self.pelvis_drift_m * 1000:.1f} mm",
            f"deck drift {self.deck_drift_m * 1000:.1f} mm; right foot on deck "
            f"{self.right_foot_on_deck_fraction:.0%}, left foot on ground "
            f"{self.left_foot_on_ground_fraction:.0%} of the time",
            f"mean foot forces: left {self.mean_left_foot_force_n:.0f} N, right "
            f"{self.mean_right_foot_force_n:.0f} N (robot weight "
            f"{robot_weight():.0f} N); max leg torque {self.max_leg_torque_nm:.0f} N·m",
            "result: " + ("stood without falling" if self.stood else "FELL"),
        ]


def robot_weight() -> float:
    model = scene.load("skate").model
    return float(model.body_subtreemass[model.body("base_link").id] * -model.opt.gravity[2])


def _in_contact(model, data, geom_a: int, geom_b: int) -> bool:
    return any({c.geom1, c.geom2} == {geom_a, geom_b} for c in data.contact[:data.ncon])


def stand_on_board(seconds: float = 5.0) -> StandReport:
    """Holds the home pose with the leg servos on the skate scene and measures it."""
    import time

    sc = scene.load("skate")
    model = sc.model
    data = scene.home_data(sc)
    base = model.body("base_link").id
    deck = model.body(board.DECK_BODY).id
    right_foot, left_foot = model.geom("right_foot").id, model.geom("left_foot").id
    deck_geom, floor = model.geom(board.DECK_GEOM).id, model.geom("floor").id
    touch = {side: model.sensor(f"{side}_foot_touch").adr[0] for side in ("left", "right")}
    start_base, start_deck = data.xpos[base].copy(), data.xpos[deck].copy()
    height_start = float(data.xpos[base][2])
    steps = int(round(seconds / model.opt.timestep))
    tilt_max = 0.0
    on_deck = on_ground = 0
    forces = np.zeros(2)
    torque_max = 0.0
    wall = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
        up_z = data.xmat[base][8]
        tilt_max = max(tilt_max, math.degrees(math.acos(min(1.0, up_z))))
        on_deck += _in_contact(model, data, right_foot, deck_geom)
        on_ground += _in_contact(model, data, left_foot, floor)
        forces += (data.sensordata[touch["left"]], data.sensordata[touch["right"]])
        torque_max = max(torque_max, float(np.abs(data.actuator_force).max()))
    wall = time.perf_counter() - wall
    height_end = float(data.xpos[base][2])
    return StandReport(
        seconds=seconds, realtime_factor=seconds / wall,
        pelvis_height_start=height_start, pelvis_height_end=height_end,
        pelvis_tilt_max_deg=tilt_max,
        pelvis_drift_m=float(np.linalg.norm(data.xpos[base][:2] - start_base[:2])),
        deck_drift_m=float(np.linalg.norm(data.xpos[deck] - start_deck)),
        right_foot_on_deck_fraction=on_deck / steps, left_foot_on_ground_fraction=on_ground / steps,
        mean_left_foot_force_n=float(forces[0] / steps),
        mean_right_foot_force_n=float(forces[1] / steps),
        max_leg_torque_nm=torque_max, stood=height_end > 0.7 and tilt_max < 30)


def render_scene(path: str | pathlib.Path, scene_name: str = "skate", camera: str | None = None,
                 width: int = 960, height: int = 720) -> pathlib.Path:
    """Writes a PNG of a scene at its home keyframe; `camera` (default: `track`, from
    behind-left, where the scene has a robot; else `side`)."""
    sc = scene.load(scene_name)
    cameras = [sc.model.camera(i).name for i in range(sc.model.ncam)]
    camera = camera or ("track" if "track" in cameras else "side")
    if camera not in cameras:
        raise ValueError(f"unknown camera {camera!r} for scene {scene_name!r}; choose one of "
                         f"{', '.join(cameras)}")
    data = scene.home_data(sc)
    renderer = render.make_renderer(sc.model, width, height)
    return render.write_png(path, render.render_frame(renderer, data, camera))
