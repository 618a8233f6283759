"""After training: a policy over a grid of commanded speeds in one batch (`evaluate`), the
episode metrics every task's table is built from (`metrics`, numpy only) and the plots."""
