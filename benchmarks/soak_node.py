"""Soak test of planner_node (issue 21): many requests through one node in one process.

A PlannerNode and a client node share one process and one MultiThreadedExecutor (as the
tests run them). The client sends ``--requests`` operations, in bursts of up to 4 at once,
drawn at random (seeded) from: good ``~/plan`` requests (some with a 50 ms budget), good
``~/compute_pareto_set`` goals, requests with bad poses (wrong frame, NaN, occupied or
outside start/goal, an unknown preference), map changes (an obstacle marker moved, or the
grid's gap closed and opened again), goal preemptions (a second goal right after the
first) and cancels. Every answer is checked against the codes its request may get
(a preempted or cancelled goal may also have finished first: NONE; a budgeted request may
time out: TIMEOUT; while the gap is closed a good request is NO_VALID_PATH).

Reported: lost responses (no answer within 30 s; must be 0), wrong error codes (must be 0),
the resident set size after the warm-up (the first 10 %), at each quarter and at the end
(the action server keeps each finished goal's result for RESULT_TIMEOUT = 30 s, so RSS
grows during the first 30 s), and the run time.
Exit status 1 if a response was lost or a code was wrong.

DDS stays on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, a random ROS_DOMAIN_ID
unless one is set).

    .venv/bin/python benchmarks/soak_node.py [--requests 1000] [--seed 1]
"""
from __future__ import annotations

import argparse
import gc
import math
import os
import random
import sys
import threading
import time
from pathlib import Path

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(1, 101)))

import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
from moea_planner_interfaces.action import ComputeParetoSet  # noqa: E402
from moea_planner_interfaces.srv import PlanParetoSet  # noqa: E402
from nav_msgs.msg import OccupancyGrid  # noqa: E402
from rclpy.action import ActionClient  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import MultiThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

from moea_planner.ros.node import PlannerNode, quiesce_executor  # noqa: E402

C = PlanParetoSet.Response
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
SETTINGS = {"population_size": 10, "generations": 4, "repository_size": 20, "safety_grid": 40,
            "seed": 7}
DEADLINE = 30.0
THREADS = 8
START, GOALS = (0.0, 1.0), [(7.0, 1.0), (8.0, 6.0), (2.0, 7.0), (7.5, 4.0)]


def rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def grid(gap: bool) -> OccupancyGrid:
    """10 m x 10 m from (-1, -2), 0.25 m cells: a wall at x 3.5..4.5 m with a gap at
    y 5.5..6.5 m (if ``gap``) and an unknown block at the bottom right."""
    data = np.zeros((40, 40), dtype=np.int8)
    data[:, 18:22] = 100
    if gap:
        data[30:34, 18:22] = 0
    data[0:5, 30:40] = -1
    msg = OccupancyGrid()
    msg.header.frame_id = "map"
    msg.info.resolution = 0.25
    msg.info.height, msg.info.width = data.shape
    msg.info.origin.position.x, msg.info.origin.position.y = -1.0, -2.0
    msg.info.origin.orientation.w = 1.0
    msg.data = data.ravel().tolist()
    return msg


def pose(x: float, y: float, frame: str = "map") -> PoseStamped:
    p = PoseStamped()
    p.header.frame_id = frame
    p.pose.position.x, p.pose.position.y = float(x), float(y)
    p.pose.orientation.w = 1.0
    return p


def marker(x: float) -> MarkerArray:
    m = Marker(type=Marker.CUBE, ns="soak", id=1, action=Marker.ADD)
    m.header.frame_id = "map"
    m.pose.position.x, m.pose.position.y = x, -1.5
    m.pose.orientation.w = 1.0
    m.scale.x = m.scale.y = 0.3
    m.scale.z = 1.0
    return MarkerArray(markers=[m])


class Pending:
    """One request in flight: its expected codes and, once answered, its code."""

    def __init__(self, kind: str, expected: set[int]):
        self.kind, self.expected = kind, expected
        self.done = threading.Event()
        self.code: int | None = None
        self.handle = None
        self.action = False

    def answer(self, code: int) -> None:
        self.code = code
        self.done.set()


