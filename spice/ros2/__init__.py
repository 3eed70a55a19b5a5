"""ROS 2 recordings: the `spice_msgs` types, bag import and bag export.

The real PolyBot runs were recorded with `ros2 bag record` on Humble; this
package maps such bags onto the event catalog and writes simulated runs back
out as bags (see `docs/recordings.md` and the
README's ROS 2 section).
"""
