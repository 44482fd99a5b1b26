"""The one owner of a SUMO simulation's lifecycle.

:class:`SumoSimulation` starts, restarts and closes SUMO and hands out one handle,
``sim.sumo``, through which every later call goes (the sumo-rl pattern), so that the
in-process ``libsumo`` (default, fast) and the socket ``traci`` client (slower, but it can
drive ``sumo-gui`` for a person with a display) are interchangeable.

Every start sets the options that the physics of this project depends on:

* ``--step-length 0.1``: 0.1 s steps.
* ``--collision.check-junctions true``: SUMO does not look for collisions inside junctions
  unless told to, and junctions are where this project's crashes happen.
* ``--collision.mingap-factor 0``: by default SUMO registers a "collision" as soon as a
  follower's gap drops below its minGap (2.5 m); 0 makes only physical contact count.
* ``--collision.action remove``: both parties leave the simulation at the moment of impact,
  so a wreck neither teleports down the road (SUMO's default) nor drives on as a ghost.
* ``--time-to-teleport -1``: no teleports at all, so no vehicle jumps out of a jam unseen.
* ``--seed``: given by the caller, drawn from the env's seeded generator.
* ``--error-log FILE``: libsumo raises a bare ``TraCIException`` when SUMO refuses a file;
  the reason is only in this log, so :class:`SumoStartError` quotes it.

libsumo runs one simulation per process: a second ``start`` silently drives the same one.
This module therefore keeps the single piece of process-level state it needs, the
simulation that holds libsumo now, and refuses a second one with a clear error.
"""
from __future__ import annotations

import itertools
import math
import os
import tempfile
from pathlib import Path
from typing import Sequence

import numpy as np
from numba import njit

STEP_LENGTH_S = 0.1

BACKENDS = ("libsumo", "traci")

# libsumo is one simulation per process; this is that process-wide fact, not a setting.
_libsumo_holder: "SumoSimulation | None" = None
_traci_labels = itertools.count()


class SumoStartError(RuntimeError):
    """SUMO refused to start; the message names the files and quotes SUMO's own error."""


def sumo_binary(name: str = "sumo") -> str:
    """Path of a SUMO executable from the eclipse-sumo wheel (no system SUMO or SUMO_HOME needed)."""
    import sumo  # the eclipse-sumo wheel

    path = Path(sumo.SUMO_HOME) / "bin" / name
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing: is the eclipse-sumo package installed?")
    return str(path)


class SumoSimulation:
    """Owns one SUMO run at a time: ``start(seed)``, ``restart(seed)``, ``close()``.

    Args:
        net_file: the ``.net.xml`` to load.
        route_files: vehicle types and routes to load (vehicles are added later by the caller).
        backend: ``"libsumo"`` (in-process) or ``"traci"`` (SUMO as a child process).
        gui: with the traci backend, run ``sumo-gui`` instead of ``sumo``.
        extra_args: further SUMO options, appended after the fixed ones.
    """

    def __init__(
        self,
        net_file: str | Path,
        route_files: Sequence[str | Path] = (),
        *,
        backend: str = "libsumo",
        gui: bool = False,
        extra_args: Sequence[str] = (),
    ) -> None:
        if backend not in BACKENDS:
            raise ValueError(f"backend: {backend!r} is not one of {BACKENDS}")
        if gui and backend != "traci":
            raise ValueError("gui: sumo-gui needs backend='traci' (libsumo has no window)")
        self.net_file = Path(net_file)
        self.route_files = tuple(Path(p) for p in route_files)
        self.backend = backend
        self.gui = gui
        self.extra_args = tuple(extra_args)
        self.sumo = None  # the handle: the libsumo module or a traci Connection
        self.step = None  # while running: advance one step, ``step(0.0)`` (SUMO's own step function)
        self.seed: int | None = None
        self._label: str | None = None
        self._error_log = Path(tempfile.gettempdir()) / f"arena-sumo-{os.getpid()}-{id(self)}.log"

    # -- lifecycle ---------------------------------------------------------------------------
    def command(self, seed: int) -> list[str]:
        """The full SUMO command line for ``seed``."""
        binary = sumo_binary("sumo-gui" if self.gui else "sumo")
        args = [
            binary,
            "--net-file", str(self.net_file),
            "--step-length", str(STEP_LENGTH_S),
            "--collision.check-junctions", "true",
            "--collision.mingap-factor", "0",
            "--collision.action", "remove",
            "--time-to-teleport", "-1",
            "--seed", str(int(seed)),
            "--error-log", str(self._error_log),
            "--no-step-log", "true",
            "--no-warnings", "true",
            "--duration-log.disable", "true",
        ]
        if self.route_files:
            args += ["--route-files", ",".join(str(p) for p in self.route_files)]
        return args + list(self.extra_args)

    def start(self, seed: int) -> None:
        """Start SUMO with ``--seed seed``. Raises :class:`SumoStartError` with SUMO's reason."""
        global _libsumo_holder
        if self.sumo is not None:
            raise RuntimeError("SumoSimulation.start: already running; call restart() or close() first")
        for path in (self.net_file, *self.route_files):
            if not path.is_file():
                raise FileNotFoundError(f"SUMO input {path} does not exist")
        if self.backend == "libsumo":
            if _libsumo_holder is not None and _libsumo_holder is not self:
                raise RuntimeError(
                    "libsumo runs one simulation per process and another SumoSimulation holds it "
                    f"(net {_libsumo_holder.net_file}); close() it first, use backend='traci', "
                    "or run the second simulation in its own process"
                )
            import libsumo

            self._error_log.unlink(missing_ok=True)
            try:
                libsumo.start(self.command(seed))
            except Exception as exc:  # libsumo.TraCIException('Process Error') hides the cause
                self._close_quietly(libsumo)
                raise SumoStartError(self._start_error_message(exc)) from None
            _libsumo_holder = self
            self.sumo = libsumo
            from libsumo import _libsumo as flat

            # libsumo.simulationStep wraps this call in two Python frames (and traci's step
            # listeners, which nothing here uses): about 1 µs of every 0.1 s step
            self.step = flat.simulation_step
        else:
            import traci

            self._label = f"arena-{os.getpid()}-{next(_traci_labels)}"
            self._error_log.unlink(missing_ok=True)
            try:
                traci.start(self.command(seed), label=self._label)
            except Exception as exc:  # FatalTraCIError / TraCIException when SUMO exits
                message = self._start_error_message(exc)
                self._reap_child()
                raise SumoStartError(message) from None
            self.sumo = traci.getConnection(self._label)
            self.step = self.sumo.simulationStep
        self.seed = int(seed)

    def restart(self, seed: int) -> None:
        """Close the running simulation (if any) and start a fresh one (a libsumo start costs ~4 ms)."""
        self.close()
        self.start(seed)

    def close(self) -> None:
        """Close SUMO; safe to call twice. With traci the child process is waited for."""
        global _libsumo_holder
        if self.sumo is None:
            return
        handle, self.sumo, self.step = self.sumo, None, None
        self._close_quietly(handle)
        if _libsumo_holder is self:
            _libsumo_holder = None
        self._error_log.unlink(missing_ok=True)

    @property
    def running(self) -> bool:
        return self.sumo is not None

    def __enter__(self) -> "SumoSimulation":
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass

    # -- helpers -------------------------------------------------------------------------------
    @staticmethod
    def _close_quietly(handle) -> None:
        try:
            handle.close()
        except Exception:
            pass

    def _reap_child(self) -> None:
        """End the SUMO child that traci started and then gave up on (found by this instance's
        unique error-log path in its command line), so a failed start leaves no process."""
        import psutil

        for child in psutil.Process().children(recursive=True):
            try:
                if str(self._error_log) in child.cmdline():
                    child.terminate()
                    child.wait(timeout=5)
            except (psutil.NoSuchProcess, psutil.TimeoutExpired):
                pass

    def _start_error_message(self, exc: Exception) -> str:
        log = self._error_log.read_text().strip() if self._error_log.exists() else ""
        self._error_log.unlink(missing_ok=True)
        files = ", ".join(str(p) for p in (self.net_file, *self.route_files))
        return (
            f"SUMO ({self.backend}) refused to start with {files}: "
            f"{log or type(exc).__name__ + ': ' + str(exc)}"
        )


