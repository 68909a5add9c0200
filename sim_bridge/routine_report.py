"""The routine's report (``make run``): watches Node A's status and the simulator's ground
truth while the routine runs, then judges the end state from the ground truth and writes
``report.json`` and a top view of the room (PNG).

Per object: its place in the order, whether Node A says it picked and delivered it, which
table it truly stands on, its distance from that table's centre and its tilt; the robot's
path; the tables Node A detected against the true ones; how far each obstacle was pushed and
every contact of the robot with something it should not touch; time per phase (Node A's
account) and in total. It exits 0 only if every object stands upright on the table of its
colour. This is the simulator's side (it reads the scenario); the routine never sees it.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import rospy
from nav_msgs.msg import Odometry
from std_msgs.msg import String

from sim_bridge.scenario import load_room, load_scenario
from tiago_routine.models.object_catalog import load_catalog
from tiago_routine.srv import GetContacts, GetModelState

UPRIGHT_TILT = math.radians(10.0)  # an object tilted more than this has fallen over
PIXELS_PER_M = 60
MARGIN_M = 0.6
BGR = {"red": (40, 40, 210), "green": (40, 170, 40), "blue": (210, 80, 30)}


def true_poses(truth, catalog) -> dict[int, tuple]:
    """Each pickable object's ((x, y, z), (w, x, y, z)) from /sim/get_model_state."""
    poses = {}
    for tag_id in catalog.pickable_ids:
        state = truth(model_name=catalog[tag_id].name, relative_entity_name="world")
        p, q = state.pose.position, state.pose.orientation
        poses[tag_id] = ((p.x, p.y, p.z), (q.w, q.x, q.y, q.z))
    return poses


def obstacle_positions(truth, catalog) -> dict[str, tuple[float, float, float]]:
    """Each obstacle's (x, y, z) from /sim/get_model_state: what the routine must not knock."""
    positions = {}
    for tag_id in catalog.ids:
        if tag_id not in catalog.pickable_ids:
            p = truth(model_name=catalog[tag_id].name, relative_entity_name="world").pose.position
            positions[catalog[tag_id].name] = (p.x, p.y, p.z)
    return positions


def robot_contacts(contacts, catalog) -> list[dict]:
    """The robot's contacts with anything but the objects it is meant to hold (walls, tables,
    cones, obstacles), from /sim/get_contacts."""
    held = {catalog[i].name for i in catalog.pickable_ids}
    log = contacts(clear=False)
    return [
        {"robot": ours, "other": theirs, "first_s": round(first, 2), "steps": steps}
        for ours, theirs, first, steps in zip(
            log.robot_bodies, log.other_bodies, log.first_times, log.steps, strict=True
        )
        if theirs not in held
    ]


def judge(scenario, room, catalog, poses: dict[int, tuple]) -> list[dict]:
    """Where each pickable object truly ended: on which delivery table, how far from its
    centre, how tilted; ``correct`` when upright on the table of its colour."""
    radius, height = room.delivery_table["radius"], room.delivery_table["height"]
    verdicts = []
    for tag_id in catalog.pickable_ids:
        spec = catalog[tag_id]
        (x, y, z), (_qw, qx, qy, _qz) = poses[tag_id]
        tilt = math.acos(min(1.0, abs(1 - 2 * (qx * qx + qy * qy))))
        table = min(scenario.delivery_tables, key=lambda t: math.hypot(x - t.x, y - t.y))
        offset = math.hypot(x - table.x, y - table.y)
        on_table = offset < radius and z > height
        verdicts.append(
            {
                "id": tag_id,
                "name": spec.name,
                "colour": spec.colour,
                "final_position": [round(x, 4), round(y, 4), round(z, 4)],
                "on_table": table.colour if on_table else None,
                "error_from_table_centre_m": round(offset, 4) if on_table else None,
                "tilt_deg": round(math.degrees(tilt), 2),
                "correct": on_table and table.colour == spec.colour and tilt < UPRIGHT_TILT,
            }
        )
    return verdicts


