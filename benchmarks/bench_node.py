"""Benchmark of the ROS node: service round trip vs. the core's own time, and map conversion.

1. Starts ``planner_node`` as a separate process (``python -m moea_planner.ros.node``) with
   the paper's default MOEA settings, sends the benchmark map's obstacles as LINE_STRIP
   markers (workspace = its border's bounds), then calls ``~/plan`` for scenario E
   ``--runs`` times. Prints the median round trip, the median planning time the node reports
   (``ParetoSet.planning_time`` = the core's ``PlanResult.elapsed_s``), the round trip's
   excess over the core time, and that excess without this Python client's own decoding of
   the response (timed after each call on the same bytes). Because that subtraction of noisy
   figures is imprecise, it also times the node's own work directly: the same plan's result
   turned into a ParetoSet and serialised, as a share of its planning time. Target: node
   overhead <= 10 %.
2. Times OccupancyGrid -> polygons for square grids of the same map rasterised at 1000 x 1000
   and 4000 x 4000 cells: ``grid_from_msg`` (int8 view of the message) +
   ``occupancy_to_polygons``, and the full ``grid_world`` (World with its unions) the worker
   builds. Target: 4000 x 4000 <= 1 s. Median of ``--repeats`` runs each.

3. ``--first-answer`` (issue 18): the node's first answer after a new map. The node runs in
   its own process (paper defaults, robot radius 0.2 m, seed 1); for each of nav2's depot and
   TurtleBot3's tb3_world (../shared/maps/nav2/, map_server YAML + PGM sent as an
   OccupancyGrid), alternating so that every grid is a new map, the client publishes the
   grid and sends a request as soon as the node has logged the grid's arrival (sent at once,
   a request can overtake the grid, which is another topic): ``~/plan`` without a budget, or
   a ``~/compute_pareto_set`` goal with ``max_planning_time`` 1.0 s. Reported: the time from
   publishing the map to the answer, and the preparation time of the node's
   ``map ready`` log line. Target: <= 1.5 s.

The map of 1 and 2 is ../shared/maps/potholes.txt (not part of the project): pass ``--map
PATH`` or set MOEA_PLANNER_SHARED_MAPS to the directory holding it. DDS stays on this machine
(ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, random ROS_DOMAIN_ID unless one is set).

    .venv/bin/python benchmarks/bench_node.py [--runs 5] [--map PATH]
    .venv/bin/python benchmarks/bench_node.py --first-answer [--repeats 3]
"""
from __future__ import annotations

import argparse
import os
import random
import statistics
import subprocess
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(1, 101)))

import numpy as np  # noqa: E402
import rclpy  # noqa: E402
import shapely  # noqa: E402
from geometry_msgs.msg import Point  # noqa: E402
from moea_planner_interfaces.srv import PlanParetoSet  # noqa: E402
from nav_msgs.msg import OccupancyGrid  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

from std_msgs.msg import Header  # noqa: E402

from moea_planner.core import plan  # noqa: E402
from moea_planner.core.occupancy import grid_world, occupancy_to_polygons  # noqa: E402
from moea_planner.maps import load_map  # noqa: E402
from moea_planner.ros.conversions import grid_from_msg, pareto_set_msg  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENARIO_E = ((120.0, 120.0), (1800.0, 1800.0))


def find_map(arg: str | None) -> Path:
    if arg:
        return Path(arg)
    env = os.environ.get("MOEA_PLANNER_SHARED_MAPS")
    base = Path(env) if env else ROOT.parent / "shared" / "maps"
    path = base / "potholes.txt"
    if not path.is_file():
        sys.exit(f"benchmark map not found at {path}: pass --map or set MOEA_PLANNER_SHARED_MAPS")
    return path


