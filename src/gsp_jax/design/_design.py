"""Gradient-based design: an optax loop over layouts, several starts side by side, on the
objective of [`design_objective`][gsp_jax.design_objective]."""

from dataclasses import dataclass
from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax
from tqdm import tqdm

from .._checks import check_count
from ..platform._platform import Platform
from ._layouts import Layout, layout_platform, scale_lengths
from ._objective import DesignObjective, DesignProblem, split_objective
from ._terms import DesignTerms, terms_from_numbers


@dataclass(frozen=True)
class Optimiser:
    """The optax update: global-norm gradient clipping, then Adam with a cosine-decayed
    learning rate; non-finite updates are skipped (``optax.apply_if_finite``).

    [`optimise_design`][gsp_jax.optimise_design] passes these numbers to its compiled step as
    arguments, not as constants: one compiled step serves every learning rate and schedule.

    Attributes:
        learning_rate: initial step, in the layout's units (m, rad).
        steps: length of the schedule.
        final_fraction: learning rate at the end, as a fraction of the first.
        clip_norm: largest global gradient norm let through.
    """

    learning_rate: float = 0.01
    steps: int = 300
    final_fraction: float = 0.05
    clip_norm: float = 1.0

    def __post_init__(self):
        if not self.learning_rate > 0:
            raise ValueError(f"learning_rate: must be > 0, got {self.learning_rate}")
        whole = isinstance(self.steps, int | np.integer) and not isinstance(self.steps, bool)
        if not whole or self.steps < 1:
            raise ValueError(f"steps: a whole number >= 1, got {self.steps}")
        if not 0 <= self.final_fraction <= 1:
            raise ValueError(f"final_fraction: a fraction in [0, 1], got {self.final_fraction}")
        if not self.clip_norm > 0:
            raise ValueError(f"clip_norm: must be > 0, got {self.clip_norm}")

    def transformation(self) -> optax.GradientTransformation:
        return _transformation(*self._numbers())

    def _numbers(self) -> tuple:
        return self.learning_rate, self.steps, self.final_fraction, self.clip_norm


def _transformation(learning_rate, steps, final_fraction, clip_norm):
    """`Optimiser`'s update from numbers that may be traced. The schedule is
    ``optax.cosine_decay_schedule``'s formula, written here because optax checks its length
    in Python, which a traced length cannot pass."""

    def schedule(count):
        count = jnp.minimum(count, steps)
        cosine = 0.5 * (1 + jnp.cos(jnp.pi * count / steps))
        return learning_rate * ((1 - final_fraction) * cosine + final_fraction)

    adam = optax.adam(schedule)
    return optax.apply_if_finite(optax.chain(optax.clip_by_global_norm(clip_norm), adam), 10)


class DesignResult(NamedTuple):
    """Result of [`optimise_design`][gsp_jax.optimise_design].

    Attributes:
        layout: the best final layout (lowest objective over the starts).
        platform: the template with its anchors.
        initial: [`DesignTerms`][gsp_jax.DesignTerms] of each start, leading axis ``(starts,)``.
        final: [`DesignTerms`][gsp_jax.DesignTerms] of ``layout``.
        final_each: [`DesignTerms`][gsp_jax.DesignTerms] of every final layout, leading axis
            ``(starts,)``.
        history: [`DesignTerms`][gsp_jax.DesignTerms] before each step, leading axes ``(steps,
            starts)``.
        start_layouts: the initial layouts, leading axis ``(starts,)``.
        final_layouts: the final layouts, leading axis ``(starts,)``.
        best_start: index of the start that gave ``layout``.
    """

    layout: Layout
    platform: Platform
    initial: DesignTerms
    final: DesignTerms
    final_each: DesignTerms
    history: DesignTerms
    start_layouts: Layout
    final_layouts: Layout
    best_start: int


@partial(jax.jit, static_argnames=("shape", "capacity"))
def run_steps(
    layouts,
    opt_state,
    problem,
    length_scale,
    numbers,
    objective_numbers,
    num_steps,
    *,
    shape,
    capacity,
):
    """``num_steps`` (at most ``capacity``) optimiser steps on a batch of layouts (vmapped),
    under one loop; the layouts' lengths are in units of ``length_scale`` (m). Traced:
    ``num_steps``, ``numbers``, `Optimiser`'s, and ``objective_numbers``, those of the
    objective whose ``shape`` is static (`split_objective`): one program serves every chunk's
    length. Returns the layouts and optimiser state after the steps and the ``capacity`` rows
    of terms, row k at the layouts before step k (rows from ``num_steps`` on are zeros)."""
    update = _transformation(*numbers).update

    def one_step(layout, state):
        def f(lay):
            lay = scale_lengths(lay, length_scale)
            terms = terms_from_numbers(lay, problem, shape, objective_numbers)
            return terms.objective, terms

        (_, terms), grads = jax.value_and_grad(f, has_aux=True)(layout)
        updates, state = update(grads, state, layout)
        return optax.apply_updates(layout, updates), state, terms

    step = jax.jit(jax.vmap(one_step))  # jit: the shapes' trace below is the loop's too
    rows = jax.eval_shape(step, layouts, opt_state)[2]
    history = jax.tree_util.tree_map(lambda t: jnp.zeros((capacity, *t.shape), t.dtype), rows)

    def body(k, carry):
        layouts, opt_state, history = carry
        layouts, opt_state, terms = step(layouts, opt_state)
        history = jax.tree_util.tree_map(
            lambda h, t: jax.lax.dynamic_update_index_in_dim(h, t, k, 0), history, terms
        )
        return layouts, opt_state, history

    return jax.lax.fori_loop(0, num_steps, body, (layouts, opt_state, history))


