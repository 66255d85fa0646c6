# Copyright 2026 chase_planner developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Obstacle updates and World builds off the tick path, on one worker thread.

A node hands every obstacle update (a map's polygons, a topic message's vertices, a new robot
radius) to :class:`WorldBuilder` and goes on ticking with the World it has. The worker applies
the pending updates to the :class:`~chase_planner.core.obstacles.ObstacleStore` in the order
they came (validation and ``make_valid`` repair included), builds one World for all of them and
leaves it, with what each update did, for the next tick to :meth:`~WorldBuilder.take`. Shapely
releases the GIL for its geometry work, so a big or broken polygon costs the ticks nothing but
the wait for the new World. With a :class:`~chase_planner.ros.tick_window.TickWindow` the
worker starts its work only in the gaps between the node's ticks (docs/design.md section 25).
No rclpy here.
"""

from dataclasses import dataclass
import logging
import threading
import time
from typing import Callable, List, Optional, Sequence, Tuple

from chase_planner.core.grid import Grid, grid_polygons, GridError
from chase_planner.core.obstacles import ObstacleError, ObstacleStore
from chase_planner.core.world import World
from chase_planner.ros.tick_window import Durations, TickWindow
from shapely.geometry import Polygon

__all__ = ['Event', 'Update', 'WorldBuilder']

_LOG = logging.getLogger(__name__)


@dataclass(frozen=True)
class Event:
    """
    What one update did.

    :param kind: ``rejected``, ``repaired`` or ``world_error``
    :param text: the one-line message
    """

    kind: str
    text: str

    def log(self, logger) -> None:
        """Log it on a node's logger: a World not built as an error, the rest as warnings."""
        (logger.error if self.kind == 'world_error' else logger.warning)(self.text)


@dataclass(frozen=True)
class Update:
    """
    A finished build: the World (None when it could not be built) and the updates' events.

    :param world: the new World, or None (keep the last one)
    :param version: the store version it was built from
    :param ids: the ids of the topic obstacles in it
    :param events: what the updates did, in order
    """

    world: Optional[World]
    version: int
    ids: Tuple[int, ...]
    events: Tuple[Event, ...]