def obstacle_markers(world) -> MarkerArray:
    out = MarkerArray()
    for k, poly in enumerate(world.original_obstacles):
        m = Marker(ns="potholes", id=k, type=Marker.LINE_STRIP, action=Marker.ADD)
        m.header.frame_id = "map"
        m.pose.orientation.w = 1.0
        m.points = [Point(x=float(x), y=float(y)) for x, y in np.asarray(poly.exterior.coords)[:-1]]
        out.markers.append(m)
    return out


def plan_request() -> PlanParetoSet.Request:
    request = PlanParetoSet.Request(use_start=True)
    for pose, (x, y) in ((request.start, SCENARIO_E[0]), (request.goal, SCENARIO_E[1])):
        pose.header.frame_id = "map"
        pose.pose.position.x, pose.pose.position.y = x, y
        pose.pose.orientation.w = 1.0
    return request


@contextmanager
def planner_and_client(node_args: list[str], client_name: str, quiet: bool = False):
    """Start ``planner_node`` in its own process with ``node_args`` (after ``--ros-args``) and a
    client node spun in a thread of this one; yield (client node, stop event); tear both down."""
    cmd = [sys.executable, "-m", "moea_planner.ros.node", "--ros-args", *node_args]
    out = subprocess.DEVNULL if quiet else None
    proc = subprocess.Popen(cmd, env=dict(os.environ), stdout=out, stderr=out)
    context = Context()
    rclpy.init(context=context)
    node = rclpy.create_node(client_name, context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    stop = threading.Event()
    spinner = threading.Thread(target=lambda: [executor.spin_once(timeout_sec=0.05)
                                               for _ in iter(stop.is_set, True)], daemon=True)
    spinner.start()
    try:
        yield node, stop
    finally:
        stop.set()
        spinner.join()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        proc.terminate()
        proc.wait(timeout=10)


def bench_service(map_path: Path, runs: int) -> None:
    spec = load_map(map_path)
    xmin, ymin, xmax, ymax = spec.world.bounds
    node_args = ["-p", f"workspace:=[{xmin}, {ymin}, {xmax}, {ymax}]", "-p", "seed:=1",
                 "--log-level", "warn"]
    with planner_and_client(node_args, "bench_node_client") as (node, stop):
        client = node.create_client(PlanParetoSet, "planner/plan")
        publisher = node.create_publisher(MarkerArray, "obstacles", 10)
        if not client.wait_for_service(timeout_sec=60.0):
            sys.exit("planner_node did not come up")
        deadline = time.monotonic() + 30.0
        while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
            stop.wait(0.01)
        markers = obstacle_markers(spec.world)
        straight = float(np.hypot(*np.subtract(*SCENARIO_E)))

        def call() -> tuple[float, PlanParetoSet.Response]:
            done = threading.Event()
            t0 = time.perf_counter()
            future = client.call_async(plan_request())
            future.add_done_callback(lambda _: done.set())
            if not done.wait(600.0):
                sys.exit("no response within 600 s")
            return time.perf_counter() - t0, future.result()

        for _ in range(20):   # the markers are volatile: re-send until the node has them
            publisher.publish(markers)
            first, response = call()
            if response.error_code == 0 and response.pareto_set.paths[0].length > straight + 1:
                break
        else:
            sys.exit(f"the node did not take the obstacles: {response.error_msg}")
        trips, cores, sizes, decodes = [], [], [], []
        for _ in range(runs):
            rtt, response = call()
            assert response.error_code == 0, response.error_msg
            t = response.pareto_set.planning_time
            trips.append(rtt)
            cores.append(t.sec + t.nanosec * 1e-9)
            sizes.append(len(response.pareto_set.paths))
            # What this Python client spent turning the response bytes back into objects
            # (rclpy does it before the future completes; a C++ client builds no Python
            # objects), timed right after the call on the same bytes.
            data = serialize_message(response)
            t0 = time.perf_counter()
            deserialize_message(data, PlanParetoSet.Response)
            decodes.append(time.perf_counter() - t0)
        rtt, core = statistics.median(trips), statistics.median(cores)
        overhead = [(a - b) / b for a, b in zip(trips, cores)]
        client = statistics.median(decodes)
        node_share = [(a - b - d) / b for a, b, d in zip(trips, cores, decodes)]
        poses = sum(len(p.path.poses) for p in response.pareto_set.paths)
        print(f"~/plan round trip, {map_path.name} scenario E, paper defaults "
              f"(80 x 100, seed 1), {runs} runs, node in its own process:")
        print(f"  round trip median {rtt:.3f} s; core plan() median {core:.3f} s; "
              f"round-trip overhead median {statistics.median(overhead) * 100:.1f} % "
              f"(per run {', '.join(f'{o * 100:.1f}' for o in overhead)} %)")
        print(f"  of which this Python client's deserialisation of the {len(data) / 1e6:.2f} MB "
              f"response ({poses} poses): median {client:.3f} s; node overhead without it: median "
              f"{statistics.median(node_share) * 100:.1f} % (per run "
              f"{', '.join(f'{o * 100:.1f}' for o in node_share)} %; target <= 10 %)")
        print(f"  Pareto set sizes {sizes}; first call incl. World build from "
              f"{len(markers.markers)} markers: {first:.3f} s")
        bench_conversion(spec.world)


def bench_conversion(world, repeats: int = 5) -> None:
    """The node's own work on a result, timed directly in this process: the same plan
    (scenario E, seed 1) turned into a ParetoSet and serialised as the ~/plan response."""
    result = plan(world, *SCENARIO_E, rng=1)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        response = PlanParetoSet.Response(pareto_set=pareto_set_msg(result, Header(frame_id="map")))
        serialize_message(response)
        times.append(time.perf_counter() - t0)
    work = statistics.median(times)
    print(f"  node-side conversion measured directly (ParetoSet build + serialisation, median of "
          f"{repeats}): {work:.3f} s = {work / result.elapsed_s * 100:.1f} % of that plan's "
          f"{result.elapsed_s:.3f} s (target <= 10 %)")


def rasterise(world, cells: int) -> OccupancyGrid:
    """OccupancyGrid of the world's obstacles, cells x cells over its bounds (cell centres)."""
    xmin, ymin, xmax, ymax = world.bounds
    resolution = (xmax - xmin) / cells
    centres = xmin + (np.arange(cells) + 0.5) * resolution
    data = np.zeros((cells, cells), dtype=np.int8)
    obstacles = shapely.union_all(world.original_obstacles)
    shapely.prepare(obstacles)
    for r in range(cells):   # row by row keeps memory flat for 4000 x 4000
        y = ymin + (r + 0.5) * resolution
        data[r] = np.where(shapely.contains_xy(obstacles, centres, np.full(cells, y)), 100, 0)
    msg = OccupancyGrid()
    msg.header.frame_id = "map"
    msg.info.resolution = resolution
    msg.info.width = msg.info.height = cells
    msg.info.origin.position.x, msg.info.origin.position.y = xmin, ymin
    msg.info.origin.orientation.w = 1.0
    msg.data = data.ravel().tobytes()
    return msg


def bench_grids(map_path: Path, sizes: list[int], repeats: int) -> None:
    world = load_map(map_path).world
    print(f"OccupancyGrid -> polygons ({map_path.name} rasterised), median of {repeats}:")
    for cells in sizes:
        msg = rasterise(world, cells)
        polys_t, world_t = [], []
        for _ in range(repeats):
            t0 = time.perf_counter()
            grid = grid_from_msg(msg, "map")
            polygons = occupancy_to_polygons(grid.data >= 65, grid.resolution, grid.origin)
            polys_t.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            grid_world(grid.data, grid.resolution, grid.origin)
            world_t.append(time.perf_counter() - t0)
        vertices = sum(len(p.exterior.coords) - 1 for p in polygons)
        print(f"  {cells} x {cells}: grid_from_msg + occupancy_to_polygons "
              f"{statistics.median(polys_t):.3f} s ({len(polygons)} polygons, {vertices} "
              f"vertices); grid_world (World incl. unions) {statistics.median(world_t):.3f} s"
              + ("  (target <= 1 s)" if cells == 4000 else ""))


#: map -> (start, goal) of the first-answer benchmark (far apart, clearance > 0.4 m).
FIRST_ANSWER_CASES = {"depot": ((2.0, 2.0), (28.0, 13.0)),
                      "tb3_world": ((-0.5, -1.8), (0.5, 1.8))}


def occupancy_msg(yaml_path: Path) -> OccupancyGrid:
    """A map_server YAML + PGM as the OccupancyGrid map_server publishes (trinary mode:
    100 above occupied_thresh, 0 below free_thresh, -1 between; row 0 = the bottom)."""
    import yaml
    from PIL import Image

    doc = yaml.safe_load(yaml_path.read_text())
    pixels = np.asarray(Image.open(yaml_path.parent / doc["image"]).convert("L"), dtype=float)
    p = pixels / 255.0 if doc.get("negate", 0) else (255.0 - pixels) / 255.0
    data = np.full(p.shape, -1, dtype=np.int8)
    data[p > doc["occupied_thresh"]] = 100
    data[p < doc["free_thresh"]] = 0
    msg = OccupancyGrid()
    msg.header.frame_id = "map"
    msg.info.resolution = float(doc["resolution"])
    msg.info.height, msg.info.width = data.shape
    msg.info.origin.position.x, msg.info.origin.position.y = map(float, doc["origin"][:2])
    msg.info.origin.orientation.w = 1.0
    msg.data = np.flipud(data).ravel().tobytes()
    return msg


def _seconds(duration) -> float:
    return duration.sec + duration.nanosec * 1e-9


def bench_first_answer(maps_dir: Path, repeats: int) -> None:
    from action_msgs.msg import GoalStatus
    from moea_planner_interfaces.action import ComputeParetoSet
    from rcl_interfaces.msg import Log
    from rclpy.action import ActionClient
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    grids = {name: occupancy_msg(maps_dir / f"{name}.yaml") for name in FIRST_ANSWER_CASES}
    ready_lines: list[tuple[float, str]] = []
    received: list[float] = []

    def on_log(m: Log) -> None:
        if m.name != "planner":
            return
        if m.msg.startswith("map ready"):
            ready_lines.append((time.monotonic(), m.msg))
        elif m.msg.startswith("map: "):
            received.append(time.monotonic())
    node_args = ["-p", "robot_radius:=0.2", "-p", "seed:=1"]
    with planner_and_client(node_args, "bench_first_answer", quiet=True) as (node, stop):
        node.create_subscription(Log, "/rosout", on_log,
                                 QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
        publisher = node.create_publisher(OccupancyGrid, "map", latched)
        client = node.create_client(PlanParetoSet, "planner/plan")
        action = ActionClient(node, ComputeParetoSet, "planner/compute_pareto_set")
        if not (client.wait_for_service(timeout_sec=60.0) and action.wait_for_server(timeout_sec=60.0)):
            sys.exit("planner_node did not come up")
        deadline = time.monotonic() + 30.0
        while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
            stop.wait(0.01)

        def request(name: str, mode: str):
            (sx, sy), (gx, gy) = FIRST_ANSWER_CASES[name]
            done = threading.Event()
            out = {}
            if mode == "service":
                req = PlanParetoSet.Request(use_start=True)
            else:
                req = ComputeParetoSet.Goal(use_start=True, max_planning_time=1.0)
            for pose, x, y in ((req.start, sx, sy), (req.goal, gx, gy)):
                pose.header.frame_id = "map"
                pose.pose.position.x, pose.pose.position.y = x, y
                pose.pose.orientation.w = 1.0
            if mode == "service":
                f = client.call_async(req)
                f.add_done_callback(lambda f: (out.update(
                    code=f.result().error_code, paths=len(f.result().pareto_set.paths),
                    planned=_seconds(f.result().pareto_set.planning_time),
                    t=time.monotonic()), done.set()))
            else:
                def accepted(f):
                    f.result().get_result_async().add_done_callback(lambda r: (out.update(
                        code=r.result().result.error_code,
                        paths=len(r.result().result.pareto_set.paths),
                        planned=_seconds(r.result().result.pareto_set.planning_time),
                        ok=r.result().status == GoalStatus.STATUS_SUCCEEDED,
                        t=time.monotonic()), done.set()))
                action.send_goal_async(req).add_done_callback(accepted)
            return done, out

        rows = []
        order = [name for _ in range(repeats) for name in FIRST_ANSWER_CASES]
        for mode in ("service", "action, budget 1 s"):
            for name in order:
                seen, got = len(ready_lines), len(received)
                t0 = time.monotonic()
                publisher.publish(grids[name])
                # DDS does not order a service request after a message on another topic: a
                # request sent at once may overtake the grid and be planned on the old map.
                # So it goes as soon as the node logs that the grid arrived (before preparing).
                wait = time.monotonic() + 10.0
                while len(received) == got and time.monotonic() < wait:
                    stop.wait(0.001)
                sent = time.monotonic()
                done, out = request(name, "service" if mode == "service" else "action")
                if not done.wait(120.0):
                    sys.exit(f"no answer on {name}")
                wait = time.monotonic() + 5.0
                while len(ready_lines) == seen and time.monotonic() < wait:
                    stop.wait(0.01)
                line = ready_lines[seen][1] if len(ready_lines) > seen else "(no map ready line)"
                prepared = line.split("prepared in ")[1].split(" s")[0] if "prepared in" in line else "?"
                rows.append((mode, name, out["t"] - t0, out["code"], out["paths"], prepared, line,
                             sent - t0, out["planned"]))
        print("First answer after a new map (node in its own process, paper defaults, robot "
              "radius 0.2 m; time from publishing the OccupancyGrid to the answer; target <= 1.5 s):")
        for mode in ("service", "action, budget 1 s"):
            for name in FIRST_ANSWER_CASES:
                mine = [r for r in rows if r[0] == mode and r[1] == name]
                times = [r[2] for r in mine]
                print(f"  {mode:>18} {name:>10}: median {statistics.median(times):.3f} s "
                      f"(runs {', '.join(f'{t:.3f}' for t in times)}); codes "
                      f"{sorted({r[3] for r in mine})}; paths {[r[4] for r in mine]}; map ready "
                      f"after {', '.join(r[5] for r in mine)} s; request sent after "
                      f"{', '.join(f'{r[7]:.3f}' for r in mine)} s; planning_time "
                      f"{', '.join(f'{r[8]:.3f}' for r in mine)} s")
        print(f"  e.g. {rows[0][6]}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--map", help="potholes.txt (default: ../shared/maps or "
                        "$MOEA_PLANNER_SHARED_MAPS)")
    parser.add_argument("--runs", type=int, default=5, help="service calls timed (>= 5)")
    parser.add_argument("--repeats", type=int, default=3, help="timings per grid size")
    parser.add_argument("--grid-sizes", type=int, nargs="+", default=[1000, 4000])
    parser.add_argument("--skip-service", action="store_true")
    parser.add_argument("--first-answer", action="store_true",
                        help="only the first answer after a new map (depot, tb3_world)")
    parser.add_argument("--maps-dir", default=str(ROOT.parent / "shared" / "maps" / "nav2"))
    args = parser.parse_args()
    if args.first_answer:
        bench_first_answer(Path(args.maps_dir), args.repeats)
        return
    map_path = find_map(args.map)
    if not args.skip_service:
        bench_service(map_path, max(args.runs, 5))
    bench_grids(map_path, args.grid_sizes, args.repeats)


if __name__ == "__main__":
    main()