def _start_layouts(layout: Layout, num_starts: int, perturbation: float, seed: int) -> Layout:
    """Start 0 is ``layout``; the others add Gaussian noise of std ``perturbation`` (in the
    layout's units) to every parameter."""
    leaves, treedef = jax.tree_util.tree_flatten(layout)
    keys = jax.random.split(jax.random.PRNGKey(seed), len(leaves))
    starts = []
    for key, leaf in zip(keys, leaves, strict=True):
        leaf = jnp.asarray(leaf)
        noise = perturbation * jax.random.normal(key, (num_starts, *leaf.shape), leaf.dtype)
        starts.append(leaf[None] + noise.at[0].set(0))
    return jax.tree_util.tree_unflatten(treedef, starts)


def optimise_design(
    problem: DesignProblem,
    layout: Layout,
    objective: DesignObjective = DesignObjective(),
    optimiser: Optimiser = Optimiser(),
    *,
    num_starts: int = 1,
    perturbation: float = 0.05,
    seed: int = 0,
    chunk: int = 25,
    progress: bool = False,
    length_scale: float = 1.0,
) -> DesignResult:
    """Minimise the design objective over a layout's parameters with optax.

    The step (value, gradient, update, for every start at once under ``vmap``) is compiled
    once and run ``chunk`` steps per call in a loop; the progress bar, if asked for, advances
    per chunk. The terms at the start and at the end are the step program's own (its value
    before the first update and before one more, dropped, update). The same ``seed`` gives
    the same result.

    Args:
        problem: from [`design_problem`][gsp_jax.design_problem].
        layout: the starting layout.
        objective: weights and constraints.
        optimiser: learning rate, schedule length (the number of steps) and clipping.
        num_starts: layouts optimised side by side: ``layout`` and ``num_starts - 1``
            perturbed copies of it.
        perturbation: std of the perturbation of the extra starts, in the layout's units.
        length_scale: the unit, m, of the layout's lengths as the optimiser steps them:
            the learning rate and ``perturbation`` are in it for lengths (rad for angles).
            1.0 (default): metres. ``gsp-jax optimise`` passes the starting platform's
            characteristic length, so that its defaults fit a hexapod of any size.
        seed: seeds the perturbations.
        chunk: at most this many steps per call of the compiled step (the last call takes
            what is left; every call runs one program); the history has every step.
        progress: show a tqdm progress bar.
    """
    if num_starts < 1:
        raise ValueError(f"num_starts: must be >= 1, got {num_starts}")
    if not length_scale > 0:
        raise ValueError(f"length_scale: must be > 0 m, got {length_scale}")
    chunk = check_count("chunk", chunk)  # the history's rows: any step count reuses them
    scaled = _start_layouts(scale_lengths(layout, 1 / length_scale), num_starts, perturbation, seed)
    starts = scale_lengths(scaled, length_scale)
    with jax.numpy_dtype_promotion("standard"):
        opt_state = jax.vmap(optimiser.transformation().init)(scaled)
    # The optimiser's numbers in the layouts' dtype (a float64 clip norm would promote a
    # float32 layout's updates).
    dtype = jnp.result_type(*jax.tree_util.tree_leaves(scaled))
    numbers = tuple(jnp.asarray(x, dtype) for x in optimiser._numbers())
    shape, objective_numbers = split_objective(objective)
    step_args = (problem, length_scale, numbers, objective_numbers)

    def run(layouts, opt_state, num):
        # optax's Adam raises a float to an int32 step count, which JAX's strict dtype
        # promotion (if the caller enabled it) rejects: trace the step under the default.
        with jax.numpy_dtype_promotion("standard"):
            layouts, opt_state, terms = run_steps(
                layouts, opt_state, *step_args, np.int32(num), shape=shape, capacity=chunk
            )
        return layouts, opt_state, jax.tree_util.tree_map(lambda x: x[:num], terms)

    layouts, history = scaled, []
    bar = tqdm(total=optimiser.steps, disable=not progress, desc="optimise", unit="step")
    with bar:
        done = 0
        while done < optimiser.steps:
            num = min(chunk, optimiser.steps - done)
            layouts, opt_state, terms = run(layouts, opt_state, num)
            history.append(terms)
            done += num
            bar.update(num)
            bar.set_postfix(
                objective=f"{float(jnp.min(terms.objective[-1])):.4g}",
                condition=f"{float(jnp.min(terms.worst_condition[-1])):.4g}",
            )
    history = jax.tree_util.tree_map(lambda *x: jnp.concatenate(x), *history)
    # The terms at the final layouts: one more step of the same compiled program, its update
    # dropped (a separate evaluation would compile a program of its own).
    final_all = jax.tree_util.tree_map(lambda x: x[0], run(layouts, opt_state, 1)[2])
    initial = jax.tree_util.tree_map(lambda x: x[0], history)
    layouts = scale_lengths(layouts, length_scale)
    best = int(jnp.nanargmin(final_all.objective))
    best_layout = jax.tree_util.tree_map(lambda x: x[best], layouts)
    return DesignResult(
        layout=best_layout,
        platform=layout_platform(best_layout, problem.template, problem.home_z),
        initial=initial,
        final=jax.tree_util.tree_map(lambda x: x[best], final_all),
        final_each=final_all,
        history=history,
        start_layouts=starts,
        final_layouts=layouts,
        best_start=best,
    )
