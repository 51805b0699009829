# drivers/: robot worlds (maze/, dog/). Added by the marble maze and LittleDog issues.
