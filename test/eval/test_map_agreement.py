"""prompter-map-agreement: the network depth's maps against the simulator depth's, cell by cell."""
from prompter_eval.map_agreement import main


def test_the_learned_options_cut_false_obstacles_and_the_near_cut_alone_adds_none(capsys):
    assert main(["--episodes", "1"]) == 0
    rows = {}
    for line in capsys.readouterr().out.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) == 4 and cells[1].endswith("%"):
            rows[cells[0]] = [float(c.rstrip("%")) for c in cells[1:]]
    assert list(rows) == ["network depth, floor band 0.25 m", "+ floor clearing 1", "+ obstacles nearer than 2 m",
                          "both: as vision=learned maps", "simulator depth, obstacles nearer than 2 m"]
    band, both, sim_near = (rows[k] for k in ("network depth, floor band 0.25 m", "both: as vision=learned maps",
                                              "simulator depth, obstacles nearer than 2 m"))
    assert both[0] < band[0] and both[2] > band[2]      # fewer false obstacles, more floor to drive on
    assert sim_near[0] == 0.0 and sim_near[2] == 100.0  # a cut of exact depth only leaves obstacles out
