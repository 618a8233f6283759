"""skaterl: REEM-C push-skateboarding with massively parallel RL (MuJoCo, JAX, Brax PPO).

Importing skaterl loads nothing heavy and sets nothing: the OpenGL backend for rendering is
chosen when rendering starts (`skaterl.render.gl_backend`), honouring MUJOCO_GL."""

__version__ = "0.1.0"
