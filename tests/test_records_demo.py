"""Per-episode records, the outcome table, the demo command, frames and GIFs."""
from __future__ import annotations


import numpy as np
import pandas as pd
import pytest
from PIL import Image

from arena.records import outcome_table, read_records, write_records


def test_records_append_and_read_back(tmp_path):
    write_records([{"policy": "a", "outcome": "success", "dt": 1.0}], tmp_path)
    write_records([{"policy": "b", "outcome": "collision", "dt": 0.0}], tmp_path)
    frame = read_records(tmp_path)
    assert sorted(frame["policy"]) == ["a", "b"]
    assert not list(tmp_path.glob(".*"))  # no temporary files left


def test_read_records_of_an_empty_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match="no record files"):
        read_records(tmp_path)


def test_outcome_table_on_synthetic_records():
    records = pd.DataFrame({"policy": ["p"] * 4, "outcome": ["success", "collision", "near_miss", "success"],
                            "dt": [1.0, 0.0, 0.5, 1.0], "seed": [0, 0, 1, 1], "split": ["test"] * 4})
    row = outcome_table(records).iloc[0]
    assert row["drives"] == 4 and row["episodes"] == 2 and row["split"] == "test"
    assert row["success_low"] < 0.5 < row["success_high"] and row["timeout_low"] == 0.0 < row["timeout_high"]
    assert row["success_rate"] == 0.5 and row["collision_rate"] == 0.25 and row["timeout_rate"] == 0.0
    assert row["mean_dt"] == pytest.approx(0.625)


def test_demo_writes_records_and_config(tmp_path, capsys):
    from egos.demo import main

    run_dir = main(["--episodes", "3", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert "Per-episode records:" in out and str((run_dir / "records").resolve()) in out
    records = read_records(run_dir / "records")
    assert len(records) == 2 * 3 * 2  # two policies, three episodes, two egos
    assert set(records["outcome"]) <= {"success", "near_miss", "collision", "timeout"}
    assert (run_dir / "config.json").exists()
    # paired comparison: both policies drove the same seeds
    assert set(records[records.policy == "keep_speed"].seed) == set(records[records.policy == "random"].seed)


def test_keep_speed_ego_crashes_in_a_sizeable_share(make_env):
    """The default demand must give a blind ego something to learn: it crashes often, SUMO's drivers never jam."""
    env = make_env()
    outcomes = []
    for seed in range(30):
        env.reset(seed=seed)
        while env.agents:
            _, _, terminations, truncations, infos = env.step({a: 1 for a in env.agents})
            outcomes += [infos[a]["outcome"] for a in infos if terminations[a] or truncations[a]]
    collision_share = outcomes.count("collision") / len(outcomes)
    assert collision_share >= 0.2, collision_share
    assert outcomes.count("timeout") == 0


def test_rgb_frame_shows_the_egos(make_env):
    env = make_env(render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (800, 800, 3) and frame.dtype == np.uint8
    ego_blue = np.all(frame == (30, 100, 255), axis=-1)
    assert ego_blue.sum() > 10


def test_gif_command_writes_an_animation(tmp_path):
    from arena.gif import main

    out = main(["--out", str(tmp_path / "episode.gif"), "--seed", "1"])
    with Image.open(out) as gif:
        assert gif.n_frames > 5


def test_default_demand_never_jams_sumos_drivers(make_env):
    """Honest vehicles wait at most an ordinary minor-road wait (10.2 s was the worst of 100 episodes)."""
    env = make_env()
    worst = [0.0]

    def watch(e):
        ids, _ = e.vehicle_states()
        for vid in ids:
            if e.role_of(vid) == "honest":
                worst[0] = max(worst[0], e.sim.sumo.vehicle.getAccumulatedWaitingTime(vid))

    env.add_step_listener(watch)
    for seed in range(20):
        env.reset(seed=seed)
        while env.agents:
            env.step({a: 1 for a in env.agents})
    assert worst[0] < 30.0, f"an honest vehicle waited {worst[0]} s"


def test_first_difference_compares_values_not_dtypes_in_seed_and_agent_order():
    import pandas as pd

    from arena.records import first_difference

    a = pd.DataFrame({"seed": [2, 1, 1], "agent": ["ego_0", "ego_1", "ego_0"], "dt": [0.5, 1.0, 0.0],
                      "collision_partner": [None, None, None]})
    b = a.iloc[::-1].astype({"dt": "float32"}).reset_index(drop=True)  # other order and dtype, same values
    columns = ["seed", "agent", "dt", "collision_partner"]
    assert first_difference(a, b, columns) is None
    b.loc[b.seed == 2, "dt"] = 0.25  # the last drive in (seed, agent) order
    assert first_difference(a, b, columns) == 2
    assert first_difference(a, a[a.seed == 1], columns) == 2  # a beginning of the other: the shorter's length
