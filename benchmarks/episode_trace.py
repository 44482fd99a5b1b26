"""A fingerprint of env episodes, to check that a faster env gives the same episodes bit for bit.

    python benchmarks/episode_trace.py record benchmarks/episode_trace_reference.json
    python benchmarks/episode_trace.py compare benchmarks/episode_trace_reference.json

Eight settings (default, both adversary kinds at sigma 0.3, a learned attacker with each action
space, channel loss and latency at 5 Hz, the drop defence with extra observation fields, the
near-miss reward terms), 12 seeded episodes each with seeded random actions; the SHA-256 of every observation,
reward, done flag, info and the channel's CAM log. ``compare`` prints ALL SAME or the settings
that differ (and exits 1). Record only when a change is meant to change episodes, and say so
in its commit.
"""
import sys, hashlib, json, numpy as np, arena
from arena.config import EnvConfig
import dataclasses
def configs():
    yield "default", dict(n_egos=2)
    yield "sigma_ae", dict(n_egos=2, sigma=0.3, adversaries={"mix": {"active_evident": 1.0}})
    yield "sigma_pne", dict(n_egos=2, sigma=0.3, adversaries={"mix": {"passive_non_evident": 1.0}})
    yield "attacker", dict(n_egos=1, attackers={"count": 1, "action": "speed_steps"})
    yield "attacker_arrival", dict(n_egos=1, attackers={"count": 1, "action": "arrival"})
    yield "loss_latency", dict(n_egos=3, channel={"loss_prob": 0.2, "latency_s": 0.2, "rate_hz": 5.0})
    yield "defence", dict(n_egos=2, sigma=0.3, misbehaviour={"defence": "drop"}, observation={"extra_fields": ["heading", "signals", "present"]})
    yield "nearmiss_reward", dict(n_egos=2, reward={"near_miss": -1.0, "near_miss_event": -0.5})
out = {}
for name, kw in configs():
    try:
        env = arena.parallel_env(**kw)
    except Exception as e:
        print("skip", name, e); continue
    h = hashlib.sha256()
    rng = np.random.default_rng(7)
    for seed in range(12):
        obs, infos = env.reset(seed=seed)
        for a in sorted(obs): h.update(obs[a].tobytes())
        while env.agents:
            acts = {a: int(rng.integers(env.action_space(a).n)) for a in env.agents}
            obs, rew, term, trunc, infos = env.step(acts)
            for a in sorted(obs):
                h.update(a.encode()); h.update(obs[a].tobytes()); h.update(np.float64(rew[a]).tobytes())
                h.update(bytes([term[a], trunc[a]])); h.update(json.dumps(infos[a], sort_keys=True, default=str).encode())
        log = env.channel.log() if env.channel.record else {}
        for k in sorted(log):
            if k != "sender": h.update(np.asarray(log[k]).tobytes())
    env.close()
    out[name] = h.hexdigest()
    print(name, out[name][:16], flush=True)
if sys.argv[1] == "record":
    json.dump(out, open(sys.argv[2], "w"), indent=1)
else:
    ref = json.load(open(sys.argv[2]))
    bad = [k for k in ref if out.get(k) != ref[k]]
    print("MISMATCH" if bad else "ALL SAME", bad)
    sys.exit(1 if bad else 0)
