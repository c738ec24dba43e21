"""Constants shared by the simulation, the HAR paper's measures, the synthetic IMU and the HAR classifier."""

GRAVITY = 9.81
"""Standard gravity g (m/s^2): the physics pulls with it, the ZMP and the accelerometer feel it."""

CHANNELS = ("acc_x", "acc_y", "acc_z", "gyro_x", "gyro_y", "gyro_z")
"""The six IMU channels, the HAR CSVs' required columns: accelerometer (m/s^2) and gyroscope (rad/s)."""
ACTIVITIES = ("walking", "stairs_up", "stairs_down", "sitting_down", "standing_up")
"""The HAR paper's five activities, as labels of the sample data."""