class VehicleStates:
    """Each step's true state of every vehicle on the road, one read per step.

    ``read(ids, slots)`` returns an (n, 6) array in the row order of ``ids``: x, y [m] (front
    bumper), speed [m/s], heading [deg], acceleration [m/s^2] and SUMO's signal bits. It is the
    plain getter loop with two savings, both exact (the same doubles as the getters):

    * with libsumo it calls the SWIG functions behind libsumo's static methods directly, one
      Python frame fewer per value (libsumo's vehicle subscriptions and context subscriptions
      were measured slower than getters on this env's 10-20 vehicles);
    * acceleration is derived, not read: SUMO sets a vehicle's acceleration to its last step's
      speed change over the step length (``SPEED2ACCEL(vNext - v)`` in ``MSVehicle``), so
      ``(v - v_prev) / step_length`` is the same double. A vehicle with no previous speed here
      (new on the road) is read from SUMO. Without teleports (``--time-to-teleport -1``) a
      vehicle's steps on the road are consecutive.

    Args:
        sumo: the simulation handle (``SumoSimulation.sumo``), libsumo or a traci connection.
        n_slots: vehicles of the episode; ``slots`` index them.
    """

    def __init__(self, sumo, n_slots: int) -> None:
        vehicle = sumo.vehicle
        self._get_ids = vehicle.getIDList
        self._get_acceleration = vehicle.getAcceleration
        if getattr(sumo, "__name__", "") == "libsumo":
            from libsumo import _libsumo as flat

            self._getters = (flat.vehicle_getPosition, flat.vehicle_getSpeed, flat.vehicle_getAngle,
                             flat.vehicle_getSignals)
            self._get_ids = flat.vehicle_getIDList
        else:
            self._getters = (vehicle.getPosition, vehicle.getSpeed, vehicle.getAngle, vehicle.getSignals)
        self._last_speed = np.full(n_slots, np.nan)

    def ids(self) -> tuple[str, ...]:
        return self._get_ids()

    def read(self, ids: Sequence[str], slots: np.ndarray) -> np.ndarray:
        position, speed, angle, signals = self._getters
        values: list = []  # one flat list: numpy builds it faster than a list of rows
        for v in ids:
            x, y = position(v)
            values += (x, y, speed(v), angle(v), 0.0, signals(v))
        state = np.array(values, dtype=float).reshape(len(ids), 6)
        if _derive_acceleration(slots, state, self._last_speed, STEP_LENGTH_S):
            for row in np.flatnonzero(np.isnan(state[:, 4])).tolist():
                state[row, 4] = self._get_acceleration(ids[row])
        return state


@njit(cache=True)
def _derive_acceleration(slots, state, last_speed, step_s):
    """Fill state[:, 4] from each slot's previous speed and store this step's speeds; True if
    some row had none (its acceleration is left NaN, to be read)."""
    missing = False
    for i in range(len(slots)):
        previous = last_speed[slots[i]]
        if math.isnan(previous):
            state[i, 4] = np.nan
            missing = True
        else:
            state[i, 4] = (state[i, 2] - previous) / step_s
    last_speed[:] = np.nan
    for i in range(len(slots)):
        last_speed[slots[i]] = state[i, 2]
    return missing
