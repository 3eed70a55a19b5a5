"""Live robots over ROS 2's wire: DDS with ROS 2's topic and type names, no ROS install.

The PolyBots speak ROS 2 Humble over DDS. A ROS 2 topic `/x` is the DDS topic
`rt/x`, its type `<pkg>::msg::dds_::<Type>_`, its payload CDR; the `cyclonedds`
wheel speaks that on its own. `spice.robots.messages` declares the few types a
live run needs (`tf2_msgs/TFMessage`, `geometry_msgs/Twist`), `spice.robots.dds`
the domain and QoS, `spice.robots.bridge` the live side (poses in, commands out,
the watchdog), `spice.robots.inputs` and `spice.robots.plant` the two components
that put real robots in the simulator's place, and `spice.robots.virtual`
simulated PolyBots on the same wire (`spice robots serve`).
"""
