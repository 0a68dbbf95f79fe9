"""Batching, private to the library: many states through one per-state program, with
``jax.vmap``'s contract and faster (the evaluator's choice, blocks and buckets, devices and
processes, and the entrywise evaluator inside it)."""
