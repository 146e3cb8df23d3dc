"""The graph demo says which lost samples change its table and which do not."""

from __future__ import annotations

from services.demo_graph import drop_line


def test_navigation_losses_change_the_table_side_losses_do_not() -> None:
    assert drop_line({"vdm": 0, "recorder": 0}).startswith("graph: no sample dropped")
    side = drop_line({"vdm": 0, "giinav": 0, "recorder": 141_244, "gcs_bridge": 12_526})
    assert "SAMPLES DROPPED" not in side and "table is unaffected" in side
    assert "recorder 141244" in side and "gcs_bridge 12526" in side
    nav = drop_line({"vdm": 37_613, "recorder": 5})
    assert "SAMPLES DROPPED (vdm 37613)" in nav and "recorder 5" in nav
    assert "no status" in drop_line({"giinav": -1})
