"""What `ros2 run moea_planner planner_node` relies on, and the node as a separate process.

Issue 3 tests (h) and (i). The ros2 CLI is not available as a wheel, so (h) resolves the
executable the way ros2run does (ament index prefix + lib/<package>/<executable>) and (i)
starts that very file as a subprocess.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from moea_planner_interfaces.srv import PlanParetoSet

from ros_support import TIMEOUT, Probe, Spinner, poses_xy

pytestmark = pytest.mark.ros


@pytest.fixture
def ament_prefix_path(monkeypatch):
    """The wheels install into this interpreter's prefix; a sourced workspace sets its own."""
    if not os.environ.get("AMENT_PREFIX_PATH"):
        monkeypatch.setenv("AMENT_PREFIX_PATH", sys.prefix)


def _executable() -> Path:
    from ament_index_python.packages import get_package_prefix

    return Path(get_package_prefix("moea_planner"), "lib", "moea_planner", "planner_node")


def test_ament_index_layout_for_ros2_run(ament_prefix_path):
    """(h) the package marker, the executable in lib/moea_planner/, share/ files."""
    from ament_index_python.packages import get_package_share_directory

    exe = _executable()
    assert exe.is_file() and os.access(exe, os.X_OK), f"{exe} missing or not executable"
    share = Path(get_package_share_directory("moea_planner"))
    assert (share / "package.xml").is_file()
    assert (share / "config" / "planner.yaml").is_file()
    get_package_share_directory("moea_planner_interfaces")


@pytest.mark.slow
def test_planner_node_subprocess_serves_plan_and_exits_on_sigint(ament_prefix_path, ros_context):
    """(i) start the installed executable with the shipped params file, call ~/plan from
    this process, then SIGINT: it exits cleanly with status 0."""
    from ament_index_python.packages import get_package_share_directory

    params = Path(get_package_share_directory("moea_planner"), "config", "planner.yaml")
    cmd = [str(_executable()), "--ros-args", "--params-file", str(params),
           "-p", "workspace:=[0.0, 0.0, 10.0, 10.0]", "-p", "generations:=3",
           "-p", "population_size:=10", "-p", "safety_grid:=40", "-p", "seed:=1"]
    proc = subprocess.Popen(cmd, env=dict(os.environ), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    probe = Probe(ros_context)
    spinner = Spinner(ros_context, probe)
    try:
        assert probe.plan_client.wait_for_service(timeout_sec=TIMEOUT), "service not found"
        request = PlanParetoSet.Request(use_start=True)
        request.start.header.frame_id = request.goal.header.frame_id = "map"
        request.start.pose.position.x, request.start.pose.position.y = 1.0, 1.0
        request.goal.pose.position.x, request.goal.pose.position.y = 9.0, 9.0
        # A request sent right after discovery can be lost while the server's reply writer
        # still matches this client's reader (a DDS discovery race, not the node's): re-send.
        response = None
        for _ in range(3):
            response = probe.call(probe.plan_client, request, timeout=TIMEOUT / 3)
            if response is not None:
                break
        assert response is not None and response.error_code == PlanParetoSet.Response.NONE, \
            response and response.error_msg
        assert response.pareto_set.generations == 3
        xy = poses_xy(response.pareto_set.paths[0].path)
        assert tuple(xy[0]) == (1.0, 1.0) and tuple(xy[-1]) == (9.0, 9.0)
    finally:
        spinner.close()
        probe.destroy_node()
        proc.send_signal(signal.SIGINT)
        try:
            output, _ = proc.communicate(timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            proc.kill()
            output, _ = proc.communicate()
    assert proc.returncode == 0, output
    assert "plan 1 (service): " in output and "Traceback" not in output, output


#: Import name -> package.xml key, for the modules that are not ROS packages themselves.
ROSDEP_KEYS = {"numpy": "python3-numpy", "scipy": "python3-scipy", "shapely": "python3-shapely",
               "yaml": "python3-yaml", "matplotlib": "python3-matplotlib", "PIL": "python3-pil"}
#: What rclpy's sub-packages import at run time (their own messages).
IMPLIED = {"rclpy.action": {"action_msgs"}, "rclpy.lifecycle": {"lifecycle_msgs"}}


def test_package_xml_declares_every_runtime_import():
    """Issue 20 item 7: every module moea_planner/ imports (besides the standard library and
    itself) is an exec_depend of package.xml, under its rosdep key."""
    import ast
    import re

    root = Path(__file__).resolve().parents[1]
    declared = set(re.findall(r"<exec_depend>([^<]+)</exec_depend>",
                              (root / "package.xml").read_text()))
    needed = set()
    for source in (root / "moea_planner").rglob("*.py"):
        for node in ast.walk(ast.parse(source.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module] if isinstance(node, ast.ImportFrom) and node.level == 0
                     and node.module else [])
            for name in names:
                top = name.split(".")[0]
                if top in sys.stdlib_module_names or top in ("moea_planner", "__future__"):
                    continue
                needed.add(ROSDEP_KEYS.get(top, top))
                for prefix, implied in IMPLIED.items():
                    if name == prefix or name.startswith(prefix + "."):
                        needed |= implied
    assert needed - declared == set(), f"package.xml lacks {sorted(needed - declared)}"
    assert "moocore" not in declared and "python3-moocore" not in declared
