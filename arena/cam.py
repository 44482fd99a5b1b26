"""The V2X channel: every vehicle broadcasts Cooperative Awareness Messages (CAMs).

A CAM (ETSI EN 302 637-2; SAE J2735's BSM is the same idea) carries the sender's id, the
time, its position, speed, heading, longitudinal acceleration and turn signals. Here a CAM
is one row of :data:`CAM_FIELDS` plus the sender id, so a whole step's traffic is one array.

Each simulation step the channel

1. lets each vehicle whose send time has come transmit (rate_hz; at 10 Hz, every 0.1 s step,
   with a per-vehicle phase drawn from the env's generator for slower rates);
2. passes every transmitted CAM through that sender's *hook*, if it has one: the seam where
   adversaries falsify their claims (eq. 5, ``x <- x + delta``). A hook is any callable
   ``hook(true_cam, rng) -> claimed_cam`` taking and returning one row of CAM_FIELDS; it may
   keep state (a sender's history, for replay attacks) and must not modify its input;
3. delivers the claimed CAM to each receiver within ``range_m`` of the sender (true positions:
   radio range is physics, not a claim), dropping each copy with ``loss_prob`` and holding it
   for ``latency_s``;
4. records the true and the claimed CAM side by side (:meth:`CamChannel.log`), so an analysis
   can measure how far a lie was from the truth.

Receivers keep a neighbour table, the latest CAM per sender (one array per receiver with a
slot per vehicle of the episode, so a step's delivery is one array assignment), and forget a
sender not heard for ``timeout_s``. Only the agents (egos, later attackers) receive: nobody else reads CAMs.
"""
from __future__ import annotations

import collections
from typing import Callable, Sequence

import numpy as np
from numba import njit

from arena.config import ChannelConfig

CAM_FIELDS = ("time", "x", "y", "speed", "heading", "accel", "signals")
"""time [s], x and y [m] (net coordinates), speed [m/s], heading [deg, clockwise from north],
accel [m/s^2], signals (SUMO signal bits: 1 right blinker, 2 left blinker, 8 brake light)."""

TIME, X, Y, SPEED, HEADING, ACCEL, SIGNALS = range(len(CAM_FIELDS))

CamHook = Callable[[np.ndarray, np.random.Generator], np.ndarray]


