# drivers/maze/rig: filled in by its issue's work (see the folder README).
