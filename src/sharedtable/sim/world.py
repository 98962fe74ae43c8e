"""The simulated world: two planar arms doing turn-synchronised pick-and-place, as an engine of
the turn kernel (:class:`~sharedtable.kernel.engine.Engine`).

Semantics (see ``docs/simulation.md``):

* **Turns.** At the start of a turn both agents have chosen an action on the same board. The
  joint action is resolved by the kernel's turn rule
  (:func:`~sharedtable.kernel.turn.resolve_turn`: infeasible actions fail; on contention for a
  block or cell the robot yields and idles this turn), so no block is ever lost or doubled.
  Both agents start together; one that finishes early retracts to its rest pose and waits; the
  turn ends when both have released.
* **Action.** reach -> grasp (dwell) -> carry -> release (dwell) (:mod:`sharedtable.sim.motion`).
  The board changes at release.
* **Safety.** Every control step the safety model (:mod:`sharedtable.safety`, ``safety``:
  ``stop`` by default, ``ssm``) observes the clearance between the arms (and, if it asks,
  their speeds: :mod:`sharedtable.sim.separation`) and commands a speed scale in [0, 1]: the
  robot's motion (and dwell) clock advances by the scale times the control step, so at 0 (a
  stop) it does not advance. Under ``stop`` the robot resumes its path when the clearance
  exceeds the resume distance.
* **The simulated human** never stops for safety; how it avoids the robot is a registered model
  (:mod:`sharedtable.sim.human_motion`). The robot it avoids, and the monitor measures, is the
  planar robot, or a ``robot_body`` driven from outside the world (the live loop's UR5).
* **Time limit.** An episode that reaches ``max_episode_s`` stops and is reported ``failed``.

:meth:`World.control_step` is the reference semantics: one control step. :meth:`World.step`
(a whole turn: ``simulate``, ``reproduce``, the envs) gives the same result bit for bit, but
jumps over the runs of control steps in which nothing can happen (:mod:`sharedtable.sim.leap`)
and executes only the others one by one. With ``log_steps`` (one log entry per step) or
``fast_forward=False`` every step is executed one by one.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from sharedtable import kernels
from sharedtable.actions import Action
from sharedtable.board import BoardState, Location, Owner
from sharedtable.conflicts import ConflictModel
from sharedtable.errors import SharedTableError
from sharedtable.geometry import TableGeometry
from sharedtable.kernel.engine import EngineRun
from sharedtable.kernel.episode import Episode
from sharedtable.kernel.turn import TurnOutcome, resolve_turn, surviving
from sharedtable.layout import Layout
from sharedtable.policies.timing import HumanTiming
from sharedtable.safety import SafetyContext, make_safety_model
from sharedtable.sim.config import SimConfig, make_config
from sharedtable.sim.human_motion import HUMAN_MOTIONS
from sharedtable.sim.leap import ordinary_steps
from sharedtable.sim.motion import STILL, ArmMotion, Body, MotionPlanner, PhaseMachine
from sharedtable.sim.planning import make_planner
from sharedtable.sim.separation import separation_speeds
from sharedtable.sim.steplog import StepLog


@dataclass
class _Turn:
    """A turn in progress."""

    rule: TurnOutcome  # the turn rule's verdict on the joint action
    robot: Action  # the actions being carried out (IDLE for a rejected one)
    human: Action
    start_s: float  # [s]
    stops_before: int
    collisions_before: int
    release_t: dict = field(default_factory=lambda: {Owner.ROBOT: None, Owner.HUMAN: None})


class World:
    """The two-arm world on one layout (the ``sim`` engine).

    Args:
        layout: the board, its geometry and conflict parameters.
        config: simulator parameters (defaults if None).
        planner: a registered planner name (``exact``, ``ompl-rrtstar``, ``ompl-rrtconnect``).
        seed: seeds the planners (OMPL) and the human's timing through ``numpy`` generators.
        log_steps: keep a per-step log (joint angles, held blocks, events) for rendering.
        human_timing: the simulated human's motion variability (None: none), usually the
            human policy's ``timing``.
        fast_forward: let :meth:`step` jump over the control steps in which nothing can happen
            (same results; False: every step one by one, the reference).
        model: the layout's conflict model, if the caller has it already (None: built).
        safety: a registered safety model (``stop``: the paper's, with the config's stop and
            resume distances; ``ssm``); ``safety_options`` its parameters.
        robot_body: the robot the human avoids and the monitor measures, when a robot driven
            from outside the world stands in for the planar one (the live loop's robot
            backend; the planar robot then stays parked). None: the planar robot.
    """

    name = "sim"
    timed = True
    step_log = True

    def __init__(
        self,
        layout: Layout,
        config: SimConfig | None = None,
        planner: str = "exact",
        seed: int = 0,
        log_steps: bool = False,
        human_timing: HumanTiming | None = None,
        fast_forward: bool = True,
        model: ConflictModel | None = None,
        safety: str = "stop",
        safety_options: dict | None = None,
        robot_body: Body | None = None,
    ) -> None:
        self.layout = layout
        self.safety = safety
        self.safety_options = dict(safety_options or {})
        self.robot_body = robot_body
        self.human_timing = human_timing
        self.config = config or SimConfig()
        self.planner_name = planner
        self.planner = make_planner(planner, self.config)
        self.seed = seed
        self.model = model or ConflictModel.for_layout(layout)
        self.geometry = layout.geometry
        self.rest = dict(_rest_poses(self.geometry))  # [rad] each arm's rest configuration
        self.log_steps = log_steps
        self.fast_forward = fast_forward
        if kernels.requested():  # SHAREDTABLE_JIT=1 (the experiment runner decides itself)
            kernels.load()
        self.reset()

    # ------------------------------------------------------------------ engine
    @classmethod
    def parameters(cls, params=None, source: str = "sim parameters") -> SimConfig:
        """The simulator's parameters: a :class:`SimConfig` (``params``: None, a mapping of
        overrides of the defaults, or a config)."""
        if isinstance(params, SimConfig):
            return params
        return make_config(None if params is None else dict(params), source=source)

    @classmethod
    def from_run(cls, layout: Layout, run: EngineRun) -> World:
        """The world of one seeded run (:class:`~sharedtable.kernel.engine.EngineRun`)."""
        return cls(
            layout, cls.parameters(run.params), fast_forward=run.fast_forward, **run.arm_options()
        )

    def reset(self, seed: int | None = None) -> BoardState:
        """Back to the layout's initial board, both arms at rest, time zero."""
        if seed is not None:
            self.seed = seed
        g, c = self.geometry, self.config
        # The seed's streams (children of SeedSequence(seed): SeedSequence(seed).spawn(3)[k]
        # is SeedSequence(seed, spawn_key=(k,))): [0] the policies (simulate_episode), [1] the
        # planners (made only for a planner that draws: one that says it is deterministic
        # gets None), [2] the human's timing (drawn from only when it is not deterministic).
        same_answers = getattr(self.planner, "deterministic", False)
        rng = None if same_answers else np.random.default_rng(_stream(self.seed, 1))
        self.state = self.layout.state
        self.time_s = 0.0
        self.turns = 0
        self.failed = False
        context = SafetyContext(c.stop_distance_m, c.resume_distance_m, c.control_step_s)
        self.monitor = make_safety_model(self.safety, context, self.safety_options)
        self.motion = MotionPlanner(g, c, self.planner, rng, self.monitor.release_clearance_m)
        # a plug-in planner that does not say is not taken as deterministic
        self.phases = PhaseMachine(self.motion, c, np.random.default_rng(_stream(self.seed, 2)),
                                   same_answers)  # fmt: skip
        self.human_motion = HUMAN_MOTIONS.get(c.human_motion)(self.phases, self.motion, c)
        self.log = StepLog()
        self._last_clearance: tuple[float, tuple, tuple] | None = None
        timing = self.human_timing
        self.agents = {
            o: ArmMotion(
                o,
                timing.arm(g.arm(o)) if o is Owner.HUMAN and timing else g.arm(o),
                c.robot_joint_speed_rad_s if o is Owner.ROBOT else c.human_joint_speed_rad_s,
                self.rest[o],
                self.rest[o],
                timing=self.human_timing if o is Owner.HUMAN else None,
            )
            for o in Owner
        }
        return self.state

    def observe(self) -> BoardState:
        return self.state

    @property
    def steps(self) -> list[dict]:
        """The per-step log (empty unless ``log_steps``)."""
        return self.log.entries

    def diagnostics(self) -> dict:
        """``replans`` (failed planning queries, retried) and ``planning_time_s`` (wall-clock)."""
        return {"replans": self.motion.replans, "planning_time_s": self.motion.planning_time_s}

    def step(self, robot: Action, human: Action | None) -> TurnOutcome:
        """Execute one turn of a joint action (see the module docstring)."""
        self.begin_turn(robot, human)
        leap = self.fast_forward and not self.log_steps and self.robot_body is None
        rob, hum = self.agents[Owner.ROBOT], self.agents[Owner.HUMAN]
        while not ((rob.released and hum.released) or self.failed):  # not turn_over
            if leap:
                self._leap()
            self.control_step()
        return self.end_turn()

    # A turn, step by step (the live engine and the in-browser task drive these directly).
    def begin_turn(self, robot: Action, human: Action | None) -> None:
        """Resolve a joint action by the turn rule and start both arms on it."""
        if human is None:
            raise SharedTableError("the simulator needs the simulated human's action")
        self.turns += 1
        rule = resolve_turn(self.state, robot, human, self.model)
        ra, ha = surviving(rule)
        self.monitor.new_turn()
        self._turn = _Turn(rule, ra, ha, self.time_s, self.monitor.stops, self.monitor.collisions)
        rob, hum = self.agents[Owner.ROBOT], self.agents[Owner.HUMAN]
        self.human_motion.start_turn()
        for ag, other, act in ((rob, hum, ra), (hum, self.robot_seen, ha)):
            self.phases.begin(ag, other, act, self.time_s)

    @property
    def robot_seen(self) -> Body:
        """The robot as the human avoids it and the monitor measures it: ``robot_body`` if one
        stands in for the planar robot, else the planar robot."""
        return self.agents[Owner.ROBOT] if self.robot_body is None else self.robot_body

    @property
    def turn_rule(self) -> TurnOutcome:
        """The turn rule's verdict on the current turn's joint action (:meth:`begin_turn`)."""
        return self._turn.rule

    def release_time_s(self, owner: Owner) -> float | None:
        """[s] when ``owner`` released the block of the current turn's action (None: not yet,
        or its action was idle or rejected by the turn rule)."""
        return self._turn.release_t[owner]

    def place_block(self, block: str, location: Location) -> None:
        """Put ``block`` down at ``location`` at once: a move made by a robot driven from outside
        the world (:attr:`robot_body`), whose gripper released it there."""
        self.state = self.state.moved(block, location)

    @property
    def turn_over(self) -> bool:
        """Both arms have finished the turn's actions, or the episode hit its time limit."""
        rob, hum = self.agents[Owner.ROBOT], self.agents[Owner.HUMAN]
        return (rob.released and hum.released) or self.failed

    def control_step(self, scale: float | None = None) -> float:
        """Advance the world by one control step; returns the arms' clearance [m].

        Args:
            scale: None: the world's own safety model decides how fast the robot moves (the
                simulator); a speed scale in [0, 1]: an outside safety path decides (the live
                loop, from the perceived hand; 0 a stop), while the world's model still
                counts stops and contacts on the true clearance.
        """
        c, turn = self.config, self._turn
        now = self.time_s
        if now >= c.max_episode_s:
            self.failed = True
            self._last_clearance = None
            return float("nan")
        rob, hum = self.agents[Owner.ROBOT], self.agents[Owner.HUMAN]
        dt = c.control_step_s
        hum_before = hum.q
        body = rob if self.robot_body is None else self.robot_body  # robot_seen
        block = self.human_motion.step(hum, body, dt, now)
        if block is not None:
            self._release(hum, block)
        cl = body.clearance_to(hum.arm, hum.q)
        self._last_clearance = (cl, rob.q, hum.q)  # for the next leap's first bound
        monitor = self.monitor
        if monitor.needs_speeds:
            speeds = separation_speeds(body, rob, hum, hum_before, cl, dt)
            own = monitor.command(cl, speeds)
        else:
            own = monitor.command(cl)
        scale = own if scale is None else scale
        if scale > 0.0:
            step = dt if scale >= 1.0 else scale * dt
            block = self.phases.advance(rob, hum, step, now)
            if block is not None:
                self._release(rob, block)
        self.time_s = now + dt
        release_t = turn.release_t
        if rob.released and release_t[Owner.ROBOT] is None and not turn.robot.is_idle:
            release_t[Owner.ROBOT] = self.time_s
        if hum.released and release_t[Owner.HUMAN] is None and not turn.human.is_idle:
            release_t[Owner.HUMAN] = self.time_s
        if self.log_steps:
            self.log.record(self.turns, self.time_s, rob, hum, cl, monitor, self.state, scale)
        return cl

    def end_turn(self) -> TurnOutcome:
        """The finished turn's outcome (an action counts only once its block was released,
        not when the time limit struck)."""
        turn = self._turn
        rob, hum = self.agents[Owner.ROBOT], self.agents[Owner.HUMAN]
        robot_done = turn.rule.robot_done and rob.released
        human_done = turn.rule.human_done and hum.released
        end = self.time_s
        robot_release = turn.release_t[Owner.ROBOT] if robot_done else None
        human_release = turn.release_t[Owner.HUMAN] if human_done else None
        return turn.rule.with_timing(
            state=self.state,
            robot_done=robot_done,
            human_done=human_done,
            start_s=turn.start_s,
            end_s=end,
            robot_release_s=robot_release,
            human_release_s=human_release,
            human_wait_s=end - human_release if human_release is not None else 0.0,
            safety_stops=self.monitor.stops - turn.stops_before,
            collisions=self.monitor.collisions - turn.collisions_before,
            slowdown_s=self.monitor.tally.turn_slowdown_s,
            min_separation_margin_m=self.monitor.tally.turn_margin_m,
            failed=self.failed,
        )

    def _leap(self) -> None:
        """Execute at once the coming control steps in which nothing can happen (none if the
        next one may be an event): what :meth:`control_step` would do to each of them, with
        the world's own safety model deciding (none when the model has no quiet band)."""
        monitor = self.monitor
        band = monitor.quiet_band()
        if band is None:
            return
        hum = self.agents[Owner.HUMAN]
        hum_coast = self.human_motion.coast(hum)
        if hum_coast is None:
            return
        rob = self.agents[Owner.ROBOT]
        c = self.config
        # A standing human's retries are ordinary where its model can tell what such a retry
        # leaves (its retry_query). Without that, a retry due now (or the time limit) makes
        # the next step an event: no leap (ordinary_steps would find none).
        human_query = None
        if hum_coast.until_time_s < math.inf and not hum_coast.advances:
            ask = getattr(self.human_motion, "retry_query", None)
            human_query = None if ask is None else ask(hum, rob)
        if human_query is None and not self.time_s < min(c.max_episode_s, hum_coast.until_time_s):
            return
        rob_coast = STILL if monitor.stopped else self.phases.coast(rob)
        # A blocked robot's retries that would fail at once (the same query, with the human
        # standing still through the leap: no path to follow) are ordinary steps; so is the
        # end of either arm's path where it runs into a dwell (its coast's then_dwell_s).
        # The robot's other retries are ordinary where the planner's answer without a search,
        # asked in the leap, finds none (robot_query).
        wait, query = 0.0, None
        if rob_coast.traj is None and rob_coast.until_time_s < math.inf:
            if hum_coast.traj is None and self.phases.retry_fails(rob, hum):
                wait = c.replan_wait_s
            else:
                query = self.motion.retry_query(rob, hum)
        leap = ordinary_steps(
            rob,
            rob_coast,
            hum,
            hum_coast,
            band,
            monitor.quiet_floor_m,
            self.time_s,
            c.control_step_s,
            c.max_episode_s,
            self._last_clearance,
            wait,
            rob_coast.then_dwell_s,
            hum_coast.then_dwell_s,
            query,
            human_query,
            c.replan_wait_s,
        )
        if leap is None:
            return
        if leap.robot_retries:  # as PhaseMachine.retry counts and reschedules them
            self.motion.failed(rob, leap.robot_retry_at_s, leap.robot_retries)
        if leap.human_retries:  # as the human model's step would leave them
            self.human_motion.retried(hum, leap.human_retries, leap.human_retry_at_s)
        self.time_s = leap.time_s
        if leap.human_path_ended:  # its phase done first, as the human moves first
            self.human_motion.coasted_into_dwell(
                hum, rob, leap.time_s, leap.human_clock_s, leap.human_q
            )
        else:
            self.human_motion.coasted(hum, hum_coast, leap.human_clock_s, leap.human_q)
        if leap.robot_path_ended:
            self.phases.coasted_into_dwell(rob, hum, leap.time_s, leap.robot_clock_s, leap.robot_q)
        else:
            self.phases.coasted(rob, rob_coast, leap.robot_clock_s, leap.robot_q)
        monitor.update_quiet(leap.min_clearance_m)

    def _release(self, ag: ArmMotion, block: str | None) -> None:
        """Put down the block an arm released in this step (the board changes at release)."""
        if block is not None:
            self.state = self.state.moved(block, ag.action.target)