class Client:
    def __init__(self, context):
        self.node = rclpy.create_node("soak_client", context=context)
        self.pub_map = self.node.create_publisher(OccupancyGrid, "map", LATCHED)
        self.pub_obstacles = self.node.create_publisher(MarkerArray, "obstacles", 10)
        self.plan = self.node.create_client(PlanParetoSet, "planner/plan")
        self.action = ActionClient(self.node, ComputeParetoSet, "planner/compute_pareto_set")

    def call(self, kind, expected, goal, start=START, frame="map", budget=0.0) -> Pending:
        pending = Pending(kind, expected)
        request = PlanParetoSet.Request(use_start=True, max_planning_time=budget)
        request.start, request.goal = pose(*start, frame=frame), pose(*goal, frame=frame)
        future = self.plan.call_async(request)
        future.add_done_callback(lambda f: pending.answer(f.result().error_code))
        return pending

    def send(self, kind, expected, goal, start=START, preference="") -> Pending:
        pending = Pending(kind, expected)
        pending.action = preference == ""
        request = ComputeParetoSet.Goal(use_start=True, preference=preference)
        request.start, request.goal = pose(*start), pose(*goal)

        def accepted(future):
            pending.handle = future.result()
            pending.handle.get_result_async().add_done_callback(
                lambda f: pending.answer(f.result().result.error_code))
        self.action.send_goal_async(request).add_done_callback(accepted)
        return pending


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--requests", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    rng = random.Random(args.seed)
    context = Context()
    rclpy.init(context=context)
    planner = PlannerNode(context=context, parameter_overrides=[
        Parameter(k, value=v) for k, v in SETTINGS.items()])
    client = Client(context)
    executor = MultiThreadedExecutor(num_threads=THREADS, context=context)
    executor.add_node(planner)
    executor.add_node(client.node)
    stop = threading.Event()
    spinner = threading.Thread(target=lambda: [executor.spin_once(timeout_sec=0.05)
                                               for _ in iter(stop.is_set, True)], daemon=True)
    spinner.start()
    lost, wrong, counts = [], [], {}
    try:
        assert client.plan.wait_for_service(timeout_sec=DEADLINE)
        assert client.action.wait_for_server(timeout_sec=DEADLINE)
        client.pub_map.publish(grid(True))
        ok = {C.NONE}
        t_start = time.monotonic()
        while planner._inputs.grid is None and time.monotonic() - t_start < DEADLINE:
            stop.wait(0.01)
        gap, box_x, sent, rss_warm, samples = True, 6.0, 0, None, []
        t0 = time.monotonic()
        while sent < args.requests:
            if rss_warm is None and sent >= args.requests // 10:
                gc.collect()
                rss_warm = rss_mb()
            if sent >= len(samples) * args.requests // 4 and len(samples) < 4:
                gc.collect()
                samples.append(rss_mb())
            burst = []
            for _ in range(min(rng.randint(1, 4), args.requests - sent)):
                sent += 1
                r = rng.random()
                goal = rng.choice(GOALS)
                # Beyond the wall (x > 4.5 m) only through the gap.
                good = ok if gap or goal[0] < 3.5 else {C.NO_VALID_PATH}
                if r < 0.30:
                    budget = 0.05 if rng.random() < 0.2 else 0.0
                    burst.append(client.call("service", good | ({C.TIMEOUT} if budget else set()),
                                             goal, budget=budget))
                elif r < 0.50:
                    burst.append(client.send("action", good, goal))
                elif r < 0.70:
                    case = rng.randrange(5)
                    if case == 0:
                        burst.append(client.call("bad frame", {C.INVALID_REQUEST}, goal, frame="odom"))
                    elif case == 1:
                        burst.append(client.call("nan", {C.INVALID_REQUEST}, (math.nan, 1.0)))
                    elif case == 2:
                        burst.append(client.call("occupied", {C.START_OCCUPIED}, goal, start=(4.0, 1.0)))
                    elif case == 3:
                        burst.append(client.call("outside", {C.GOAL_OUTSIDE_MAP}, (20.0, 1.0)))
                    else:
                        burst.append(client.send("preference", {C.INVALID_REQUEST}, goal,
                                                 preference="fastest"))
                elif r < 0.80:
                    # A map change: wait for the earlier answers first (they were asked on
                    # the old map), then for the node to have taken the change.
                    for p in burst:
                        p.done.wait(DEADLINE)
                    version = planner._inputs.version
                    if rng.random() < 0.2:
                        gap = not gap
                        client.pub_map.publish(grid(gap))
                    else:
                        box_x = 6.0 if box_x != 6.0 else 8.0
                        client.pub_obstacles.publish(marker(box_x))
                    counts["map change"] = counts.get("map change", 0) + 1
                    deadline = time.monotonic() + DEADLINE
                    while planner._inputs.version == version and time.monotonic() < deadline:
                        stop.wait(0.005)
                    if planner._inputs.version == version:
                        lost.append("map change")
                elif r < 0.90:
                    first = client.send("preempted", good | {C.CANCELLED}, goal)
                    second = rng.choice(GOALS)
                    burst += [first, client.send("preempting", ok if gap or second[0] < 3.5
                                                 else {C.NO_VALID_PATH}, second)]
                    sent += 1
                else:
                    goal_run = client.send("cancelled", good | {C.CANCELLED}, goal)
                    deadline = time.monotonic() + DEADLINE
                    while goal_run.handle is None and time.monotonic() < deadline:
                        stop.wait(0.002)
                    if goal_run.handle is not None and goal_run.handle.accepted:
                        goal_run.handle.cancel_goal_async()
                    burst.append(goal_run)
            # A goal is preempted by any later goal of its burst (unless it finished first).
            goals = [p for p in burst if p.action]
            for p in goals[:-1]:
                p.expected = p.expected | {C.CANCELLED}
            for p in burst:
                counts[p.kind] = counts.get(p.kind, 0) + 1
                if not p.done.wait(DEADLINE):
                    lost.append(p.kind)
                elif p.code not in p.expected:
                    wrong.append((p.kind, p.code, sorted(p.expected)))
        elapsed = time.monotonic() - t0
        gc.collect()
        rss_end = rss_mb()
    finally:
        planner.shutdown()
        quiesce_executor(executor, [planner, client.node], THREADS)
        stop.set()
        spinner.join()
        executor.shutdown()
        planner.destroy_node()
        client.node.destroy_node()
        rclpy.try_shutdown(context=context)
    print(f"soak: {sent} requests in {elapsed:.1f} s ({', '.join(f'{k} {v}' for k, v in sorted(counts.items()))})")
    print(f"  lost responses: {len(lost)} {lost[:5]}")
    print(f"  wrong error codes: {len(wrong)} {wrong[:5]}")
    print(f"  RSS after warm-up {rss_warm:.1f} MB, at the end {rss_end:.1f} MB "
          f"(growth {rss_end - rss_warm:+.1f} MB); at 0/25/50/75 % of the requests "
          f"{' / '.join(f'{v:.1f}' for v in samples)} MB")
    return 1 if lost or wrong else 0


if __name__ == "__main__":
    sys.exit(main())
