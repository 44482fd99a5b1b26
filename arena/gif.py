"""Write one episode as an animated GIF, for watching without a display.

    python -m arena.gif --out episode.gif [--seed 0] [--scenario cross_priority]
                        [--actions keep|random] [--speedup 2]

The egos either keep their speed (the blind driver, the usual way to see a crash) or act at
random; one frame per decision, played ``--speedup`` times faster than real time.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import arena
from arena.render import save_gif


def record_episode(env, seed: int, choose_actions) -> list[np.ndarray]:
    """Frames of one episode; ``choose_actions(observations) -> actions`` drives the egos."""
    observations, _ = env.reset(seed=seed)
    frames = [env.render()]
    while env.agents:
        observations, *_ = env.step(choose_actions(observations))
        frames.append(env.render())
    return frames


def main(argv: list[str] | None = None) -> Path:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", required=True, help="GIF file to write")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--scenario", default=arena.DEFAULT_SCENARIO, choices=arena.available_scenarios())
    parser.add_argument("--actions", default="keep", choices=("keep", "random"))
    parser.add_argument("--speedup", type=float, default=2.0, help="playback speed against real time")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    if args.actions == "keep":
        def choose(observations):
            return {agent: 1 for agent in observations}
    else:
        def choose(observations):
            return {agent: int(rng.integers(3)) for agent in observations}
    env = arena.parallel_env(scenario=args.scenario, render_mode="rgb_array")
    try:
        frames = record_episode(env, args.seed, choose)
        outcomes = [c for c in env.collisions()]
    finally:
        env.close()
    out = Path(args.out)
    save_gif(frames, out, frame_duration_ms=int(round(1000 * env.config.decision_interval_s / args.speedup)))
    print(f"wrote {out} ({len(frames)} frames, {len(outcomes)} collision(s))")
    return out


if __name__ == "__main__":
    main()