def top_view(scenario, room, path: list[tuple[float, float]], detected: dict, verdicts, out):
    """The room from above: walls, pick-up table, true tables (filled) and detected ones
    (crosses), cones, the robot's path and the objects' final positions."""
    walls = np.array(list(room.walls.values()))
    x0, y0 = walls[:, [0, 2]].min() - MARGIN_M, walls[:, [1, 3]].min() - MARGIN_M
    x1, y1 = walls[:, [0, 2]].max() + MARGIN_M, walls[:, [1, 3]].max() + MARGIN_M
    width, height = int((x1 - x0) * PIXELS_PER_M), int((y1 - y0) * PIXELS_PER_M)
    image = np.full((height, width, 3), 255, np.uint8)

    def px(x: float, y: float) -> tuple[int, int]:
        return int((x - x0) * PIXELS_PER_M), int((y1 - y) * PIXELS_PER_M)

    thickness = max(1, int(room.wall_thickness * PIXELS_PER_M))
    for ax, ay, bx, by in walls:
        cv2.line(image, px(ax, ay), px(bx, by), (90, 90, 90), thickness)
    half = room.table_half
    tx, ty = scenario.pick_table
    cv2.rectangle(image, px(tx - half, ty + half), px(tx + half, ty - half), (120, 160, 200), -1)
    cone_r = int(room.cone["radius"] * PIXELS_PER_M)
    for cx, cy in scenario.cones:
        cv2.circle(image, px(cx, cy), cone_r, (120, 160, 200), -1)
    table_r = int(room.delivery_table["radius"] * PIXELS_PER_M)
    for table in scenario.delivery_tables:
        cv2.circle(image, px(table.x, table.y), table_r, BGR[table.colour], -1)
    for colour, (dx, dy) in detected.items():
        u, v = px(dx, dy)
        cv2.drawMarker(image, (u, v), (0, 0, 0), cv2.MARKER_TILTED_CROSS, 14, 2)
        cv2.putText(image, colour[0], (u + 6, v - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1)
    if len(path) > 1:
        points = np.array([px(x, y) for x, y in path], np.int32)
        cv2.polylines(image, [points], False, (0, 140, 255), 2)
    for verdict in verdicts:
        x, y, _ = verdict["final_position"]
        cv2.circle(image, px(x, y), 5, (0, 0, 0), -1)
        cv2.circle(image, px(x, y), 4, BGR[verdict["colour"]], -1)
    cv2.putText(image, f"{scenario.name}: path (orange), detected tables (x), objects (dots)",
                (10, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1)  # fmt: skip
    cv2.imwrite(str(out), image)


def main() -> None:
    rospy.init_node("routine_report", anonymous=True)
    seed = str(rospy.get_param("~seed", "") or "")
    scenario = load_scenario(
        rospy.get_param("~scenario", None) or None, seed=int(seed) if seed else None
    )
    out = Path(rospy.get_param("~output", "results"))
    node_a_report = Path(rospy.get_param("~node_a_report", str(out / "node_a.json")))
    timeout = float(rospy.get_param("~timeout", 3600.0))
    out.mkdir(parents=True, exist_ok=True)
    room, catalog = load_room(), load_catalog()
    path: list[tuple[float, float]] = []
    statuses: list[dict] = []
    began = time.monotonic()

    def on_truth(message: Odometry) -> None:
        p = message.pose.pose.position
        if not path or math.hypot(p.x - path[-1][0], p.y - path[-1][1]) > 0.05:
            path.append((p.x, p.y))

    def on_status(message: String) -> None:
        statuses.append(
            {"sim_s": round(rospy.Time.now().to_sec(), 1),
             "wall_s": round(time.monotonic() - began, 1), "status": message.data}
        )  # fmt: skip

    rospy.wait_for_service("/sim/get_model_state", timeout=120.0)
    truth = rospy.ServiceProxy("/sim/get_model_state", GetModelState)
    obstacles_before = obstacle_positions(truth, catalog)
    rospy.Subscriber("/sim/base_pose_ground_truth", Odometry, on_truth, queue_size=20)
    rospy.Subscriber("/node_a/status", String, on_status, queue_size=50)
    while not rospy.is_shutdown():
        if statuses and statuses[-1]["status"].startswith(("finished", "failed")):
            break
        if time.monotonic() - began > timeout:
            statuses.append({"status": f"failed: no end of the routine within {timeout:.0f} s"})
            break
        time.sleep(0.2)
    verdicts = judge(scenario, room, catalog, true_poses(truth, catalog))
    moved = {
        name: round(math.dist(before, after) * 1000, 1)
        for (name, before), after in zip(
            obstacles_before.items(), obstacle_positions(truth, catalog).values(), strict=True
        )
    }
    contacts = robot_contacts(rospy.ServiceProxy("/sim/get_contacts", GetContacts), catalog)
    account = json.loads(node_a_report.read_text()) if node_a_report.exists() else {}
    detected = {c: tuple(v) for c, v in account.get("tables", {}).items()}
    true_tables = {t.colour: (t.x, t.y) for t in scenario.delivery_tables}
    order = account.get("order", [])
    for verdict in verdicts:
        mine = next((o for o in account.get("objects", []) if o["id"] == verdict["id"]), {})
        verdict["position_in_order"] = (
            order.index(verdict["id"]) + 1 if verdict["id"] in order else None
        )
        verdict["picked"] = mine.get("picked")
        verdict["delivered_says_node_a"] = mine.get("delivered")
        verdict["reason"] = mine.get("reason", "")
    report = {
        "scenario": scenario.name,
        "extra_points": account.get("extra_points"),
        "order": order,
        "success": all(v["correct"] for v in verdicts) and len(order) == len(verdicts),
        "objects": sorted(verdicts, key=lambda v: v["position_in_order"] or 99),
        "tables_detected": {
            c: {
                "detected": [round(v, 3) for v in detected[c]],
                "true": list(true_tables[c]),
                "error_m": round(math.dist(detected[c], true_tables[c]), 4),
            }
            for c in detected
            if c in true_tables
        },
        "tables_source": account.get("tables_source"),
        "obstacles_moved_mm": moved,
        "robot_contacts": contacts,
        "phases": account.get("phases", {}),
        "routine_sim_s": statuses[-1].get("sim_s") if statuses else None,
        "routine_wall_s": round(time.monotonic() - began, 1),
        "statuses": statuses,
        "steps": account.get("steps", []),
        "legs": account.get("legs", []),  # each navigation's sim s, and whether passed
    }
    (out / "report.json").write_text(json.dumps(report, indent=2))
    top_view(scenario, room, path, detected, verdicts, out / "routine.png")
    print(f"[report] {scenario.name}: order {order}, "
          f"{'SUCCESS' if report['success'] else 'FAILURE'} in {report['routine_sim_s']} s sim, "
          f"{report['routine_wall_s']} s wall")  # fmt: skip
    for v in report["objects"]:
        where = f"on the {v['on_table']} table" if v["on_table"] else "not on a delivery table"
        error = v["error_from_table_centre_m"]
        print(f"[report]   {v['position_in_order']}. {v['name']}: picked {v['picked']}, {where}"
              + (f", {error * 1000:.0f} mm from its centre" if error is not None else "")
              + f", tilt {v['tilt_deg']} deg {'OK' if v['correct'] else 'WRONG'}"
              + (f" ({v['reason']})" if v["reason"] else ""))  # fmt: skip
    print(f"[report]   obstacles moved (mm): {moved}; robot contacts: "
          + (", ".join(f"{c['robot']}-{c['other']} at {c['first_s']} s" for c in contacts)
             or "none"))  # fmt: skip
    for name, phase in report["phases"].items():
        print(f"[report]   {name}: {phase['sim']:.1f} s sim, {phase['wall']:.1f} s wall")
    print(f"[report] -> {out / 'report.json'}, {out / 'routine.png'}")
    sys.exit(0 if report["success"] else 1)


if __name__ == "__main__":
    main()
