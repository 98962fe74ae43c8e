"""The simulated world: two planar arms doing turn-synchronised pick-and-place.

Semantics (see ``docs/simulation.md``):

* **Turns.** At the start of a turn both agents have chosen an action on the same board. The
  joint action is first resolved by the core's :func:`sharedtable.game.transition` rules
  (infeasible actions fail; on contention for a block or cell the robot yields and idles this
  turn), so no block is ever lost or doubled. Both agents start together; one that finishes
  early retracts to its rest pose and waits; the turn ends when both have released.
* **Action.** reach -> grasp (dwell) -> carry -> release (dwell). The board changes at release.
* **Motion.** Each reach / carry / retract is planned in joint space when it starts, around the
  other arm as it stands (capsules inflated by ``planning_margin_m``; for the robot by at least
  the resume distance, so it never plans into its own safety stop, unless
  ``robot_plans_clear_of_stop`` is off; and always clear of the human's *rest* pose by the
  resume distance, so a robot can never be stopped by a resting human), to the preferred IK
  branch (:meth:`~sharedtable.geometry.ArmGeometry.choose_ik`), else the other branch. A query
  with no solution waits ``replan_wait_s`` and is retried (counted in ``replans``). A start
  already inside the inflated obstacle shrinks the margin to the start's clearance
  (:meth:`~sharedtable.sim.planning.collision.ArmObstacleChecker.relaxed_for`).
* **Safety.** Every control step the :class:`~sharedtable.sim.safety.SafetyMonitor` observes the
  clearance between the arms; while it says stopped, the robot's motion (and dwell) clock does
  not advance. The robot resumes its path when the clearance exceeds the resume distance.
* **The simulated human** never stops for safety. It does not walk into the robot either: if
  its next step would bring it within ``contact_margin_m`` of the robot, it re-plans from where
  it is around the robot's current pose; if that fails it holds for the step, and after
  ``replan_wait_s`` of holding it retreats towards its rest pose (no deadlock: at rest it is
  farther than the resume distance from the robot anywhere on the table).
* **Time limit.** An episode that reaches ``max_episode_s`` stops and is reported ``failed``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from sharedtable.actions import IDLE, Action
from sharedtable.board import BoardState, Owner
from sharedtable.conflicts import ConflictModel
from sharedtable.game import transition
from sharedtable.geometry import ArmGeometry, arm_clearance
from sharedtable.layout import Layout
from sharedtable.sim.config import SimConfig
from sharedtable.sim.metrics import EpisodeMetrics
from sharedtable.sim.planning import make_planner
from sharedtable.sim.planning.collision import AllOf, ArmObstacleChecker
from sharedtable.sim.safety import SafetyMonitor
from sharedtable.sim.trajectory import Trajectory


@dataclass
class _Agent:
    """Mutable per-agent execution state inside a turn."""

    owner: Owner
    arm: ArmGeometry
    speed: float
    rest: tuple[float, float]
    q: tuple[float, float]
    action: Action = IDLE
    phase: str = "waiting"  # reach, grasp, carry, release, retract, waiting
    traj: Trajectory | None = None
    clock: float = 0.0  # [s] time into the current phase
    retry_at: float = -1.0  # [s] world time of the next planning attempt (blocked query)
    released: bool = True  # the action of this turn is complete
    held_block: str | None = None
    backoff: Trajectory | None = None  # human: the retreat path while blocked
    backoff_clock: float = 0.0
    backoff_floor: float = 0.0  # [m] clearance the retreat path was planned to keep


@dataclass
class TurnOutcome:
    """What one simulated turn did (the env backend's view)."""

    state: BoardState
    duration_s: float
    safety_stops: int
    collisions: int
    robot_done: bool
    human_done: bool
    contention: bool
    conflict: bool


class World:
    """The two-arm world on one layout.

    Args:
        layout: the board, its geometry and conflict parameters.
        config: simulator parameters (defaults if None).
        planner: ``exact``, ``ompl-rrtstar`` or ``ompl-rrtconnect``.
        seed: seeds the planners (OMPL) through a ``numpy`` generator.
        log_steps: keep a per-step log (joint angles, held blocks, events) for rendering.
    """

    def __init__(
        self,
        layout: Layout,
        config: SimConfig | None = None,
        planner: str = "exact",
        seed: int = 0,
        log_steps: bool = False,
    ) -> None:
        self.layout = layout
        self.config = config or SimConfig()
        self.planner_name = planner
        self.planner = make_planner(planner, self.config)
        self.seed = seed
        self.model = ConflictModel.for_layout(layout)
        self.geometry = layout.geometry
        self.log_steps = log_steps
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Back to the layout's initial board, both arms at rest, time zero."""
        g, c = self.geometry, self.config
        self.rng = np.random.default_rng(np.random.SeedSequence(self.seed).spawn(2)[1])
        self.state = self.layout.state
        self.time_s = 0.0
        self.monitor = SafetyMonitor(c.stop_distance_m, c.resume_distance_m)
        self.metrics = EpisodeMetrics()
        self._human_wait = 0.0  # [s] the human's time waiting for the robot
        self.steps: list[dict] = []
        self.agents = {
            o: _Agent(
                o,
                g.arm(o),
                c.robot_joint_speed_rad_s if o is Owner.ROBOT else c.human_joint_speed_rad_s,
                tuple(map(float, g.rest_configuration(o))),
                tuple(map(float, g.rest_configuration(o))),
            )
            for o in Owner
        }

    @property
    def done(self) -> bool:
        return self.state.done()

    # ----------------------------------------------------------------- episode
    def run_episode(self, robot, human, rng: np.random.Generator | None = None) -> EpisodeMetrics:
        """Reset and run two policies to the end (or the time limit); returns the metrics."""
        self.reset()
        rng = (
            rng
            if rng is not None
            else np.random.default_rng(np.random.SeedSequence(self.seed).spawn(2)[0])
        )
        robot.reset(self.state)
        human.reset(self.state)
        while not self.done and not self.metrics.failed:
            ra = robot.act(self.state, rng) if not self.state.done(Owner.ROBOT) else IDLE
            ha = human.act(self.state, rng) if not self.state.done(Owner.HUMAN) else IDLE
            self.step_turn(ra, ha)
        return self.finish()

    def finish(self) -> EpisodeMetrics:
        """Final metrics of the episode so far."""
        m = self.metrics
        m.all_placed = self.done
        m.safety_stops = self.monitor.stops
        m.collisions = self.monitor.collisions
        m.task_time_s = max(m.robot_time_s, m.human_time_s)
        if m.failed:
            m.task_time_s = self.time_s
        m.human_idle_ratio = (self._human_wait / m.human_time_s) if m.human_time_s > 0 else 0.0
        return m

    # -------------------------------------------------------------------- turn
    def step_turn(self, robot_action: Action, human_action: Action) -> TurnOutcome:
        """Execute one turn of a joint action (see the module docstring)."""
        c = self.config
        t_start = self.time_s
        stops_before, coll_before = self.monitor.stops, self.monitor.collisions
        _, info = transition(self.state, robot_action, human_action, self.model)
        m = self.metrics
        m.turns += 1
        m.contentions += info.contention
        ra = robot_action if info.robot_done else IDLE
        ha = human_action if info.human_done else IDLE
        rob, hum = self.agents[Owner.ROBOT], self.agents[Owner.HUMAN]
        for ag, act in ((rob, ra), (hum, ha)):
            ag.action = act
            ag.released = act.is_idle
            ag.held_block = None
            ag.retry_at = -1.0
            ag.backoff = None
            self._enter(ag, "reach" if not act.is_idle else "retract")
        human_release_t = None
        dt = c.control_step_s
        while not (rob.released and hum.released):
            if self.time_s >= c.max_episode_s:
                m.failed = True
                break
            self._advance_human(hum, rob, dt)
            cl = arm_clearance(rob.arm, rob.q, hum.arm, hum.q)
            self.monitor.update(cl)
            if not self.monitor.stopped:
                self._advance(rob, hum, dt)
            self.time_s += dt
            if hum.released and not ha.is_idle and human_release_t is None:
                human_release_t = self.time_s
            if self.log_steps:
                self._log(cl)
        # An action counts only once its block was released (not when the time limit struck).
        robot_done = info.robot_done and rob.released
        human_done = info.human_done and hum.released
        if human_done:
            m.human_time_s = human_release_t if human_release_t is not None else self.time_s
            if not self.state.done(Owner.HUMAN):  # waiting for the robot until the turn ends
                self._human_wait += self.time_s - m.human_time_s
        if robot_done:
            m.robot_time_s = self.time_s
            m.supportive_actions += ra.kind == "supportive"
        stops = self.monitor.stops - stops_before
        m.turn_log.append(
            {
                "turn": m.turns,
                "robot": ra.to_dict(),
                "human": ha.to_dict(),
                "conflict": info.conflict,
                "stops": stops,
                "start_s": t_start,
                "duration_s": self.time_s - t_start,
            }
        )
        return TurnOutcome(
            self.state,
            self.time_s - t_start,
            stops,
            self.monitor.collisions - coll_before,
            robot_done,
            human_done,
            info.contention,
            info.conflict,
        )

    # ---------------------------------------------------------------- phases
    def _goal_configs(self, ag: _Agent) -> list[np.ndarray]:
        """IK goals for the agent's current phase, preferred branch first."""
        if ag.phase == "retract":
            return [np.array(ag.rest)]
        loc = ag.action.source if ag.phase == "reach" else ag.action.target
        xy = self.geometry.location_xy(loc)
        q_now = np.array(ag.q)
        pref = ag.arm.choose_ik(xy, reference=q_now)
        sols = [pref] + [s for s in ag.arm.ik(xy) if not np.allclose(s, pref)]
        goals = []
        for s in sols:  # each branch: its windings, the one nearest the current q1 first
            goals += sorted(ag.arm.ik_variants(s), key=lambda v: abs(v[0] - q_now[0]))
        return goals

    def _rest_goals(self, ag: _Agent) -> list[np.ndarray]:
        """Rest = the rest *hand position*, on whichever elbow branch (and winding) is nearest
        the current configuration: retracting never flips the elbow."""
        q_now = np.array(ag.q)
        hand = ag.arm.hand(np.array(ag.rest))
        goals = [v for s in ag.arm.ik(hand) for v in ag.arm.ik_variants(s)]
        return sorted(goals, key=lambda v: float(np.sum((v - q_now) ** 2)))

    def _enter(self, ag: _Agent, phase: str) -> None:
        ag.phase = phase
        ag.clock = 0.0
        ag.traj = None
        if phase in ("reach", "carry", "retract"):
            self._plan(ag)

    def _plan(self, ag: _Agent) -> bool:
        """Plan the current motion phase; on failure schedule a retry."""
        other = self.agents[ag.owner.other]
        margin = self.config.planning_margin_for(ag.owner is Owner.ROBOT)
        checker = ArmObstacleChecker(ag.arm, other.arm, np.array(other.q), margin)
        if ag.owner is Owner.ROBOT:  # never plan into a stop against the human at rest
            keep_out = self.config.resume_distance_m + 0.005
            checker = AllOf(
                [checker, ArmObstacleChecker(ag.arm, other.arm, np.array(other.rest), keep_out)]
            )
        checker = checker.relaxed_for(np.array(ag.q))
        t0 = time.perf_counter()
        res = None
        for goal in self._goal_configs(ag):
            res = self.planner.plan(np.array(ag.q), goal, checker, self.rng)
            if res.ok:
                break
        self.metrics.planning_time_s += time.perf_counter() - t0
        if res is None or not res.ok:
            self.metrics.replans += 1
            ag.traj = None
            ag.retry_at = self.time_s + self.config.replan_wait_s
            return False
        ag.traj = Trajectory(res.path, ag.speed)
        ag.clock = 0.0
        ag.retry_at = -1.0
        return True

    def _advance(self, ag: _Agent, other: _Agent, dt: float) -> None:
        """Advance one agent by one control step through its phases."""
        if ag.phase == "waiting":
            return
        if ag.phase in ("grasp", "release"):
            ag.clock += dt
            dwell = (
                self.config.grasp_dwell_s if ag.phase == "grasp" else self.config.release_dwell_s
            )
            if ag.clock >= dwell - 1e-9:
                self._phase_done(ag)
            return
        if ag.traj is None:
            if self.time_s >= ag.retry_at:
                self._plan(ag)
            return
        ag.clock += dt
        ag.q = ag.traj.at(ag.clock)
        if ag.clock >= ag.traj.duration - 1e-9:
            ag.q = ag.traj.at(ag.traj.duration)
            self._phase_done(ag)

    def _advance_human(self, hum: _Agent, rob: _Agent, dt: float) -> None:
        """The human's step, with its no-contact rule (see the module docstring).

        Blocked (a step would touch the robot, or no path exists), the human backs off towards
        its rest pose; once it is farther than the resume distance it retries its goal every
        ``replan_wait_s``.
        """
        moving = hum.phase in ("reach", "carry", "retract")
        if not moving:
            self._advance(hum, rob, dt)
            return
        if hum.backoff is not None:
            self._back_off_step(hum, rob, dt)
            return
        if hum.traj is None:  # a failed plan: back off instead of standing in the way
            if self.time_s >= hum.retry_at and self._plan(hum):
                return
            self._start_back_off(hum)
            return
        nxt = hum.traj.at(hum.clock + dt)
        if self._human_may_step(hum, rob, nxt):
            self._advance(hum, rob, dt)
            return
        # Blocked: a detour from here whose first step is allowed, else back off.
        if self._plan(hum) and self._human_may_step(hum, rob, hum.traj.at(dt)):
            return
        self._start_back_off(hum)

    def _start_back_off(self, hum: _Agent) -> None:
        rob = self.agents[Owner.ROBOT]
        checker = ArmObstacleChecker(hum.arm, rob.arm, np.array(rob.q), 0.0).relaxed_for(
            np.array(hum.q)
        )
        res = None
        for goal in self._rest_goals(hum):
            res = self.planner.plan(np.array(hum.q), goal, checker, self.rng)
            if res.ok:
                break
        path = res.path if res is not None and res.ok else np.array([hum.q, hum.q])
        hum.backoff = Trajectory(path, hum.speed)
        hum.backoff_floor = checker.margin  # the path keeps at least this clearance
        hum.backoff_clock = 0.0
        hum.retry_at = self.time_s + self.config.replan_wait_s

    def _back_off_step(self, hum: _Agent, rob: _Agent, dt: float) -> None:
        c = self.config
        cl = arm_clearance(rob.arm, rob.q, hum.arm, hum.q)
        if cl > c.resume_distance_m and self.time_s >= hum.retry_at:
            hum.backoff = None
            if self._plan(hum):
                return
            self._start_back_off(hum)
            return
        nxt = hum.backoff.at(hum.backoff_clock + dt)
        after = arm_clearance(rob.arm, rob.q, hum.arm, nxt)
        if after > 0.0 and (
            after >= hum.backoff_floor - 1e-6 or self._human_may_step(hum, rob, nxt)
        ):
            hum.backoff_clock += dt
            hum.q = nxt
        elif self.time_s >= hum.retry_at:  # stuck on the retreat path: plan a new one from here
            self._start_back_off(hum)

    def _human_may_step(self, hum: _Agent, rob: _Agent, nxt) -> bool:
        """The no-contact rule: a step is allowed if it keeps the human farther than the
        contact margin from the robot, or does not bring it closer than it already is."""
        after = arm_clearance(rob.arm, rob.q, hum.arm, nxt)
        if after > self.config.contact_margin_m:
            return True
        return after > 0.0 and after >= arm_clearance(rob.arm, rob.q, hum.arm, hum.q) - 1e-4

    def _phase_done(self, ag: _Agent) -> None:
        if ag.phase == "reach":
            ag.held_block = ag.action.block
            self._enter(ag, "grasp")
        elif ag.phase == "grasp":
            self._enter(ag, "carry")
        elif ag.phase == "carry":
            self._enter(ag, "release")
        elif ag.phase == "release":
            self.state = self.state.moved(ag.action.block, ag.action.target)
            ag.held_block = None
            ag.released = True
            if self.config.retract_when_waiting:
                self._enter(ag, "retract")
            else:
                ag.phase = "waiting"
        elif ag.phase == "retract":
            ag.released = ag.released or ag.action.is_idle
            ag.phase = "waiting"
            ag.traj = None

    def _log(self, cl: float) -> None:
        rob, hum = self.agents[Owner.ROBOT], self.agents[Owner.HUMAN]
        self.steps.append(
            {
                "t": self.time_s,
                "q_robot": rob.q,
                "q_human": hum.q,
                "robot_phase": rob.phase,
                "human_phase": hum.phase,
                "robot_holds": rob.held_block,
                "human_holds": hum.held_block,
                "clearance_m": cl,
                "stopped": self.monitor.stopped,
                "stops": self.monitor.stops,
                "state": self.state,
            }
        )


def simulate_episode(
    layout: Layout,
    robot: str,
    human: str = "closest",
    planner: str = "exact",
    seed: int = 0,
    config: SimConfig | None = None,
    log_steps: bool = False,
) -> tuple[World, EpisodeMetrics]:
    """One seeded episode of registered policies (by name): the world after it and its metrics.

    The policies draw from ``numpy.random.default_rng(seed)``; the planners from the world's
    own stream of the same seed. This is the one entry point of ``simulate``, ``render`` and the
    experiment runner, so a seed means the same episode everywhere.
    """
    from sharedtable.policies import make_human_policy, make_robot_policy

    model = ConflictModel.for_layout(layout)
    world = World(layout, config, planner=planner, seed=seed, log_steps=log_steps)
    metrics = world.run_episode(
        make_robot_policy(robot, model),
        make_human_policy(human, model),
        np.random.default_rng(seed),
    )
    return world, metrics