def _stream(seed: int, k: int) -> np.random.SeedSequence:
    """Stream ``k`` of ``seed``: ``SeedSequence(seed).spawn(k + 1)[k]``, made alone."""
    return np.random.SeedSequence(seed, spawn_key=(k,))


@functools.lru_cache(maxsize=64)
def _rest_poses(geometry: TableGeometry) -> dict[Owner, tuple[float, float]]:
    """[rad] each arm's rest configuration: pure geometry (an inverse kinematics per arm),
    computed once per table (a world is built for every episode)."""
    return {o: tuple(map(float, geometry.rest_configuration(o))) for o in Owner}


def simulate_episode(
    layout: Layout,
    robot: str,
    human: str = "stochastic",
    planner: str = "exact",
    seed: int = 0,
    config: SimConfig | None = None,
    log_steps: bool = False,
    robot_options: dict | None = None,
    human_options: dict | None = None,
    fast_forward: bool = True,
) -> tuple[World, Episode]:
    """One seeded episode of the ``sim`` engine: :func:`sharedtable.runs.make_episode` with
    ``engine="sim"`` (kept for one release; the commands call ``make_episode``)."""
    from sharedtable.runs import make_episode

    return make_episode(
        layout,
        robot,
        human,
        engine="sim",
        seed=seed,
        params=config,
        planner=planner,
        log_steps=log_steps,
        robot_options=robot_options,
        human_options=human_options,
        fast_forward=fast_forward,
    )
