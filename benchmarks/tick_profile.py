"""Where one robot's control ticks spend their time: cProfile of a short closed-loop run.

    PYTHONPATH=$PWD python benchmarks/tick_profile.py ROBOTS SECONDS OUT.prof

Runs scenarios/four-robots.yaml with the first ROBOTS robots, no render workers, for SECONDS simulated, and prints
the 60 most expensive calls by cumulative time (run it twice: the first run in a fresh checkout compiles numba).
"""
import cProfile, pstats, sys, time
from agritwin.config import SCENARIOS_DIR
from agritwin.runner.simrun import run_scenario
from agritwin.scenario import load_scenario
scenario, field = load_scenario(SCENARIOS_DIR / "four-robots.yaml")
n = int(sys.argv[1]); dur = float(sys.argv[2])
s = scenario.model_copy(update={"robots": scenario.robots[:n], "render_workers": 0})
pr = cProfile.Profile()
t = time.perf_counter()
pr.enable()
r = run_scenario(s, field, duration_s=dur)
pr.disable()
print("wall", time.perf_counter() - t, r.metrics()["sim"])
pr.dump_stats(sys.argv[3])
st = pstats.Stats(sys.argv[3]); st.sort_stats("cumulative").print_stats(60)
