"""The one loop (loop.py): whose turn it is, who learns from what, when it evaluates. Both
families run through it (the maze and goal-env tests, benchmarks/run_hashes.py); here its
contract is checked on its own, with sides that record what the loop asks of them."""

from types import SimpleNamespace

from novelty_pursuit.buffers import Episode
from novelty_pursuit.loop import RunCounters, Schedule, run_turns


class RecordingSide:
    def __init__(self, name, clock, log, steps_per_turn=10, ready_after=0):
        self.name, self.clock, self.log = name, clock, log
        self.steps_per_turn, self.ready_after, self.turns = steps_per_turn, ready_after, 0

    def ready(self):
        return self.clock["steps"] >= self.ready_after

    def collect(self):
        self.turns += 1
        self.clock["steps"] += self.steps_per_turn
        batch = (self.name, self.turns)
        return batch, [Episode(self.clock["steps"], 0, float(self.turns), self.steps_per_turn)]

    def learn(self, batch, progress):
        self.log.append((self.name, "learn", batch, progress))

    def learn_from_other(self, batch, progress):
        self.log.append((self.name, "learn_from_other", batch, progress))

    def goal_outcomes(self):
        return None


def _run(ready_after=0, with_pi_e=True, steps=60):
    clock, log = {"steps": 0}, []
    explorer = RecordingSide("pi_g", clock, log, ready_after=ready_after)
    pi_e = RecordingSide("pi_e", clock, log) if with_pi_e else None
    schedule = Schedule(steps, eval_interval=20, eval_episodes=2, final_eval_episodes=5)
    state = RunCounters(schedule)
    run_turns(state, lambda: clock["steps"], explorer, pi_e, schedule,
              lambda episodes: SimpleNamespace(step=clock["steps"], episodes=episodes, returns=[], lengths=[]))
    return state, log


def test_turns_alternate_explorer_first_and_each_side_learns_from_the_others_turn():
    state, log = _run()
    acting = [entry[2][0] for entry in log if entry[1] == "learn"]
    assert acting == ["pi_g", "pi_e"] * 3  # half of the interactions each (A.5)
    for own, other in zip(log[::2], log[1::2]):  # every turn: its side learns, then the other side from it
        assert own[1] == "learn" and other[1] == "learn_from_other"
        assert own[2] == other[2] and own[0] != other[0] and own[0] == own[2][0]
    assert [entry[3] for entry in log[::2]] == [1 / 6, 2 / 6, 3 / 6, 4 / 6, 5 / 6, 1.0]  # after the turn's steps
    # the reported policy is pi_e: only its own episodes are the run's
    assert [e.episode_return for e in state.episodes] == [1.0, 2.0, 3.0]


def test_pi_e_takes_the_explorers_turns_until_it_is_ready():
    _, log = _run(ready_after=30)
    acting = [entry[2][0] for entry in log if entry[1] == "learn"]
    # the explorer's turns 0 and 2 come before step 30: pi_e takes them
    assert acting == ["pi_e", "pi_e", "pi_e", "pi_e", "pi_g", "pi_e"]


def test_an_explorer_alone_takes_every_turn_and_reports_its_own_episodes():
    state, log = _run(with_pi_e=False, steps=30)
    assert [(entry[0], entry[1]) for entry in log] == [("pi_g", "learn")] * 3
    assert len(state.episodes) == 3


def test_evaluations_at_the_start_at_each_interval_and_a_final_one():
    state, _ = _run()
    assert [(e.step, e.episodes) for e in state.evaluations] == [(0, 2), (20, 2), (40, 2), (60, 5)]
