"""The world side of the spray boom: valve commands as the board receives them → herbicide drawn from the tanks.

A command opens the valves of its mask for a duration from the moment it arrives (a valve already open is held
open to the new end); each valve sprays from open latency after opening to close latency after closing, at the
nozzle's flow, from the tank its index names (valve = section × tanks + tank, as the host numbers them). The
litres are drawn step by step as the world advances, so what the tanks lose is what the nozzles really sprayed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

SECONDS_PER_MINUTE = 60.0


@dataclass(frozen=True)
class ValveParams:
    flow_lpm: float
    open_latency_s: float
    close_latency_s: float
    tanks: tuple[str, ...]


@dataclass
class SprayValves:
    params: ValveParams
    tanks: object  # the robot's HerbicideTanks: draw(tank, litres)
    # valve → (physical spray start, command close time)
    _open: dict[int, tuple[float, float]] = field(default_factory=dict)
    commands: int = 0
    litres_drawn: float = 0.0

    def command(self, t_s: float, valve_mask: int, duration_s: float) -> None:
        """A SPRAY command arriving at t_s: the valves of valve_mask open for duration_s (0 closes them)."""
        self.commands += 1
        valve = 0
        while valve_mask >> valve:
            if valve_mask >> valve & 1:
                held = self._open.get(valve)
                if duration_s <= 0.0:
                    if held is not None:
                        self._open[valve] = (held[0], min(held[1], t_s))
                elif held is not None and held[1] >= t_s:
                    self._open[valve] = (held[0], t_s + duration_s)
                else:
                    self._open[valve] = (t_s + self.params.open_latency_s, t_s + duration_s)
            valve += 1

    def step(self, t0_s: float, t1_s: float) -> None:
        """Draw what every valve sprayed between t0_s and t1_s; forget valves done spraying."""
        p = self.params
        for valve, (start, close) in list(self._open.items()):
            end = close + p.close_latency_s
            sprayed_s = max(0.0, min(end, t1_s) - max(start, t0_s))
            if sprayed_s > 0.0:
                litres = p.flow_lpm * sprayed_s / SECONDS_PER_MINUTE
                self.litres_drawn += self.tanks.draw(p.tanks[valve % len(p.tanks)], litres)
            if end <= t1_s:
                del self._open[valve]