class WorldBuilder:
    """
    Keep the obstacle set and build Worlds from it on a worker thread.

    :param store: the obstacle set (owned by the builder from now on)
    :param radius: the robot radius the obstacles are inflated by
    :param build: makes a World from polygons and a radius (tests slow it down)
    :param window: the node's tick window: the worker's jobs start only between ticks
        (None: at once)
    :param prepare: called on the worker with each new World and the one before it, before
        the new one is handed over: the planning method's structures for it (the visibility
        graph, docs/design.md section 26), so the tick never waits for them
    """

    def __init__(self, store: ObstacleStore, radius: float,
                 build: Optional[Callable[[Sequence[Polygon], float], World]] = None,
                 window: Optional[TickWindow] = None,
                 prepare: Optional[Callable[[World, Optional[World]], None]] = None) -> None:
        self._window = window
        self._apply_time = Durations()     # the updates of one step (a grid's conversion)
        self._build_time = Durations()     # one World build
        self._prepare_time = Durations()   # the method's structures for one World
        self._store = store
        self._radius = radius
        self._build = build or (lambda polygons, r: World(polygons, r))
        self._prepare = prepare
        self._last: Optional[World] = None
        self._built: Tuple[int, float] = (store.version, radius)
        self._scan_gen = 0           # only the newest local grid is converted
        self._pending: List[Callable[[], Optional[Event]]] = []
        self._done: List[Update] = []
        self._cv = threading.Condition()
        self._busy = False
        self._stop = False
        self._thread = threading.Thread(target=self._run, name='world_builder', daemon=True)
        self._thread.start()

    # --- the node's side ----------------------------------------------------------------

    def set_map(self, polygons: Sequence[Polygon]) -> None:
        """Replace the map's polygons."""
        self._submit(lambda: self._store.set_map(polygons))

    def apply(self, oid: int, points: Sequence[Sequence[float]]) -> None:
        """Upsert (or, with no points, remove) one topic obstacle."""
        def update() -> Optional[Event]:
            vertices = points.tolist() if hasattr(points, 'tolist') else points
            try:
                note = self._store.apply(oid, vertices)
            except ObstacleError as exc:
                return Event('rejected', f'{exc}; keeping the last valid obstacle set')
            return Event('repaired', note) if note else None
        self._submit(update)

    def set_scan(self, grid: Grid) -> None:
        """
        Replace the scanned obstacles with the occupied cells of a local grid (section 21).

        The cells become polygons on the worker (docs/design.md section 12.2); of the grids
        submitted before the worker comes to them, only the newest is converted.
        """
        with self._cv:
            self._scan_gen += 1
            gen = self._scan_gen

        def update() -> Optional[Event]:
            if gen != self._scan_gen:
                return None          # a newer grid is pending
            try:
                polys = grid_polygons(grid, threshold=100, unknown_is_obstacle=False,
                                      name='local grid').polygons
            except GridError as exc:
                return Event('rejected', f'{exc}; keeping the last scanned obstacles')
            self._store.set_scan(polys)
            return None
        self._submit(update)

    def set_radius(self, radius: float) -> None:
        """Inflate by another robot radius from the next build on."""
        def update() -> None:
            self._radius = radius
        self._submit(update)

    def warm(self, world: World) -> None:
        """Prepare the World the node starts with (``prepare``) on the worker, meanwhile."""
        def update() -> Optional[Event]:
            return self._prepared(world)
        self._submit(update)

    def take(self) -> List[Update]:
        """Return the builds finished since the last call (oldest first)."""
        with self._cv:
            done, self._done = self._done, []
        return done

    @property
    def idle(self) -> bool:
        """Return True when no update is pending, being built or waiting to be taken."""
        with self._cv:
            return not self._pending and not self._busy and not self._done

    def close(self) -> None:
        """Stop the worker (pending updates are dropped)."""
        with self._cv:
            self._stop = True
            self._cv.notify()
        self._thread.join(timeout=5.0)

    # --- the worker -----------------------------------------------------------------------

    def _submit(self, update: Callable[[], Optional[Event]]) -> None:
        with self._cv:
            self._pending.append(update)
            self._cv.notify()

    def _run(self) -> None:
        while True:
            with self._cv:
                while not self._pending and not self._stop:
                    self._cv.wait()
                if self._stop:
                    return
                self._busy = True
            # wait for a gap between ticks; updates that come meanwhile join this step (of
            # several local grids, only the newest is converted)
            held = self._gap(self._apply_time.expected)
            with self._cv:
                updates, self._pending = self._pending, []
            try:
                result = self._step(updates, held)
            except Exception as exc:  # noqa: B902  (the worker must survive anything)
                result = Update(None, self._store.version, tuple(self._store.ids()),
                                (Event('world_error', f'obstacle update failed: {exc!r}'),))
            with self._cv:
                if result is not None:
                    self._done.append(result)
                self._busy = False

    def _gap(self, need: float) -> bool:
        return self._window.wait(need, lambda: self._stop) if self._window else False

    def _end(self, held: bool) -> None:
        if self._window is not None:
            self._window.release(held)

    def _step(self, updates: List[Callable[[], Optional[Event]]],
              held: bool = False) -> Optional[Update]:
        t0 = time.perf_counter()
        try:
            events = [e for e in (u() for u in updates) if e is not None]
        finally:
            self._end(held)
        self._apply_time.add(time.perf_counter() - t0)
        key = (self._store.version, self._radius)
        world = None
        if key != self._built:
            self._built = key
            held = self._gap(self._build_time.expected)
            t0 = time.perf_counter()
            try:
                world = self._build(self._store.polygons(), self._radius)
                self._build_time.add(time.perf_counter() - t0)
            except Exception as exc:  # noqa: B902  (GEOS errors must not stop the node)
                events.append(Event('world_error', 'obstacle set not usable, keeping the last '
                                    f'one: {exc!r}'))
            finally:
                self._end(held)
            if world is not None:
                held = self._gap(self._prepare_time.expected)
                t0 = time.perf_counter()
                try:
                    event = self._prepared(world)
                finally:
                    self._end(held)
                self._prepare_time.add(time.perf_counter() - t0)
                if event is not None:
                    events.append(event)
        if world is None and not events:
            return None
        return Update(world, key[0], tuple(self._store.ids()), tuple(events))

    def _prepared(self, world: World) -> Optional[Event]:
        """Run ``prepare`` on ``world`` (after the last one); an error is an event, not a loss."""
        if self._prepare is None:
            return None
        last, self._last = self._last, world
        try:
            self._prepare(world, last)
        except Exception as exc:  # noqa: B902  (the World stays usable without its structures)
            return Event('world_error', f'planning structures not prepared (made on first use '
                         f'instead): {exc!r}')
        return None
