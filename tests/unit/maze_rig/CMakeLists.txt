# tests/unit/maze_rig: filled in by its issue's work.