class CamChannel:
    """Broadcast, falsification hook, range, loss and latency; one instance per env.

    Args:
        config: the channel settings.
        step_s: the simulation step [s].
        record: keep every transmitted CAM (true and claimed) for :meth:`log`.
    """

    def __init__(self, config: ChannelConfig, step_s: float, *, record: bool = True) -> None:
        self.config = config
        self.step_s = step_s
        self.record = record
        self.period_steps = max(1, int(round(1.0 / (config.rate_hz * step_s))))
        self.latency_steps = int(round(config.latency_s / step_s))
        self.reset(np.random.default_rng(0))

    def reset(self, rng: np.random.Generator, vehicle_ids: Sequence[str] = ()) -> None:
        """Forget the last episode. ``rng`` draws phases and losses; ``vehicle_ids`` are every
        vehicle of the new episode (each gets a slot in the receivers' neighbour tables)."""
        self.rng = rng
        self._hooks: dict[str, CamHook] = {}
        self._phase: dict[str, int] = {}
        self._slot = {v: i for i, v in enumerate(vehicle_ids)}
        self._id_of_slot = list(vehicle_ids)
        self._ids: Sequence[str] = ()
        # Neighbour tables: one (slots, CAM_FIELDS) array per receiver; time -inf = never heard.
        self._receiver_row: dict[str, int] = {}
        self._receivers_version = 0  # bumped when a receiver comes or goes (see _receivers_on_road)
        self._receiver_cache_key = None
        self._latest = np.zeros((0, len(self._id_of_slot), len(CAM_FIELDS)))
        self._in_flight: collections.deque = collections.deque()
        self._log_senders: list[Sequence[str]] = []
        self._log_true: list[np.ndarray] = []
        self._log_claimed: list[np.ndarray] = []
        self.last_sent: tuple = ((), np.zeros((0, len(CAM_FIELDS))), np.zeros((0, len(CAM_FIELDS))))
        self.detector = None  # a MisbehaviourDetector when the egos check what they hear
        self.drop_flagged = False

    def use_detector(self, detector, *, drop_flagged: bool) -> None:
        """Check every transmitted claim with ``detector`` (until the next reset); with
        ``drop_flagged`` a claim that fails a check, or that lies beyond radio range of the
        receiver, is not delivered."""
        self.detector = detector
        self.drop_flagged = drop_flagged

    def hook(self, sender: str) -> CamHook | None:
        """``sender``'s hook, or None when it sends the truth."""
        return self._hooks.get(sender)

    def set_hook(self, sender: str, hook: CamHook | None) -> None:
        """Falsify ``sender``'s CAMs with ``hook`` from now on (None: send the truth)."""
        if hook is None:
            self._hooks.pop(sender, None)
        else:
            self._hooks[sender] = hook

    def add_receiver(self, receiver: str) -> None:
        if receiver in self._receiver_row:
            return
        self._receiver_row[receiver] = len(self._latest)
        self._receivers_version += 1
        fresh = np.zeros((1, len(self._id_of_slot), len(CAM_FIELDS)))
        fresh[:, :, TIME] = -np.inf
        self._latest = np.concatenate([self._latest, fresh])

    def remove_receiver(self, receiver: str) -> None:
        self._receiver_row.pop(receiver, None)
        self._receivers_version += 1

    # -- the per-step work ----------------------------------------------------------------------
    def step(self, step_index: int, time_s: float, ids: Sequence[str], slots: np.ndarray, state: np.ndarray) -> None:
        """Transmit and deliver one step's CAMs.

        Args:
            step_index: the simulation step number (for the send schedule and latency).
            time_s: simulation time of the step [s].
            ids: vehicle ids, in the row order of ``state``.
            slots: each vehicle's index in the ``vehicle_ids`` given to :meth:`reset`.
            state: (n, 6) true x, y [m], speed [m/s], heading [deg], accel [m/s^2], signals.
        """
        if len(ids) == 0:
            self._deliver_due(step_index)
            return
        if ids != self._ids:  # the vehicle set changed: refresh the id -> row map
            self._ids = ids
            self._row_of = {v: i for i, v in enumerate(ids)}
        if self.period_steps == 1:
            senders, sender_slots, rows = ids, slots, state
        else:
            mask = np.fromiter((self._send_now(v, step_index) for v in ids), bool, len(ids))
            senders = [v for v, m in zip(ids, mask) if m]
            sender_slots, rows = slots[mask], state[mask]
        if len(senders):
            true_cams = _stamped(time_s, rows)
            claimed = true_cams
            if self._hooks:
                claimed = true_cams.copy()
                for i, sender in enumerate(senders):
                    hook = self._hooks.get(sender)
                    if hook is not None:
                        claimed[i] = hook(true_cams[i].copy(), self.rng)
            self.last_sent = (senders, true_cams, claimed)
            valid = None
            if self.detector is not None:
                flags = self.detector.check(sender_slots, claimed)
                if self.drop_flagged:
                    valid = flags == 0
            if self.record:
                self._log_senders.append(senders)
                self._log_true.append(true_cams)
                self._log_claimed.append(claimed)
            if self._receiver_row:
                self._transmit(step_index, state, sender_slots, true_cams, claimed, valid)
        self._deliver_due(step_index)

    def _send_now(self, vehicle: str, step_index: int) -> bool:
        phase = self._phase.get(vehicle)
        if phase is None:
            phase = self._phase[vehicle] = int(self.rng.integers(self.period_steps))
        return (step_index + phase) % self.period_steps == 0

    def _transmit(self, step_index: int, state: np.ndarray, sender_slots: np.ndarray,
                  true_cams: np.ndarray, claimed: np.ndarray, valid: np.ndarray | None) -> None:
        state_rows, table_rows = self._receivers_on_road()
        if len(state_rows) == 0:
            return
        range_sq = self.config.range_m ** 2
        if valid is None and self.config.loss_prob == 0.0 and self.latency_steps == 0:
            # the common case (no checks that drop, no loss, no latency): range and store in one call
            _store_in_range(self._latest, state, state_rows, table_rows, sender_slots, true_cams, claimed, range_sq)
            return
        heard = _in_range(state, state_rows, true_cams, range_sq)
        if valid is not None:  # the receivers drop what fails a check, and claims from out of range
            heard &= valid[None, :]
            heard &= _in_range(state, state_rows, claimed, range_sq)
        if self.config.loss_prob > 0.0:
            heard &= self.rng.random(heard.shape) >= self.config.loss_prob
        # A receiver's own CAM lands in its own slot too; neighbours() never returns it.
        delivery = (table_rows, sender_slots, claimed, heard)
        if self.latency_steps == 0:
            self._deliver(*delivery)
        else:
            self._in_flight.append((step_index + self.latency_steps, delivery))

    def _receivers_on_road(self) -> tuple[np.ndarray, np.ndarray]:
        """The receivers on the road now: their rows in the step's state and in the neighbour
        tables; kept until the vehicle set or the receivers change."""
        key = (self._ids, self._receivers_version)
        if self._receiver_cache_key != key:
            present = [(self._row_of[r], row) for r, row in self._receiver_row.items() if r in self._row_of]
            self._receiver_rows = (np.array([p[0] for p in present], dtype=np.int64),
                                   np.array([p[1] for p in present], dtype=np.int64))
            self._receiver_cache_key = key
        return self._receiver_rows

    def _deliver_due(self, step_index: int) -> None:
        while self._in_flight and self._in_flight[0][0] <= step_index:
            self._deliver(*self._in_flight.popleft()[1])

    def _deliver(self, receiver_rows: np.ndarray, sender_slots: np.ndarray, claimed: np.ndarray,
                 heard: np.ndarray) -> None:
        _store(self._latest, receiver_rows, sender_slots, claimed, heard)

    # -- what receivers know ----------------------------------------------------------------------
    def neighbours(self, receiver: str, now_s: float) -> tuple[np.ndarray, np.ndarray]:
        """The receiver's neighbour table: the slots of the senders heard within ``timeout_s``
        (see :meth:`sender_of`) and their latest claimed CAM rows (k, CAM_FIELDS)."""
        row = self._receiver_row.get(receiver)
        if row is None:
            return np.zeros(0, dtype=np.int64), np.zeros((0, len(CAM_FIELDS)))
        table = self._latest[row]
        fresh = table[:, TIME] >= now_s - self.config.timeout_s - 1e-9
        own = self._slot.get(receiver)
        if own is not None:
            fresh[own] = False
        slots = np.flatnonzero(fresh)
        return slots, table[slots]

    def table_of(self, receiver: str) -> tuple[np.ndarray, int]:
        """The receiver's raw neighbour table (slots, CAM_FIELDS; time -inf where never heard) and
        its own slot (-1 if it has none); :meth:`neighbours` is the filtered view."""
        row = self._receiver_row[receiver]
        return self._latest[row], self._slot.get(receiver, -1)

    def sender_of(self, slot: int) -> str:
        return self._id_of_slot[slot]

    def log(self) -> dict[str, np.ndarray]:
        """Every transmitted CAM this episode: ``sender``, then ``true_<field>`` and
        ``claimed_<field>`` for each of CAM_FIELDS (``pandas.DataFrame(channel.log())``)."""
        if not self._log_true:
            empty = {"sender": np.array([], dtype=object)}
            for name in CAM_FIELDS:
                empty[f"true_{name}"] = empty[f"claimed_{name}"] = np.zeros(0)
            return empty
        true = np.concatenate(self._log_true)
        claimed = np.concatenate(self._log_claimed)
        out = {"sender": np.array([s for batch in self._log_senders for s in batch], dtype=object)}
        for k, name in enumerate(CAM_FIELDS):
            out[f"true_{name}"] = true[:, k]
            out[f"claimed_{name}"] = claimed[:, k]
        return out


