"""Towards the robot, without JAX at run time: a trained policy as plain arrays (`policy`), its
ONNX export (`export`) and the sim-to-sim runner in plain MuJoCo (`sim2sim`)."""
