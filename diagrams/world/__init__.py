"""The world slot: the simulated arm and its scene (`welded`: the block welded, a
continuous plant for exact checks; `contact`: gripper, free block, the task's verdict)."""
