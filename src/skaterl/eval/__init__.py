"""After training: a policy over a grid of commanded speeds in one batch (`evaluate`), or over
a course a scripted joystick drives (`evaluate.evaluate_course`, `course`), and the plots.
The episode metrics every task's table is built from are `tasks.metrics` (numpy only), which
deploy-sim shares."""
