"""Pure-numpy rover control: path tracking, steering, speed profiles, PID loops."""
