"""`skaterl` command line: parses arguments and calls the library, nothing more."""

from __future__ import annotations

import argparse
import math
import os
import pathlib
import sys

import skaterl
from skaterl.tasks import TASKS

# The parser must not import MuJoCo, JAX or Brax (`--help` in well under a second), so it names
# these here; tests/test_cli.py checks them against skaterl.models.scene.SCENES,
# skaterl.sim.BACKENDS, skaterl.train.PRESETS and skaterl.eval.course.COURSES.
SCENES = ("stand", "skate", "board")
BACKENDS = ("cpu", "mjx", "warp")
PRESETS = ("paper", "cpu", "smoke")
COURSES = ("figure8", "slalom")        # skaterl.eval.course.COURSES
SPEEDS = list(skaterl.EVAL_SPEEDS)


def _number(cast, low: float, *, above: bool = False, unit: str = ""):
    """An argparse type: `cast(text)`, finite and ≥ `low` (> `low` with `above`)."""
    kind = "an integer" if cast is int else "a number"
    bound = f"{'>' if above else '≥'} {low:g}{unit}" if math.isfinite(low) else "finite"

    def parse(text: str):
        try:
            value = cast(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {kind} (allowed: {bound})") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{text} is not allowed: must be a finite number")
        if value < low or (above and value == low):
            raise argparse.ArgumentTypeError(f"{text} is not allowed: must be {bound}")
        return value
    parse.__name__ = "integer" if cast is int else "number"
    return parse


class _Parser(argparse.ArgumentParser):
    """Argument errors in one line (the value and what is allowed), then exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


COUNT = _number(int, 1)                        # episodes, batch sizes, iterations, pixels …
INDEX = _number(int, 0)                        # seeds, process ids
POSITIVE = _number(float, 0, above=True)
SECONDS = _number(float, 0, above=True, unit=" s")
SPEED = _number(float, -math.inf)           # finite; each policy's own range is checked too
FACTOR = _number(float, 0, above=True, unit=" (× nominal)")


def _check_policy_args(policy, speeds=(), seconds=None) -> None:
    """Speeds in the policy's trained command range, episodes at least one control step."""
    from skaterl.view.play import check_command
    for speed in speeds:
        check_command(policy.meta, speed)
    check_command(policy.meta, None, seconds)


def _demo(args) -> int:
    from skaterl.view import render
    print("skaterl: REEM-C on a skateboard (right foot on the deck, left foot on the ground)")
    try:
        render.gl_backend()                  # before mujoco loads
        picture = True
    except render.RenderError as err:
        print(f"skipped the picture: {err}")
        picture = False
        _import_mujoco_without_gl()
    from skaterl.view import demo
    if picture:
        print(f"wrote {demo.render_scene(pathlib.Path(args.out) / 'skate_scene.png')}")
    report = demo.stand_on_board(args.seconds)
    print("\n".join(report.lines()))
    return 0 if report.stood else 1


def _render_scene(args) -> int:
    from skaterl.view import render
    render.gl_backend()              # before mujoco loads
    from skaterl.view import demo
    print(f"wrote {demo.render_scene(args.out, args.scene, args.camera, args.width, args.height)}")
    return 0


def _bench(args) -> int:
    from skaterl.perf import backends
    print(backends.HEADER)
    result = backends.run(scene_name=args.scene, backends=args.backends,
                          batch_sizes=tuple(args.batch), control_steps=args.steps,
                          nthread=args.threads, out=args.out, xml=args.xml,
                          baseline=args.baseline)
    print()
    print(backends.format_table(result))
    print(f"\nwrote {args.out}")
    return 0


def _bench_train(args) -> int:
    from skaterl.perf import training
    result = training.run(args.task, args.preset, args.iterations, args.set, args.out)
    print(training.format_result(result))
    print(f"wrote {args.out}")
    return 0


def _export_mjcf(args) -> int:
    from skaterl.models import scene
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name in scene.SCENES:
        for robot in scene.ROBOT_VARIANTS if name != "board" else ("legs",):
            path = out / (f"{name}.xml" if name == "board" else f"{name}_{robot}.xml")
            path.write_text(scene.load(name, robot).xml)
            print(f"wrote {path}")
    return 0


