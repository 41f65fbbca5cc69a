"""Robot manipulation tasks (Franka Panda in pybullet): ChestPush, ChestPickAndPlace, BlockStack."""
