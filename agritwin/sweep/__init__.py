"""Research at scale: sweeps of scenario overrides × seeds (a process pool or Ray) and their statistical comparison."""