def _train(args) -> int:
    if args.process_id is not None and args.process_id >= (args.num_processes or 1):
        raise ValueError(f"argument --process-id: {args.process_id} is not allowed: must be < "
                         f"--num-processes ({args.num_processes or 1})")
    from skaterl import train
    if args.resume:
        config = train.load_run_config(args.resume)
    else:
        config = train.make_config(args.task, args.preset)
    for key, value in (("backend", args.backend), ("seed", args.seed),
                       ("run.runs_dir", args.runs_dir), ("run.name", args.name),
                       ("distributed.coordinator", args.coordinator),
                       ("distributed.num_processes", args.num_processes),
                       ("distributed.process_id", args.process_id)):
        if value is not None:
            train.apply_override(config, f"{key}={value!r}" if isinstance(value, str)
                                 else f"{key}={value}")
    for assignment in args.set:
        train.apply_override(config, assignment)
    result = train.train(config, run_dir=args.resume, resume=bool(args.resume),
                         progress=not args.no_progress)
    if not result.finished:
        print(f"stopped at iteration {result.iteration}; checkpoint written. Continue with:\n"
              f"  skaterl train --resume {result.run_dir}")
        return 130
    print(f"trained {result.iteration} iterations: {result.run_dir}")
    return 0


def _conditions(args) -> dict:
    return {n: getattr(args, n) for n in skaterl.EVAL_CONDITIONS if getattr(args, n) is not None}


def _eval(args) -> int:
    from pathlib import Path

    from skaterl import tasks
    from skaterl.deploy import policy
    from skaterl.eval import evaluate, plots
    from skaterl.tasks import metrics
    pol = policy.load(args.policy, task=args.task, average_from=args.average_from)
    out = Path(args.out) if args.out else (
        Path(args.policy) / "eval" if args.policy and Path(args.policy, "config.json").is_file()
        else Path("out/eval"))
    if args.course:
        row = evaluate.evaluate_course(pol, args.course, args.course_speed, args.course_radius,
                                       args.episodes, _conditions(args), args.backend,
                                       args.seed, out)
        print(f"{row['course']} at {row['speed_mps']:g} m/s, radius {row['turn_radius_m']:.2f} m "
              f"({row['max_turn_rate_radps']:.2f} rad/s), {row['episodes']} rides of its "
              f"{row['seconds']:.1f} s schedule (the lead-in's end reached after "
              f"{row['lead_in_s']:.1f} s): "
              f"survival {row['survival_rate']:.2f}, cross-track error "
              f"{row['cross_track_error_m']:.2f} m (worst {row['cross_track_max_m']:.2f}), "
              f"completed {row['completed']:.2f} of the path, yaw-rate error "
              f"{row['yaw_rate_error_radps']:.3f} rad/s, deck roll {row['deck_roll_deg']:.1f}°")
        print(f"wrote {out / f'course_{args.course}.json'} and {out / f'course_{args.course}.png'}")
        return 0
    _check_policy_args(pol, args.speeds, args.seconds)
    result = evaluate.evaluate(pol, tuple(args.speeds), args.episodes, args.seconds,
                               _conditions(args), args.backend, args.seed, out)
    task = tasks.task_class(result["task"])
    print(metrics.format_table(task.table_columns, result["rows"]))
    rows = list(result["rows"].values())
    if all("shoves_per_episode" in row for row in rows):
        count = " / ".join(f"{row['shoves_per_episode']:.1f}" for row in rows)
        ridden = " / ".join(f"{row['shoves_ridden_share']:.2f}" for row in rows)
        print(f"shoves: {count} a ride, {ridden} of them ridden out (still up "
              f"{metrics.SHOVE_WINDOW_S:g} s later)")
    if args.policy and Path(args.policy, "metrics.jsonl").is_file():
        plots.training_curves(Path(args.policy, "metrics.jsonl"), out / "training_curves.png",
                              task.key_metrics)
    print(f"wrote {out / 'metrics.json'} and plots in {out}")
    return 0


