"""skaterl: REEM-C push-skateboarding with massively parallel RL (MuJoCo, JAX, Brax PPO).

Importing skaterl loads nothing heavy and sets nothing: the OpenGL backend for rendering is
chosen when rendering starts (`skaterl.view.render.gl_backend`), honouring MUJOCO_GL."""

__version__ = "0.1.0"

# Evaluation defaults shared by the CLI (which must not import numpy), `skaterl.eval` and
# `skaterl.deploy`: the commanded speeds (m/s) and the conditions eval can set.
EVAL_SPEEDS = (0.2, 0.4, 0.6, 0.8, 1.0)
EVAL_CONDITIONS = ("friction", "grip", "rolling", "board_mass", "truck_stiffness",
                   "stiff_trucks", "shove", "assist", "turn", "push_only")
