"""Where the robot went: lidar odometry, the sensor-to-base extrinsic, the planar base trajectory, the map."""
