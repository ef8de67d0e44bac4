"""Writes a trajectory CSV (t_s, x_m, y_m, yaw_rad: `pathreel run --trace`) as ROS 2 bags with
rosbags, without ROS: OUT/odom_mcap/ (MCAP storage) and OUT/odom_sqlite3/ (SQLite storage).

Topics: /odom nav_msgs/msg/Odometry (odom -> base_link) at every row, /amcl_pose
geometry_msgs/msg/PoseWithCovarianceStamped (map) at every 4th row, and /tf with map -> odom
(identity but for --odom-offset) and odom -> base_link, so a reader can compose map -> base_link.

usage: bag_from_csv.py TRACE.csv OUT [--stamp-offset S] [--version 8|9] [--swap N]
  --stamp-offset S   add S seconds to every stamp (epoch-like stamps)
  --swap N           receive /odom message N+1 before message N (their stamps unchanged)
  --odom-offset X    put odom X metres along map's x (and take it off odom -> base_link)
"""
import argparse
import csv
import math
import shutil
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("csv")
    parser.add_argument("out")
    parser.add_argument("--stamp-offset", type=float, default=0.0)
    parser.add_argument("--version", type=int, default=8)
    parser.add_argument("--swap", type=int, default=-1)
    parser.add_argument("--odom-offset", type=float, default=0.0)
    args = parser.parse_args()

    rows = []
    with open(args.csv, newline="") as f:
        for row in csv.DictReader(f):
            rows.append(tuple(float(row[k]) for k in ("t_s", "x_m", "y_m", "yaw_rad")))

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    Time = T["builtin_interfaces/msg/Time"]
    Header = T["std_msgs/msg/Header"]
    Point = T["geometry_msgs/msg/Point"]
    Quaternion = T["geometry_msgs/msg/Quaternion"]
    Pose = T["geometry_msgs/msg/Pose"]
    Vector3 = T["geometry_msgs/msg/Vector3"]
    Twist = T["geometry_msgs/msg/Twist"]
    PoseCov = T["geometry_msgs/msg/PoseWithCovariance"]
    TwistCov = T["geometry_msgs/msg/TwistWithCovariance"]
    Odometry = T["nav_msgs/msg/Odometry"]
    PoseCovStamped = T["geometry_msgs/msg/PoseWithCovarianceStamped"]
    Transform = T["geometry_msgs/msg/Transform"]
    TransformStamped = T["geometry_msgs/msg/TransformStamped"]
    TFMessage = T["tf2_msgs/msg/TFMessage"]

    def stamp(t):
        ns = round((t + args.stamp_offset) * 1e9)
        return ns, Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    def quaternion(yaw):
        return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))

    zeros = np.zeros(36, dtype=np.float64)

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for storage, name in ((StoragePlugin.MCAP, "odom_mcap"), (StoragePlugin.SQLITE3, "odom_sqlite3")):
        target = out / name
        if target.exists():
            shutil.rmtree(target)
        with Writer(target, version=args.version, storage_plugin=storage) as w:
            odom_c = w.add_connection("/odom", Odometry.__msgtype__, typestore=ts)
            amcl_c = w.add_connection("/amcl_pose", PoseCovStamped.__msgtype__, typestore=ts)
            tf_c = w.add_connection("/tf", TFMessage.__msgtype__, typestore=ts)
            order = list(range(len(rows)))
            if 0 <= args.swap < len(rows) - 1:
                order[args.swap], order[args.swap + 1] = order[args.swap + 1], order[args.swap]
            for received, i in enumerate(order):
                t, x, y, yaw = rows[i]
                ns, st = stamp(t)
                receive_ns, _ = stamp(rows[received][0])
                pose = Pose(position=Point(x=x, y=y, z=0.0), orientation=quaternion(yaw))
                odom = Odometry(
                    header=Header(stamp=st, frame_id="odom"),
                    child_frame_id="base_link",
                    pose=PoseCov(pose=pose, covariance=zeros),
                    twist=TwistCov(
                        twist=Twist(linear=Vector3(x=0.0, y=0.0, z=0.0), angular=Vector3(x=0.0, y=0.0, z=0.0)),
                        covariance=zeros,
                    ),
                )
                w.write(odom_c, receive_ns, ts.serialize_cdr(odom, Odometry.__msgtype__))
                if i % 4 == 0:
                    amcl = PoseCovStamped(header=Header(stamp=st, frame_id="map"), pose=PoseCov(pose=pose, covariance=zeros))
                    w.write(amcl_c, ns, ts.serialize_cdr(amcl, PoseCovStamped.__msgtype__))
                map_odom = TransformStamped(
                    header=Header(stamp=st, frame_id="map"),
                    child_frame_id="odom",
                    transform=Transform(translation=Vector3(x=args.odom_offset, y=0.0, z=0.0), rotation=quaternion(0.0)),
                )
                odom_base = TransformStamped(
                    header=Header(stamp=st, frame_id="odom"),
                    child_frame_id="base_link",
                    transform=Transform(translation=Vector3(x=x - args.odom_offset, y=y, z=0.0), rotation=quaternion(yaw)),
                )
                tf = TFMessage(transforms=[map_odom, odom_base])
                w.write(tf_c, ns, ts.serialize_cdr(tf, TFMessage.__msgtype__))
    print(f"{len(rows)} poses -> {out / 'odom_mcap'} and {out / 'odom_sqlite3'}")


if __name__ == "__main__":
    main()
