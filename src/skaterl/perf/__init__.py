"""Throughput: the physics of every backend against the raw rollout ceiling (`backends`,
`skaterl bench`), PPO env steps against the physics alone (`training`, `skaterl bench-train`)."""