def _play(args) -> int:
    from skaterl.view import play
    result = play.play(args.policy, args.out, args.speed, args.seconds, args.width, args.height,
                       args.camera, progress=not args.no_progress, course=args.course,
                       radius=args.course_radius)
    falls = (f", {result['falls']} fall(s), the first after {result['first_fall_s']:.1f} s"
             if result["falls"] else ", no fall")
    path = f" and {result['path_plot']}" if "path_plot" in result else ""
    print(f"wrote {result['video']} ({result['seconds']:.1f} s{falls}), {result['strip']}"
          f"{path}")
    return 0


def _view(args) -> int:
    from skaterl.view import play
    play.view(args.policy, args.speed)
    return 0


def _export(args) -> int:
    from pathlib import Path

    from skaterl.deploy import export, policy
    pol = policy.load(args.source, average_from=args.average_from)
    out = Path(args.out) if args.out else Path(args.source) / "policy.onnx"
    export.export(pol, out)
    print(f"wrote {out}, {out.with_suffix('.json')} and {out.parent / 'policy.npz'}")
    return 0


def _deploy_sim(args) -> int:
    import json
    from pathlib import Path

    from skaterl import tasks
    from skaterl.deploy import sim2sim
    from skaterl.tasks import metrics
    _check_policy_args(sim2sim.load_any(args.policy), args.speeds, args.seconds)
    result = sim2sim.deploy_sim(args.policy, tuple(args.speeds), args.seconds, args.sim_dt,
                               args.episodes, args.seed)
    print(f"plain MuJoCo, physics {1 / args.sim_dt:.0f} Hz, control "
          f"{1 / result['ctrl_dt']:.0f} Hz, {args.episodes} × {args.seconds:.0f} s per speed")
    print(metrics.format_table(tasks.task_class(result["task"]).table_columns, result["rows"]))
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(result, indent=1))
        print(f"wrote {args.out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="skaterl", description=__doc__)
    parser.add_argument("--version", action="version", version=skaterl.__version__)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("demo", help="render the skate scene and stand on the board, measured")
    p.add_argument("--seconds", type=SECONDS, default=5.0)
    p.add_argument("--out", default="out", help="folder for the picture")
    p.set_defaults(run=_demo)

    p = sub.add_parser("render-scene", help="write a PNG of a scene (headless)")
    p.add_argument("--scene", default="skate", choices=SCENES)
    p.add_argument("--camera", default=None,
                   help="track (from behind-left; the default with a robot) or side")
    p.add_argument("--width", type=COUNT, default=960)
    p.add_argument("--height", type=COUNT, default=720)
    p.add_argument("--out", default="out/scene.png")
    p.set_defaults(run=_render_scene)

    p = sub.add_parser("bench", help="physics throughput of each backend vs the rollout ceiling")
    p.add_argument("--scene", default="skate", choices=SCENES[:2])
    p.add_argument("--backends", nargs="+", choices=BACKENDS, default=None,
                   help="default: every backend available here")
    p.add_argument("--batch", type=COUNT, nargs="+", default=[64, 256, 1024])
    p.add_argument("--steps", type=COUNT, default=10,
                   help="control steps timed per row (at least: small batches time enough "
                        "for 25,000 physics steps)")
    p.add_argument("--threads", type=COUNT, default=None, help="cpu threads (default: all cores)")
    p.add_argument("--xml", default=None, metavar="MJCF",
                   help="bench this MJCF file instead of a scene (e.g. Brax's humanoid.xml)")
    p.add_argument("--baseline", default=None, metavar="MJCF",
                   help="also time this MJCF file, alternating with the scene, and print "
                        "scene/baseline ratios (e.g. bench/models/skate_before_issue13.xml)")
    p.add_argument("--out", default="bench/results.json")
    p.set_defaults(run=_bench)

    p = sub.add_parser("train", help="train a policy with PPO (presets: paper, cpu, smoke)")
    p.add_argument("--task", default="skate", choices=TASKS)
    p.add_argument("--preset", default="cpu", choices=PRESETS)
    p.add_argument("--backend", choices=BACKENDS, default=None, help="default: the preset's")
    p.add_argument("--seed", type=INDEX, default=None)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override any config key, e.g. --set ppo.learning_rate=1e-4")
    p.add_argument("--runs-dir", default=None, help="parent folder of run folders (run.runs_dir)")
    p.add_argument("--name", default=None, help="run folder name (run.name)")
    p.add_argument("--resume", default=None, metavar="RUN", help="continue the run in RUN")
    p.add_argument("--coordinator", default=None, metavar="HOST:PORT",
                   help="multi-host: address of process 0 (jax.distributed)")
    p.add_argument("--num-processes", type=COUNT, default=None)
    p.add_argument("--process-id", type=INDEX, default=None, help="0 … num-processes − 1")
    p.add_argument("--no-progress", action="store_true", help="no progress bar (log only)")
    p.set_defaults(run=_train)

    p = sub.add_parser("eval", help="metrics over a grid of commanded speeds, plots")
    p.add_argument("policy", nargs="?", default=None, metavar="RUN_OR_POLICY",
                   help="run folder or policy folder (default: the shipped policy)")
    p.add_argument("--task", default="skate", choices=TASKS, help="for the shipped policy")
    p.add_argument("--speeds", type=SPEED, nargs="+", default=SPEEDS,
                   help="m/s, within the policy's command range")
    p.add_argument("--episodes", type=COUNT, default=64, help="per speed")
    p.add_argument("--seconds", type=SECONDS, default=20.0)
    p.add_argument("--backend", choices=BACKENDS, default="cpu")
    p.add_argument("--seed", type=INDEX, default=0)
    p.add_argument("--friction", type=POSITIVE, default=None, help="ground μ")
    p.add_argument("--grip", type=POSITIVE, default=None,
                   help="grip-tape μ (MuJoCo takes the larger of it and the sole's, which "
                        "--friction sets)")
    p.add_argument("--rolling", type=FACTOR, default=None,
                   help="× the wheels' rolling resistance")
    p.add_argument("--board-mass", type=FACTOR, default=None, help="× board mass")
    p.add_argument("--truck-stiffness", type=FACTOR, default=None, help="× truck stiffness")
    p.add_argument("--stiff-trucks", type=FACTOR, default=None,
                   help="× truck stiffness and damping (the training curriculum's stiff start)")
    p.add_argument("--shove", type=_number(float, 0, unit=" m/s"), default=None,
                   help="m/s shoves, as often as the policy trained with (shoves.interval)")
    p.add_argument("--assist", type=_number(float, 0), default=None, metavar="SHARE",
                   help="the policy's training assist (env.assist) held at SHARE of its whole")
    p.add_argument("--turn", type=_number(float, -math.inf, unit=" rad/s"), default=None,
                   metavar="RATE", help="rad/s, a joystick's turn held the whole ride (+ left; "
                                        "within the policy's heading.max_yaw_rate)")
    p.add_argument("--push-only", action="store_const", const=True, default=None,
                   help="a glide policy pushing every cycle, its glide never entered (what "
                        "its cost of transport is measured against)")
    p.add_argument("--average-from", type=INDEX, default=None, metavar="ITER",
                   help="a run's policy averaged over its checkpoints from iteration ITER on")
    p.add_argument("--course", choices=COURSES, default=None,
                   help="instead of the speed grid, ride a course a scripted joystick drives "
                        "(--episodes rides; cross-track error, path plot)")
    p.add_argument("--course-speed", type=POSITIVE, default=0.6, help="m/s, for --course")
    p.add_argument("--course-radius", type=POSITIVE, default=2.5,
                   help="m, the course's turns (figure8's loops, slalom's tightest)")
    p.add_argument("--out", default=None, help="default: RUN/eval or out/eval")
    p.set_defaults(run=_eval)

    p = sub.add_parser("play", help="render an mp4 and an 8-frame strip of a policy")
    p.add_argument("policy", nargs="?", default=None, metavar="RUN_OR_POLICY",
                   help="run folder, policy folder or policy.onnx (default: shipped policy)")
    p.add_argument("--speed", type=SPEED, default=0.8,
                   help="commanded deck speed, m/s, within the policy's command range")
    p.add_argument("--seconds", type=SECONDS, default=10.0)
    p.add_argument("--camera", default="follow",
                   help="follow (behind-left, tracking), follow-side (tracking from the "
                        "right), or the scene's side or track")
    p.add_argument("--width", type=COUNT, default=640)
    p.add_argument("--height", type=COUNT, default=480)
    p.add_argument("--out", default="out/play",
                   help="folder; an existing video is kept and the new one gets a -2, -3 … name")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--course", choices=COURSES, default=None,
                   help="ride a course at --speed (its whole length; --seconds unused) and "
                        "plot the deck's path over it")
    p.add_argument("--course-radius", type=POSITIVE, default=2.5, help="m, for --course")
    p.set_defaults(run=_play)

    p = sub.add_parser("view", help="watch a policy in mujoco.viewer (needs a display)")
    p.add_argument("policy", nargs="?", default=None, metavar="RUN_OR_POLICY")
    p.add_argument("--speed", type=SPEED, default=0.8, help="commanded deck speed, m/s")
    p.set_defaults(run=_view)

    p = sub.add_parser("export", help="write policy.onnx (+ .json sidecar, policy.npz)")
    p.add_argument("source", metavar="RUN", help="run folder (or policy folder)")
    p.add_argument("--average-from", type=INDEX, default=None, metavar="ITER",
                   help="a run's policy averaged over its checkpoints from iteration ITER on")
    p.add_argument("--out", default=None, help="default: RUN/policy.onnx")
    p.set_defaults(run=_export)

    p = sub.add_parser("deploy-sim", help="run a policy.onnx in plain MuJoCo (no JAX)")
    p.add_argument("policy", metavar="POLICY", help="policy.onnx (or a policy folder)")
    p.add_argument("--speeds", type=SPEED, nargs="+", default=SPEEDS)
    p.add_argument("--seconds", type=SECONDS, default=20.0)
    p.add_argument("--sim-dt", type=SECONDS, default=0.001,
                   help="physics step (s), dividing the control step")
    p.add_argument("--episodes", type=COUNT, default=1,
                   help="per speed; more than one start from seeded joint noise and phase")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default=None, help="metrics JSON")
    p.set_defaults(run=_deploy_sim)

    p = sub.add_parser("bench-train", help="PPO env steps/s vs physics alone, with a profile")
    p.add_argument("--task", default="skate", choices=TASKS)
    p.add_argument("--preset", default="cpu", choices=PRESETS)
    p.add_argument("--iterations", type=COUNT, default=3, help="PPO iterations timed")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--out", default="bench/train_throughput.json")
    p.set_defaults(run=_bench_train)

    p = sub.add_parser("export-mjcf", help="write every scene as an MJCF file")
    p.add_argument("--out", default="out/mjcf")
    p.set_defaults(run=_export_mjcf)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if args.run not in (_play, _render_scene, _demo, _view):
            _import_mujoco_without_gl()
        return args.run(args)
    except (ValueError, RuntimeError, OSError) as err:
        print(f"skaterl {args.command}: error: {_one_line(err)}", file=sys.stderr)
        return 2


def _import_mujoco_without_gl() -> None:
    """A command that does not render loads no OpenGL: MuJoCo is imported with MUJOCO_GL=disable
    (then the user's value is put back), so a missing or broken GL library cannot stop it."""
    if "mujoco" in sys.modules:
        return
    user = os.environ.get("MUJOCO_GL")
    os.environ["MUJOCO_GL"] = "disable"
    try:
        import mujoco  # noqa: F401
    finally:
        if user is None:
            del os.environ["MUJOCO_GL"]
        else:
            os.environ["MUJOCO_GL"] = user


def _one_line(err: Exception) -> str:
    return " ".join(str(err).split())


if __name__ == "__main__":
    sys.exit(main())
