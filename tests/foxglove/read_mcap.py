"""Read a run's run.mcap back with the official `mcap` library and check it against the run's
trace.csv: channels, schema names and encodings, message counts against the trace's rows and
rates, monotonic timestamps, every payload decoded and validated against its channel's JSON
Schema, joint positions equal to the CSV's, and the TCP composed from /tf equal to the CSV's.

    python read_mcap.py RUN_DIR     (RUN_DIR holds run.mcap and trace.csv from `rtlplan run --out`)

Exits non-zero with the first failed check. Used by scripts/mcap-check.sh.
"""

import csv
import json
import math
import sys
from pathlib import Path

import jsonschema
from mcap.reader import make_reader

EXPECTED = {
    "/tf": "foxglove.FrameTransforms",
    "/joint_states": "rtlplan.JointStates",
    "/tcp": "rtlplan.Cartesian",
    "/scene": "foxglove.SceneUpdate",
    "/planner": "rtlplan.Planner",
    "/barriers": "rtlplan.Barriers",
    "/log": "foxglove.Log",
    "/robot_description": "std_msgs/String",
}
PER_ROW = ["/tf", "/joint_states", "/tcp", "/planner", "/barriers"]
checks = 0


def check(cond, what):
    global checks
    checks += 1
    if not cond:
        sys.exit(f"read_mcap: FAILED: {what}")


def qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def qrot(q, v):
    x, y, z, _ = qmul(qmul(q, (v[0], v[1], v[2], 0.0)), (-q[0], -q[1], -q[2], q[3]))
    return (x, y, z)


def tcp_from_tf(transforms, tip="panda_hand_tcp"):
    by_child = {t["child_frame_id"]: t for t in transforms}
    chain = []
    cur = tip
    while cur in by_child:
        chain.append(by_child[cur])
        cur = by_child[cur]["parent_frame_id"]
    check(cur == "panda_link0", f"/tf chain from {tip} ends at {cur}, not panda_link0")
    pos, rot = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)
    for t in reversed(chain):
        tr = t["translation"]
        d = qrot(rot, (tr["x"], tr["y"], tr["z"]))
        pos = (pos[0] + d[0], pos[1] + d[1], pos[2] + d[2])
        r = t["rotation"]
        rot = qmul(rot, (r["x"], r["y"], r["z"], r["w"]))
    return pos


def main(run_dir):
    run_dir = Path(run_dir)
    with open(run_dir / "trace.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    check(len(rows) > 10, f"trace.csv has {len(rows)} rows")

    with open(run_dir / "run.mcap", "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        check(summary is not None, "the file has a summary section")
        topics = {c.topic: c for c in summary.channels.values()}
        check(set(topics) == set(EXPECTED), f"channels {sorted(topics)}")
        validators = {}
        for topic, schema_name in EXPECTED.items():
            ch = topics[topic]
            schema = summary.schemas[ch.schema_id]
            check(schema.name == schema_name, f"{topic}: schema {schema.name}")
            check(schema.encoding == "jsonschema", f"{topic}: schema encoding {schema.encoding}")
            check(ch.message_encoding == "json", f"{topic}: message encoding {ch.message_encoding}")
            validators[topic] = jsonschema.Draft202012Validator(json.loads(schema.data))

        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        check("rtlplan" in meta, "metadata record `rtlplan`")
        trace_hz = int(meta["rtlplan"]["trace_hz"])
        scene_hz = int(meta["rtlplan"]["scene_hz"])
        check(trace_hz > 0 and trace_hz % scene_hz == 0, f"rates {trace_hz} / {scene_hz} Hz")
        for topic in PER_ROW:
            check(topics[topic].metadata.get("rate_hz") == str(trace_hz), f"{topic} rate_hz")
        attachments = {a.name: a for a in reader.iter_attachments()}
        check("panda.urdf" in attachments, "attachment panda.urdf")
        urdf = attachments["panda.urdf"].data.decode()
        check("<robot" in urdf and "panda_joint7" in urdf, "the attachment is the Panda URDF")

        counts = summary.statistics.channel_message_counts
        by_topic = {t: counts.get(c.id, 0) for t, c in topics.items()}
        n = len(rows)
        for topic in PER_ROW:
            check(by_topic[topic] == n, f"{topic}: {by_topic[topic]} messages for {n} trace rows")
        every = trace_hz // scene_hz
        check(by_topic["/scene"] == math.ceil(n / every), f"/scene: {by_topic['/scene']} messages")
        check(by_topic["/robot_description"] == 1, "one robot description")
        check(by_topic["/log"] >= 1, "the run's notifications are on /log")

        period_ns = 1_000_000_000 // trace_hz
        last = {}
        seen = {t: 0 for t in EXPECTED}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            topic = channel.topic
            data = json.loads(message.data)
            errors = list(validators[topic].iter_errors(data))
            check(not errors, f"{topic} #{seen[topic]}: {errors[:1]}")
            prev = last.get(topic)
            if topic in PER_ROW:
                if prev is not None:
                    check(message.log_time - prev == period_ns,
                          f"{topic}: step {message.log_time - prev} ns, expected {period_ns}")
                row = rows[seen[topic]]
                check(abs(message.log_time / 1e9 - float(row["t_s"])) < 1e-4,
                      f"{topic} #{seen[topic]}: time {message.log_time} vs CSV {row['t_s']}")
                stamp = data.get("timestamp") or data["transforms"][0]["timestamp"]
                check(stamp["sec"] * 1_000_000_000 + stamp["nsec"] == message.log_time,
                      f"{topic}: payload timestamp equals log time")
                if topic == "/joint_states":
                    for j in range(7):
                        q_csv = float(row[f"q{j + 1}"])
                        check(abs(data["position_rad"][j] - q_csv) < 1e-6,
                              f"row {seen[topic]} q{j + 1}: MCAP {data['position_rad'][j]} vs CSV {q_csv}")
                    check(len(data["velocity_rad_s"]) == 7 and len(data["effort_nm"]) == 7,
                          "velocities and torques of 7 joints")
                if topic == "/tf":
                    p = tcp_from_tf(data["transforms"])
                    for k, c in enumerate("xyz"):
                        check(abs(p[k] - float(row[c])) < 1e-5,
                              f"row {seen[topic]}: TCP {c} from /tf {p[k]} vs CSV {row[c]}")
            else:
                check(prev is None or message.log_time >= prev, f"{topic}: time goes back")
            if topic == "/scene":
                ids = {e["id"] for e in data["entities"]}
                check(data["deletions"][0]["type"] == 1, "each scene update replaces the last")
                check("board" in ids or any(i.startswith("solid/") for i in ids), "the scene has geometry")
            if topic == "/robot_description":
                check(data["data"] == urdf, "/robot_description carries the URDF")
            last[topic] = message.log_time
            seen[topic] += 1
        for topic in EXPECTED:
            check(seen[topic] == by_topic[topic], f"{topic}: read {seen[topic]} of {by_topic[topic]}")
    print(f"read_mcap: {run_dir / 'run.mcap'}: {n} rows at {trace_hz} Hz, "
          f"{sum(by_topic.values())} messages on {len(topics)} channels; {checks} checks passed")


if __name__ == "__main__":
    main(sys.argv[1])