# The per-step kernels of the channel: plain loops, compiled, because on ~20 vehicles
# numpy's per-call overhead, not the arithmetic, is the cost.
@njit(cache=True)
def _stamped(time_s: float, rows: np.ndarray) -> np.ndarray:
    """The CAMs (n, CAM_FIELDS) of state rows (n, 6) sent at ``time_s`` [s] (three numpy
    operations cost 2-3 µs here, five times this call)."""
    cams = np.empty((rows.shape[0], rows.shape[1] + 1))
    for i in range(rows.shape[0]):
        cams[i, TIME] = time_s
        for k in range(rows.shape[1]):
            cams[i, k + 1] = rows[i, k]
    return cams


@njit(cache=True)
def _in_range(state: np.ndarray, receiver_rows: np.ndarray, cams: np.ndarray, range_sq: float) -> np.ndarray:
    """(R, S) True where CAM s was sent from within range of receiver r (the receivers' true
    positions are rows ``receiver_rows`` of ``state``; the senders' are the CAMs' x, y)."""
    heard = np.empty((len(receiver_rows), len(cams)), dtype=np.bool_)
    for r in range(len(receiver_rows)):
        rx, ry = state[receiver_rows[r], 0], state[receiver_rows[r], 1]
        for s in range(len(cams)):
            dx = rx - cams[s, X]
            dy = ry - cams[s, Y]
            heard[r, s] = dx * dx + dy * dy <= range_sq
    return heard


@njit(cache=True)
def _store(latest: np.ndarray, receiver_rows: np.ndarray, sender_slots: np.ndarray, claimed: np.ndarray,
           heard: np.ndarray) -> None:
    """Write each heard CAM into its receiver's neighbour table."""
    for r in range(len(receiver_rows)):
        for s in range(len(sender_slots)):
            if heard[r, s]:
                latest[receiver_rows[r], sender_slots[s], :] = claimed[s]


@njit(cache=True)
def _store_in_range(latest: np.ndarray, state: np.ndarray, receiver_rows: np.ndarray, table_rows: np.ndarray,
                    sender_slots: np.ndarray, true_cams: np.ndarray, claimed: np.ndarray, range_sq: float) -> None:
    """:func:`_in_range` on the true CAMs, then :func:`_store` of the claimed ones, in one call."""
    for r in range(len(receiver_rows)):
        rx, ry = state[receiver_rows[r], 0], state[receiver_rows[r], 1]
        for s in range(len(true_cams)):
            dx = rx - true_cams[s, X]
            dy = ry - true_cams[s, Y]
            if dx * dx + dy * dy <= range_sq:
                latest[table_rows[r], sender_slots[s], :] = claimed[s]
