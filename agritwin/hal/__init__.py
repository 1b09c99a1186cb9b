"""Hardware-abstraction layer: small device interfaces, simulated and real backends, chosen by config.

See docs/hal.md. `open_hal(config, ...)` (agritwin.hal.resolve) is the one place a backend is chosen.
"""
