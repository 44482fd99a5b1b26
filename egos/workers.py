"""Worker processes that drive a shared-policy PPO learner's rollouts, each with its own SUMO.

On this 2-core machine a learner in one process leaves a core idle while it drives: SUMO, the
env's Python and the actor's forward passes all run on one. :class:`RolloutWorkers` starts
``count`` spawned processes (a fork would copy this process's SUMO connection), each owning an
env built from the learner's ``EnvConfig``, a copy of the policy and an
``egos.marl.ColumnCollector`` whose episodes carry over from one rollout to the next, as the
in-process collector's do. For each rollout the learner sends every worker the policy's current
weights (numpy arrays: a torch tensor sent to a process would share memory with the live
parameters) and each worker fills its own columns with ``n_steps / count`` real transitions per
agent, so a rollout holds as many transitions per agent as in one process and the update's
batches are the same size. The columns come back in worker order: for a given seed and worker
count the run repeats bit for bit; another count drives other episodes (each worker draws its
episode seeds and its action samples from its own stream, ``worker_seed``).

With a cloning ``teacher`` (``learner.cloning.teacher``), each worker also labels every state of
its columns with its own copy of that teacher while the learner waits for the slowest worker,
instead of the learner labelling the whole rollout after it: the same labels (the teacher is a
function of the float32 observation the buffer holds), computed on the workers' cores.

The league drives its phases on Ray actors instead (``league.rollouts``), which survive a killed
worker; these are plain processes for a single training run: a worker that fails raises its
error here, and the learner stops.
"""
from __future__ import annotations

import multiprocessing
import traceback

import numpy as np
import torch as th

from egos.learner import teacher_labels
from egos.threads import one_thread_per_worker


def policy_recipe(policy) -> tuple[type, dict]:
    """The policy's class and constructor arguments, from which a process builds a copy (SB3's own
    save recipe, plus ``share_features_extractor``, which SB3 leaves out: without it a policy with
    two encoders would come back with one)."""
    arguments = policy._get_constructor_parameters()
    if hasattr(policy, "share_features_extractor"):
        arguments["share_features_extractor"] = policy.share_features_extractor
    return type(policy), arguments


def policy_weights(policy) -> dict[str, np.ndarray]:
    """The policy's parameters as numpy copies, to send to another process."""
    return {k: v.detach().cpu().numpy().copy() for k, v in policy.state_dict().items()}


def worker_seed(seed: int, index: int) -> int:
    """Worker ``index``'s seed for its episodes and action samples, from the learner's ``seed``."""
    return int(np.random.default_rng([seed, index]).integers(0, 2**31 - 1))


def collect_fragment(collector, policy, n_steps: int, gamma: float, reward_scale: float):
    """One rollout fragment in a worker: ``collector``'s columns and tails with ``policy`` (its
    weights already loaded), and the episodes it finished, with the values and log-probabilities
    as plain floats (what travels back to the learner)."""
    columns, tails = collector.collect(policy, n_steps, gamma, "cpu", reward_scale=reward_scale)
    infos = list(collector.ep_info_buffer)
    collector.ep_info_buffer.clear()
    plain = [[(o, a, r, s, float(v), float(lp)) for o, a, r, s, v, lp in column] for column in columns]
    return plain, tails, infos


