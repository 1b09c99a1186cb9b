"""report.png people read: metre axes, scale bar, row numbers, legend; the console summary's fleet block."""

import matplotlib

matplotlib.use("Agg")

from agritwin.resources import scenario_path
from agritwin.runner.outputs import fleet_summary, write_all
from agritwin.runner.simrun import run_scenario
from agritwin.scenario import load_scenario
from agritwin.viz.report import _scale_bar_m, draw_report


def test_report_has_axes_in_metres_scale_bar_row_numbers_and_legend(tmp_path):
    scenario, field = load_scenario(scenario_path("quickstart"))
    result = run_scenario(scenario, field, duration_s=1.0)
    fig = draw_report(result)
    field_ax, cte_ax = fig.axes[:2]
    assert "(m" in field_ax.get_xlabel() and "(m)" in field_ax.get_ylabel()
    texts = {t.get_text() for t in field_ax.texts}
    assert {str(r.index) for r in result.field.rows} <= texts
    labels = [t.get_text() for t in field_ax.get_legend().get_texts()]
    assert "r1: path driven (dot: start)" in labels and any("crop rows" in x for x in labels)
    assert any(type(a).__name__ == "AnchoredSizeBar" for a in field_ax.artists)
    assert "cross-track error (cm)" == cte_ax.get_ylabel()
    write_all(result, tmp_path)
    assert (tmp_path / "report.png").read_bytes()[:4] == b"\x89PNG"


def test_scale_bar_is_a_round_fifth_of_the_map():
    assert _scale_bar_m(17.0) == 2.0 and _scale_bar_m(120.0) == 20.0 and _scale_bar_m(4.0) == 0.5


def test_fleet_block_gives_each_robots_rows_and_handovers_and_names_the_lost_robots():
    metrics = {"fleet": {"rows": {"total": 12, "completed": 9, "driven": 9, "driven_twice": 1, "reassigned": 2},
                         "messages": {"sent": 100, "lost": 30}, "coverage_fraction": 0.75, "makespan_s": None,
                         "rejected": 0,
                         "robots": {"r1": {"status": "online", "rows_completed": 5, "rows_assigned": 5,
                                           "rows_handed_over": 0, "rows_taken_over": 2, "idle_s": 12.4},
                                    "r2": {"status": "lost", "rows_completed": 1, "rows_assigned": 1,
                                           "rows_handed_over": 2, "rows_taken_over": 0, "idle_s": 0.0},
                                    "r3": {"status": "stale", "rows_completed": 3, "rows_assigned": 3,
                                           "rows_handed_over": 0, "rows_taken_over": 0, "idle_s": 3.0}}}}
    block = fleet_summary(metrics)
    assert block[0].startswith("fleet: 9/12 rows reported done (9 driven, 1 twice, 2 handed over), coverage 75 %")
    assert "robots' messages 100 sent, 30 never arrived, 0 rejected" in block[0] and "link" not in block[0]
    assert block[1] == "  r1     online  5/5 rows reported done (2 taken over), idle 12 s"
    assert block[2] == "  r2     lost    1/1 rows reported done (2 handed to others), idle 0 s"
    assert block[3] == "  r3     stale   3/3 rows reported done, idle 3 s"
    assert block[4] == "lost robots: r2 (1/1 rows); silent but not lost: r3"
    link = {"uplink": {"sent": 642, "lost": 56}, "downlink": {"sent": 588, "lost": 49}}
    metrics["fleet"]["link"] = link
    assert fleet_summary(metrics)[0].endswith("; link lost 56/642 transmissions up, 49/588 down")
    assert fleet_summary({}) == []