class RolloutWorkers:
    """``count`` processes driving rollout fragments for one learner (see the module docstring).

    Args:
        count: worker processes (at least 1).
        env_config: the learner's ``arena.config.EnvConfig``; each worker builds its own env from it.
        policy: the learner's SB3 actor-critic policy (its architecture; weights go with each rollout).
        seed: the learner's seed; worker ``k`` uses ``worker_seed(seed, k)``.
        teacher: an ego policy name (``egos.policies``) that labels every state of every column
            (:attr:`labels` after each :meth:`collect`); None: no labels.

    Use it as a context manager, or call :meth:`close`.
    """

    def __init__(self, count: int, env_config, policy, *, seed: int, teacher: str | None = None) -> None:
        if count < 1:
            raise ValueError(f"RolloutWorkers: count must be at least 1, got {count}")
        context = multiprocessing.get_context("spawn")
        recipe = policy_recipe(policy)
        self.labels: np.ndarray | None = None
        """After :meth:`collect` with a teacher: its action for every state, shaped (n_steps, columns)
        like the rollout buffer's observations (columns in worker order); otherwise None."""
        self._connections, self._processes = [], []
        for index in range(count):
            mine, theirs = context.Pipe()
            process = context.Process(target=_serve, args=(theirs, env_config, recipe, worker_seed(seed, index), teacher),
                                      daemon=True, name=f"rollout-worker-{index}")
            process.start()
            theirs.close()
            self._connections.append(mine)
            self._processes.append(process)

    def __len__(self) -> int:
        return len(self._processes)

    def __enter__(self) -> "RolloutWorkers":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def collect(self, policy, n_steps: int, gamma: float, reward_scale: float):
        """Every worker's fragment of ``n_steps`` transitions per agent with ``policy``'s current
        weights, in worker order: each (columns, tails, finished episodes' infos), as
        ``egos.marl.SharedPPO.take_fragments`` joins them."""
        weights = policy_weights(policy)
        for index, connection in enumerate(self._connections):
            try:
                connection.send(("collect", weights, n_steps, gamma, reward_scale))
            except (BrokenPipeError, OSError):
                raise self._died(index) from None
        fragments, labels = [], []
        for index, connection in enumerate(self._connections):
            try:
                kind, *reply = connection.recv()
            except (EOFError, OSError):
                raise self._died(index) from None
            if kind == "error":
                raise RuntimeError(f"rollout worker {index} failed:\n{reply[0]}")
            *fragment, fragment_labels = reply
            fragments.append(tuple(fragment))
            labels.append(fragment_labels)
        self.labels = None if labels[0] is None else np.concatenate(labels, axis=1)
        return fragments

    def _died(self, index: int) -> RuntimeError:
        self._processes[index].join(timeout=5)
        return RuntimeError(f"rollout worker {index} died (exit code {self._processes[index].exitcode})")

    def close(self) -> None:
        for connection in self._connections:
            try:
                connection.send(("close",))
            except (BrokenPipeError, OSError):
                pass
        for process in self._processes:
            process.join(timeout=10)
            if process.is_alive():
                process.terminate()
                process.join()
        for connection in self._connections:
            connection.close()
        self._connections, self._processes = [], []


def label_columns(teacher, columns) -> np.ndarray:
    """``teacher``'s action for every state of ``columns`` (as :func:`collect_fragment` returns them),
    shaped (positions, columns), from the float32 observations a rollout buffer stores."""
    states = np.stack([np.stack([row[0] for row in column]) for column in columns], axis=1).astype(np.float32)
    return teacher_labels(teacher, states.reshape(-1, states.shape[-1])).reshape(states.shape[:2])


def _serve(connection, env_config, recipe, seed: int, teacher_name: str | None) -> None:
    """A worker's life: build the env, the policy, the collector and the teacher once, then serve fragments."""
    env = None
    try:
        import arena
        from egos.marl import ColumnCollector
        from egos.policies import make_policy

        one_thread_per_worker()  # one core per worker: SUMO and a small forward pass
        env = arena.parallel_env(config=env_config)
        policy_class, arguments = recipe
        policy = policy_class(**arguments)
        policy.set_training_mode(False)
        th.manual_seed(seed)  # its action samples (egos.inference.Sampler draws from torch's generator)
        collector = ColumnCollector(env, seed)
        # as egos.train.make_teacher builds the learner's own teacher
        teacher = None if teacher_name is None else make_policy(teacher_name, env, np.random.default_rng(0))
        while True:
            message = connection.recv()
            if message[0] == "close":
                return
            _, weights, n_steps, gamma, reward_scale = message
            policy.load_state_dict({k: th.from_numpy(v) for k, v in weights.items()})
            fragment = collect_fragment(collector, policy, n_steps, gamma, reward_scale)
            labels = None if teacher is None else label_columns(teacher, fragment[0])
            connection.send(("ok", *fragment, labels))
    except (EOFError, KeyboardInterrupt):
        return
    except Exception:  # the learner raises it, with this worker's traceback
        try:
            connection.send(("error", traceback.format_exc()))
        except (BrokenPipeError, OSError):
            pass
    finally:
        if env is not None:
            env.close()
